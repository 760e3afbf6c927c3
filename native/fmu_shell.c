/* The co-simulation shell, once for every model and both FMI versions (fmu_shell.h):
 * fmi2_functions.c and fmi3_functions.c are thin maps of their FMI calls onto it. */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include "fmu_shell.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char* const MODE_NAMES[] = {"instantiated", "initialization mode", "step mode", "terminated"};
static const char* const CATEGORIES[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                         "logStatusFatal"};

void tp_log(const tp_instance* inst, int status, const char* format, ...)
{
    if (!inst->emit || (!inst->logging_on && status == TP_OK)) return;
    char text[4 * TP_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    inst->emit(inst, status, CATEGORIES[status], text);
}

int tp_refuse(const tp_instance* inst, const char* text)
{
    if (inst) tp_log(inst, TP_ERROR, "%s: %s", inst->name, text);
    return TP_ERROR;
}

/* nonzero (logged) unless the instance is in one of the modes allowed for the call */
int tp_refuse_mode(tp_instance* inst, const char* call, int allowed)
{
    if (allowed & TP_MODE_BIT(inst->core->mode)) return 0;
    tp_log(inst, TP_ERROR, "%s: %s is not allowed in %s", inst->name, call, MODE_NAMES[inst->core->mode]);
    return 1;
}

static const tp_variable* variable(tp_instance* inst, const char* call, unsigned int vr, int type,
                                   const char* type_name)
{
    if (vr >= (unsigned int)inst->model->n_variables) {
        tp_log(inst, TP_ERROR, "%s: %s: no variable has value reference %u", inst->name, call, vr);
        return NULL;
    }
    const tp_variable* var = &inst->model->variables[vr];
    if (var->type != type) {
        tp_log(inst, TP_ERROR, "%s: %s: variable %s (value reference %u) is of type %s, not %s", inst->name, call,
               var->name, vr, inst->type_names[var->type], type_name);
        return NULL;
    }
    return var;
}

/* Which variables a host may set when: inputs and tunable parameters in step mode,
 * parameters and inputs before it, outputs never. */
static int may_set(tp_instance* inst, const char* call, const tp_variable* var)
{
    if (var->causality == TP_OUTPUT) {
        tp_log(inst, TP_ERROR, "%s: %s: %s is an output; it cannot be set", inst->name, call, var->name);
        return 0;
    }
    if (inst->core->mode == TP_STEP && var->causality == TP_PARAMETER && var->variability == TP_FIXED) {
        tp_log(inst, TP_ERROR, "%s: %s: parameter %s is fixed; it cannot be set after initialisation", inst->name,
               call, var->name);
        return 0;
    }
    return 1;
}

/* In initialisation mode a get reads the outputs the model computes from the parameters set so far
 * (tp_model.initial_output); nonzero (logged) if one cannot be. */
static int initial_outputs(tp_instance* inst, const char* call, const unsigned int* vr, size_t n)
{
    if (inst->core->mode != TP_INITIALIZATION || !inst->model->initial_output) return 0;
    for (size_t k = 0; k < n; ++k) {
        if (inst->model->variables[vr[k]].causality != TP_OUTPUT) continue;
        tp_error err = {{0}, {0}};
        if (inst->model->initial_output(inst, vr[k], &err) != 0) {
            tp_log(inst, TP_ERROR, "%s: %s: %s", inst->name, call, err.message);
            return 1;
        }
    }
    return 0;
}

static int check_access(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const void* values,
                        int type, const char* type_name, int setting)
{
    if (!inst || tp_refuse_mode(inst, call, setting ? TP_SETTERS : TP_GETTERS)) return 1;
    if (n && (!vr || !values)) return 1;
    for (size_t k = 0; k < n; ++k) {
        const tp_variable* var = variable(inst, call, vr[k], type, type_name);
        if (!var || (setting && !may_set(inst, call, var))) return 1;
    }
    return setting ? 0 : initial_outputs(inst, call, vr, n);
}

int tp_check_get(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const void* values, int type,
                 const char* type_name)
{
    return check_access(inst, call, vr, n, values, type, type_name, 0);
}

int tp_check_set(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const void* values, int type,
                 const char* type_name)
{
    return check_access(inst, call, vr, n, values, type, type_name, 1);
}

int tp_set_texts(tp_instance* inst, const char* call, const unsigned int* vr, size_t n, const char* const* values,
                 const char* type_name)
{
    if (tp_check_set(inst, call, vr, n, values, TP_STRING, type_name)) return TP_ERROR;
    for (size_t k = 0; k < n; ++k) {
        if (values[k]) continue;
        tp_log(inst, TP_ERROR, "%s: %s: the text for %s is NULL", inst->name, call, inst->model->variables[vr[k]].name);
        return TP_ERROR;
    }
    char** copies = tp_copy_texts(values, n);
    if (!copies) return tp_refuse(inst, "out of memory");
    tp_replace_texts(inst, vr, n, copies);
    return TP_OK;
}

static void set_starts(tp_instance* inst)
{
    for (int k = 0; k < inst->model->n_variables; ++k) inst->v[k] = inst->model->variables[k].start;
}

/* ---- failures: logged at error level and latched; the next doStep reports them ---- */
static int fail(tp_instance* inst, const char* message)
{
    inst->core->failed = 1;
    snprintf(inst->core->failure, sizeof inst->core->failure, "%s", message);
    tp_log(inst, TP_ERROR, "%s: %s", inst->name, message);
    return TP_DISCARD; /* as pythonfmu reports a failed do_step */
}

/* "<role> <name> is <repr> at t=<time> s" for the first non-finite variable of a causality */
static int check_finite(tp_instance* inst, int causality, const char* role, double time, char* message, size_t size)
{
    for (int k = 0; k < inst->model->n_variables; ++k) {
        const tp_variable* var = &inst->model->variables[k];
        if (var->causality != causality || var->type != TP_REAL || isfinite(inst->v[k])) continue;
        char value[40], at[40];
        snprintf(message, size, "%s %s is %s at t=%s s", role, var->name, tp_repr(inst->v[k], value, sizeof value),
                 tp_format_g(time, 9, at, sizeof at));
        return 1;
    }
    return 0;
}

static int check_internal_finite(tp_instance* inst, double time, char* message, size_t size)
{
    double values[64];
    const int n = inst->model->n_internal < 64 ? inst->model->n_internal : 64;
    inst->model->internal_state(inst, values);
    for (int k = 0; k < n; ++k) {
        if (isfinite(values[k])) continue;
        char value[40], at[40];
        snprintf(message, size, "internal state %s is %s at t=%s s", inst->model->internal_names[k],
                 tp_repr(values[k], value, sizeof value), tp_format_g(time, 9, at, sizeof at));
        return 1;
    }
    return 0;
}

/* ---- instantiation ---------------------------------------------------------------- */
static size_t aligned(size_t n) { return (n + 15) & ~(size_t)15; }

tp_instance tp_probe(const char* name, void (*logger)(void), tp_emit emit, void* environment,
                     const char* const* type_names)
{
    tp_instance probe = {0};
    probe.name = (char*)(name ? name : "");
    probe.logger = logger;
    probe.emit = logger ? emit : NULL;
    probe.environment = environment;
    probe.type_names = type_names;
    probe.logging_on = 1;
    return probe;
}

tp_instance* tp_instantiate(const tp_instance* probe, const char* call, const char* token_name, const char* token)
{
    const tp_model* model = &TP_MODEL;
    if (!token || strcmp(token, model->guid) != 0) {
        tp_log(probe, TP_ERROR, "%s: %s: %s %s does not match this binary's %s (%s)", probe->name, call, token_name,
               token ? token : "(null)", model->guid, model->identifier);
        return NULL;
    }
    tp_instance* inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    *inst = *probe;
    inst->model = model;
    inst->name = malloc(strlen(probe->name) + 1);
    inst->core_size = aligned(sizeof(tp_core)) + aligned(sizeof(double) * (size_t)model->n_variables) +
                      aligned(model->data_size);
    inst->core = calloc(1, inst->core_size);
    inst->texts = tp_new_texts(model, NULL);
    if (!inst->name || !inst->core || !inst->texts) {
        free(inst->name);
        free(inst->core);
        tp_free_texts(inst->texts, model->n_variables);
        free(inst);
        return NULL;
    }
    strcpy(inst->name, probe->name);
    inst->v = (double*)((char*)inst->core + aligned(sizeof(tp_core)));
    inst->data = (char*)inst->v + aligned(sizeof(double) * (size_t)model->n_variables);
    set_starts(inst);
    inst->core->mode = TP_INSTANTIATED;
    return inst;
}

void tp_free_instance(tp_instance* inst)
{
    if (!inst) return;
    if (inst->model->release) inst->model->release(inst);
    tp_free_texts(inst->texts, inst->model->n_variables);
    free(inst->core);
    free(inst->name);
    free(inst);
}

/* ---- initialisation, termination, reset ----------------------------------------- */
int tp_setup(tp_instance* inst, const char* call, double start_time)
{
    if (!inst || tp_refuse_mode(inst, call, TP_MODE_BIT(TP_INSTANTIATED))) return TP_ERROR;
    if (!isfinite(start_time)) {
        tp_log(inst, TP_ERROR, "%s: %s: startTime must be finite", inst->name, call);
        return TP_ERROR;
    }
    inst->core->start_time = inst->core->time = start_time;
    return TP_OK;
}

int tp_enter_initialization(tp_instance* inst, const char* call)
{
    if (!inst || tp_refuse_mode(inst, call, TP_MODE_BIT(TP_INSTANTIATED))) return TP_ERROR;
    inst->core->mode = TP_INITIALIZATION;
    return TP_OK;
}

int tp_exit_initialization(tp_instance* inst, const char* call)
{
    if (!inst || tp_refuse_mode(inst, call, TP_MODE_BIT(TP_INITIALIZATION))) return TP_ERROR;
    inst->core->mode = TP_STEP;
    tp_error err = {{0}, {0}};
    char message[2 * TP_MESSAGE_SIZE];
    if (inst->model->start(inst, &err) != 0) {
        snprintf(message, sizeof message, "initialisation failed: %s", err.message);
        fail(inst, message);
    } else {
        inst->core->started = 1;
        if (check_finite(inst, TP_OUTPUT, "output", inst->core->start_time, err.message, sizeof err.message)) {
            snprintf(message, sizeof message, "initialisation failed: %s", err.message);
            fail(inst, message);
        }
    }
    return TP_OK; /* as the Python FMUs: the failure is logged now and reported by the first doStep */
}

int tp_terminate(tp_instance* inst, const char* call)
{
    if (!inst || tp_refuse_mode(inst, call, TP_MODE_BIT(TP_STEP))) return TP_ERROR;
    inst->core->mode = TP_TERMINATED;
    return TP_OK;
}

int tp_reset(tp_instance* inst)
{
    if (!inst) return TP_ERROR;
    char** texts = tp_new_texts(inst->model, NULL);
    if (!texts) return tp_refuse(inst, "fmi2Reset: out of memory");
    tp_use_texts(inst, texts);
    memset(inst->core, 0, inst->core_size);
    set_starts(inst);
    inst->core->mode = TP_INSTANTIATED;
    return TP_OK;
}

/* ---- FMU state: a copy of the instance's core block, then its texts -------------- */
int tp_get_state(tp_instance* inst, void** state)
{
    if (!inst || !state) return TP_ERROR;
    char* copy = realloc(*state, inst->core_size + tp_texts_size(inst)); /* (*state: one of ours, or NULL) */
    if (!copy) return TP_ERROR;
    memcpy(copy, inst->core, inst->core_size);
    tp_pack_texts(inst, copy + inst->core_size);
    *state = copy;
    return TP_OK;
}

int tp_set_state(tp_instance* inst, const char* call, const void* state)
{
    if (!inst) return TP_ERROR;
    if (!state) {
        tp_log(inst, TP_ERROR, "%s: %s: the state is NULL (none was got before)", inst->name, call);
        return TP_ERROR;
    }
    char** texts = tp_new_texts(inst->model, (const char*)state + inst->core_size);
    if (!texts) {
        tp_log(inst, TP_ERROR, "%s: %s: out of memory", inst->name, call);
        return TP_ERROR;
    }
    memcpy(inst->core, state, inst->core_size);
    tp_use_texts(inst, texts);
    return TP_OK;
}

int tp_free_state(tp_instance* inst, void** state)
{
    if (!inst || !state) return TP_ERROR;
    free(*state);
    *state = NULL;
    return TP_OK;
}

/* serialised: the GUID (a state of another model or build is refused), then the state */
#define GUID_FIELD 64

int tp_serialized_size(tp_instance* inst, const void* state, size_t* size)
{
    if (!inst || !state || !size) return TP_ERROR;
    *size = GUID_FIELD + tp_state_size(inst, state);
    return TP_OK;
}

int tp_serialize(tp_instance* inst, const void* state, char* bytes, size_t size)
{
    if (!inst || !state || !bytes) return TP_ERROR;
    const size_t used = tp_state_size(inst, state);
    if (size < GUID_FIELD + used) return TP_ERROR;
    memset(bytes, 0, GUID_FIELD);
    strncpy(bytes, inst->model->guid, GUID_FIELD - 1);
    memcpy(bytes + GUID_FIELD, state, used);
    return TP_OK;
}

int tp_deserialize(tp_instance* inst, const char* call, const char* bytes, size_t size, void** state)
{
    if (!inst || !bytes || !state) return TP_ERROR;
    const size_t head = GUID_FIELD + inst->core_size;
    if (size < head || strncmp(bytes, inst->model->guid, GUID_FIELD) != 0 ||
        tp_packed_size(inst->model, bytes + head, size - head) != size - head) {
        tp_log(inst, TP_ERROR, "%s: %s: the state is not one of this build of %s", inst->name, call,
               inst->model->identifier);
        return TP_ERROR;
    }
    void* copy = malloc(size - GUID_FIELD);
    if (!copy) return TP_ERROR;
    memcpy(copy, bytes + GUID_FIELD, size - GUID_FIELD);
    *state = copy;
    return TP_OK;
}

/* ---- co-simulation: one communication step ---------------------------------------- */
int tp_do_step(tp_instance* inst, const char* call, double t, double h)
{
    if (!inst || tp_refuse_mode(inst, call, TP_MODE_BIT(TP_STEP))) return TP_ERROR;
    tp_core* core = inst->core;
    char at[40], size[40], last[40];
    if (core->failed) {
        tp_log(inst, TP_ERROR, "%s: refusing to step at t=%s s after an earlier failure: %s", inst->name,
               tp_format_g(t, 9, at, sizeof at), core->failure);
        return TP_DISCARD;
    }
    if (!(h > 0.0) || !isfinite(h) || !isfinite(t)) {
        tp_log(inst, TP_ERROR, "%s: %s: the step from t=%s s must have a finite size > 0 s, got %s", inst->name,
               call, tp_format_g(t, 9, at, sizeof at), tp_format_g(h, 9, size, sizeof size));
        return TP_ERROR;
    }
    if (!(fabs(t - core->time) <= 1e-9 * fmax(1.0, fabs(core->time)))) { /* FMI 2.0, 4.2.4 */
        tp_log(inst, TP_ERROR,
               "%s: %s from t=%s s, but the last step ended at t=%s s: communication points "
               "follow on (or the FMU state is restored first)", inst->name, call, tp_format_g(t, 17, at, sizeof at),
               tp_format_g(core->time, 17, last, sizeof last));
        return TP_ERROR;
    }
    char message[2 * TP_MESSAGE_SIZE];
    if (check_finite(inst, TP_INPUT, "input", t, message, sizeof message)) return fail(inst, message);
    tp_error err = {{0}, {0}};
    if (inst->model->advance(inst, t, h, &err) != 0) {
        snprintf(message, sizeof message, "step from t=%s s failed: %s: %s", tp_format_g(t, 9, at, sizeof at), err.kind,
                 err.message);
        return fail(inst, message);
    }
    if (check_finite(inst, TP_OUTPUT, "output", t + h, message, sizeof message) ||
        check_internal_finite(inst, t + h, message, sizeof message))
        return fail(inst, message);
    core->time = t + h;
    return TP_OK;
}
