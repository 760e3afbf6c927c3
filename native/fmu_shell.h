/* What every native FMU of this project shares (fmu_shell.py's twin: fmu_support.py):
 * the FMI 2.0 co-simulation interface and its state machine, variables by value
 * reference with type and causality checks, a guarded doStep that latches a failure,
 * finite checks on inputs, outputs and the internal state, and the whole state of an
 * instance in one block (get/set/serialize FMU state are copies of it).
 *
 * A model (TractionMotor.c, RollerRig.c) defines `const tp_model TP_MODEL` with its
 * start, advance and internal-state functions; its variables come from the generated
 * <Model>_variables.h (cosim build --native, from the Python FMU's declaration). */
#ifndef FMU_SHELL_H
#define FMU_SHELL_H

#include <stddef.h>

#include "traction_physics/errors.h"

enum { TP_REAL, TP_INTEGER, TP_BOOLEAN };
enum { TP_INPUT, TP_OUTPUT, TP_PARAMETER };
enum { TP_CONTINUOUS, TP_DISCRETE, TP_FIXED, TP_TUNABLE };

typedef struct {
    const char* name;
    int type, causality, variability;
    double start;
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
} tp_model;

/* The state of an instance that a FMU state saves: this header, the variables, the model's data. */
typedef struct {
    int mode, started, failed;
    double start_time, time;
    char failure[2 * TP_MESSAGE_SIZE];
} tp_core;

struct tp_instance {
    const tp_model* model;
    char* name;
    void* environment;
    void (*logger)(void*, const char*, int, const char*, const char*, ...);
    int logging_on;
    size_t core_size;
    tp_core* core; /* one block: tp_core, then v[n_variables], then the model's data */
    double* v;     /* the variables by value reference */
    void* data;
};

extern const tp_model TP_MODEL;

#endif
