/* What every native FMU of this project shares (fmu_shell.py's twin: fmu_support.py),
 * whichever FMI version it speaks: the co-simulation state machine, variables by value
 * reference with type and causality checks, a guarded doStep that latches a failure,
 * finite checks on inputs, outputs and the internal state, and the whole state of an
 * instance in one block (get/set/serialize FMU state are copies of it). fmu_shell.c holds
 * it once; fmi2_functions.c and fmi3_functions.c map the FMI 2.0 and FMI 3.0 calls onto it
 * (as the FMI Reference FMUs' fmi2Functions.c and fmi3Functions.c map theirs onto model.c).
 *
 * A model (TractionMotor.c, RollerRig.c) defines `const tp_model TP_MODEL` with its
 * start, advance and internal-state functions; its variables come from the generated
 * <Model>_variables.h (cosim build --native, from the Python FMU's declaration).
 *
 * String variables (SignalSource.c's step tables) are texts the instance owns beside the state
 * block; an FMU state holds them after the block. A model that reads them may keep what it makes
 * of them in inst->cache (freed by its release), remade when texts_version changes. */
#ifndef FMU_SHELL_H
#define FMU_SHELL_H

#include <stddef.h>

#include "traction_physics/errors.h"

enum { TP_REAL, TP_INTEGER, TP_BOOLEAN, TP_STRING };
enum { TP_INPUT, TP_OUTPUT, TP_PARAMETER };
enum { TP_CONTINUOUS, TP_DISCRETE, TP_FIXED, TP_TUNABLE };

typedef struct {
    const char* name;
    int type, causality, variability;
    double start;
    const char* text; /* a String's start (NULL for the other types) */
} tp_variable;

typedef struct tp_instance tp_instance;

typedef struct {
    const char* identifier;
    const char* guid;
    int n_variables;
    const tp_variable* variables;
    size_t data_size; /* the model's own state: plain data, no pointers */
    int n_internal;
    const char* const* internal_names;
    /* build the physics from the parameters, set the outputs (exit of initialisation) */
    int (*start)(tp_instance* inst, tp_error* err);
    /* integrate one communication step from t over h */
    int (*advance)(tp_instance* inst, double t, double h, tp_error* err);
    /* everything not held in a variable, as doubles named by internal_names */
    void (*internal_state)(const tp_instance* inst, double* values);
    /* in initialisation mode, before a get reads the output vr: its value from the parameters as
     * set so far (NULL: an output holds its start value until initialisation ends) */
    int (*initial_output)(tp_instance* inst, unsigned int vr, tp_error* err);
    /* free inst->cache (NULL: the model keeps none) */
    void (*release)(tp_instance* inst);
} tp_model;

/* The state of an instance that a FMU state saves: this header, the variables, the model's data. */
typedef struct {
    int mode, started, failed;
    double start_time, time;
    char failure[2 * TP_MESSAGE_SIZE];
} tp_core;

/* How an FMI version's functions hand a message to the host's logger (FMI 2.0's callback
 * takes the instance name and a format, FMI 3.0's neither). */
typedef void (*tp_emit)(const tp_instance* inst, int status, const char* category, const char* text);

struct tp_instance {
    const tp_model* model;
    char* name;
    void* environment;
    void (*logger)(void); /* the host's callback, of its FMI version's type: emit casts it back */
    tp_emit emit;
    const char* const* type_names; /* TP_REAL, TP_INTEGER, TP_BOOLEAN as this FMI version names them */
    int logging_on;
    size_t core_size;
    tp_core* core; /* one block: tp_core, then v[n_variables], then the model's data */
    double* v;     /* the variables by value reference */
    void* data;
    char** texts;                /* the String variables' values by value reference (NULL for the others) */
    unsigned long texts_version; /* changes whenever a text may have: set, reset, an FMU state restored */
    void* cache;                 /* the model's, made from the texts; not part of an FMU state */
};

extern const tp_model TP_MODEL;

/* ---- the shell, for fmi2_functions.c and fmi3_functions.c ------------------------- */
/* statuses: the same numbers in FMI 2.0 (fmi2Status) and FMI 3.0 (fmi3Status) */
enum { TP_OK, TP_WARNING, TP_DISCARD, TP_ERROR, TP_FATAL };
enum { TP_INSTANTIATED, TP_INITIALIZATION, TP_STEP, TP_TERMINATED };
#define TP_MODE_BIT(m) (1 << (m))
/* FMI 2.0, 4.2.4 and FMI 3.0, 4.2.3: get from initialisation on, set before and in step mode */
#define TP_GETTERS (TP_MODE_BIT(TP_INITIALIZATION) | TP_MODE_BIT(TP_STEP) | TP_MODE_BIT(TP_TERMINATED))
#define TP_SETTERS (TP_MODE_BIT(TP_INSTANTIATED) | TP_MODE_BIT(TP_INITIALIZATION) | TP_MODE_BIT(TP_STEP))
#define TP_NO_TYPE (-1) /* a type of the FMI version that no variable of these models has */

void tp_log(const tp_instance* inst, int status, const char* format, ...) __attribute__((format(printf, 3, 4)));
/* TP_ERROR and a message "<instance>: <text>" (inst may be NULL: then only the status) */
int tp_refuse(const tp_instance* inst, const char* text);
int tp_refuse_mode(tp_instance* inst, const char* call, int allowed);
/* what an instance is made from: the host's name (NULL: ""), logger, emitter and environment; logging on */
tp_instance tp_probe(const char* name, void (*logger)(void), tp_emit emit, void* environment,
                     const char* const* type_names);
/* an instance of TP_MODEL from a probe holding the host's name, logger and emitter; NULL (logged)
 * unless the token is the model's */
tp_instance* tp_instantiate(const tp_instance* probe, const char* call, const char* token_name, const char* token);
void tp_free_instance(tp_instance* inst);
int tp_setup(tp_instance* inst, const char* call, double start_time);
int tp_enter_initialization(tp_instance* inst, const char* call);
int tp_exit_initialization(tp_instance* inst, const char* call);
int tp_terminate(tp_instance* inst, const char* call);
int tp_reset(tp_instance* inst);
/* 0 when every value reference names a variable of `type` that the call may read (or write) now;
 * else logged, and nothing is read or written */
int tp_check_get(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const void* values, int type,
                 const char* type_name);
int tp_check_set(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const void* values, int type,
                 const char* type_name);

int tp_get_state(tp_instance* inst, void** state);
int tp_set_state(tp_instance* inst, const char* call, const void* state);
int tp_free_state(tp_instance* inst, void** state);
int tp_serialized_size(tp_instance* inst, const void* state, size_t* size);
int tp_serialize(tp_instance* inst, const void* state, char* bytes, size_t size);
int tp_deserialize(tp_instance* inst, const char* call, const char* bytes, size_t size, void** state);
int tp_do_step(tp_instance* inst, const char* call, double t, double h);

/* ---- the String variables' texts (fmu_texts.c) ----------------------------------- */
/* set String variables (each text copied), after tp_check_set's checks; a NULL text is refused
 * (fmu_shell.c: the FMI rules; fmu_texts.c below keeps the texts and knows nothing of them) */
int tp_set_texts(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const char* const* values,
                 const char* type_name);
/* copies of n texts, none NULL; NULL if out of memory (nothing then allocated) */
char** tp_copy_texts(const char* const* values, size_t n);
/* the texts of vr[0..n) replaced by `copies` (tp_copy_texts'), which it takes and frees */
void tp_replace_texts(tp_instance* inst, const unsigned int* vr, size_t n, char** copies);
/* a texts array by value reference: the String variables' texts from `packed` (as an FMU state
 * holds them) or, packed NULL, their starts; NULL if out of memory */
char** tp_new_texts(const tp_model* model, const char* packed);
void tp_free_texts(char** texts, int n);
void tp_use_texts(tp_instance* inst, char** texts); /* the instance's texts from now on (the old freed) */
size_t tp_texts_size(const tp_instance* inst);     /* what tp_pack_texts writes */
void tp_pack_texts(const tp_instance* inst, char* packed);
/* the size of an FMU state this build made: the block and its texts */
size_t tp_state_size(const tp_instance* inst, const void* state);
/* the bytes of the texts packed in `bytes`, or (size_t)-1 if they do not end within `available` */
size_t tp_packed_size(const tp_model* model, const char* bytes, size_t available);

/* SampleClock.next_due (pythonfmu_src/fmu_support.py), for the models that sample: the instant
 * start + index * period (computed, never summed, so it does not drift) in *instant, and whether it
 * falls in the step that ends at t_end (an instant within 1e-6 period of the end belongs to the next). */
static inline int tp_sample_due(double start, long long index, double period, double t_end, double* instant)
{
    *instant = start + index * period;
    return *instant < t_end - 1e-6 * period;
}

#endif
