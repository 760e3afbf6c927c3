/* The FMI 2.0 co-simulation functions, once for every model (the FMI Reference FMUs'
 * fmi2Functions.c plays this part there). */
#include "fmu_shell.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED };
static const char* const MODE_NAMES[] = {"instantiated", "initialization mode", "step mode", "terminated"};

#define MODE_BIT(m) (1 << (m))
#define ANY_MODE 0xF

static void log_message(const tp_instance* inst, fmi2Status status, const char* format, ...)
    __attribute__((format(printf, 3, 4)));

static void log_message(const tp_instance* inst, fmi2Status status, const char* format, ...)
{
    if (!inst->logger || (!inst->logging_on && status == fmi2OK)) return;
    static const char* const categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                             "logStatusFatal", "logAll"};
    char text[4 * TP_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    /* the message is the format (FMI 2.0, 2.1.5): a host such as fmpy passes it on unformatted,
     * so it carries no conversion; a literal % is written %% */
    char escaped[8 * TP_MESSAGE_SIZE];
    size_t n = 0;
    for (const char* p = text; *p && n + 2 < sizeof escaped; ++p) {
        if (*p == '%') escaped[n++] = '%';
        escaped[n++] = *p;
    }
    escaped[n] = '\0';
    inst->logger(inst->environment, inst->name, status, categories[status], escaped);
}

/* fmi2Error unless the instance is in one of the modes allowed for the call */
static int refuse_mode(tp_instance* inst, const char* call, int allowed)
{
    if (allowed & MODE_BIT(inst->core->mode)) return 0;
    log_message(inst, fmi2Error, "%s: %s is not allowed in %s", inst->name, call, MODE_NAMES[inst->core->mode]);
    return 1;
}

static const tp_variable* variable(tp_instance* inst, const char* call, fmi2ValueReference vr, int type)
{
    static const char* const type_names[] = {"Real", "Integer", "Boolean"};
    if (vr >= (fmi2ValueReference)inst->model->n_variables) {
        log_message(inst, fmi2Error, "%s: %s: no variable has value reference %u", inst->name, call, vr);
        return NULL;
    }
    const tp_variable* var = &inst->model->variables[vr];
    if (var->type != type) {
        log_message(inst, fmi2Error, "%s: %s: variable %s (value reference %u) is of type %s, not %s", inst->name,
                    call, var->name, vr, type_names[var->type], type_names[type]);
        return NULL;
    }
    return var;
}

/* Which variables a host may set when: inputs and tunable parameters in step mode,
 * parameters and inputs before it, outputs never. */
static int may_set(tp_instance* inst, const char* call, const tp_variable* var)
{
    if (var->causality == TP_OUTPUT) {
        log_message(inst, fmi2Error, "%s: %s: %s is an output; it cannot be set", inst->name, call, var->name);
        return 0;
    }
    if (inst->core->mode == MODE_STEP && var->causality == TP_PARAMETER && var->variability == TP_FIXED) {
        log_message(inst, fmi2Error, "%s: %s: parameter %s is fixed; it cannot be set after initialisation",
                    inst->name, call, var->name);
        return 0;
    }
    return 1;
}

static void set_starts(tp_instance* inst)
{
    for (int k = 0; k < inst->model->n_variables; ++k) inst->v[k] = inst->model->variables[k].start;
}

/* ---- failures: logged at error level and latched; the next doStep reports them ---- */
static fmi2Status fail(tp_instance* inst, const char* message)
{
    inst->core->failed = 1;
    snprintf(inst->core->failure, sizeof inst->core->failure, "%s", message);
    log_message(inst, fmi2Error, "%s: %s", inst->name, message);
    return fmi2Discard; /* as pythonfmu reports a failed do_step */
}

/* "<role> <name> is <repr> at t=<time> s" for the first non-finite variable of a causality */
static int check_finite(tp_instance* inst, int causality, const char* role, double time, char* message, size_t size)
{
    for (int k = 0; k < inst->model->n_variables; ++k) {
        const tp_variable* var = &inst->model->variables[k];
        if (var->causality != causality || var->type != TP_REAL || isfinite(inst->v[k])) continue;
        char value[40];
        snprintf(message, size, "%s %s is %s at t=%.9g s", role, var->name, tp_repr(inst->v[k], value, sizeof value),
                 time);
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
        char value[40];
        snprintf(message, size, "internal state %s is %s at t=%.9g s", inst->model->internal_names[k],
                 tp_repr(values[k], value, sizeof value), time);
        return 1;
    }
    return 0;
}

/* ---- FMI 2.0: inquiry, instantiation ------------------------------------------- */
const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    if (!c) return fmi2Error;
    ((tp_instance*)c)->logging_on = loggingOn;
    return fmi2OK;
}

static size_t aligned(size_t n) { return (n + 15) & ~(size_t)15; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    const tp_model* model = &TP_MODEL;
    tp_instance probe = {0};
    probe.name = (char*)(instanceName ? instanceName : "");
    probe.logger = functions ? (void (*)(void*, const char*, int, const char*, const char*, ...))functions->logger : NULL;
    probe.environment = functions ? functions->componentEnvironment : NULL;
    probe.logging_on = 1;
    if (!instanceName || !*instanceName) {
        log_message(&probe, fmi2Error, "fmi2Instantiate: the instance name is missing");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_message(&probe, fmi2Error, "%s: fmi2Instantiate: %s is a co-simulation FMU only", instanceName,
                    model->identifier);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, model->guid) != 0) {
        log_message(&probe, fmi2Error, "%s: fmi2Instantiate: GUID %s does not match this binary's %s (%s)",
                    instanceName, fmuGUID ? fmuGUID : "(null)", model->guid, model->identifier);
        return NULL;
    }
    tp_instance* inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    *inst = probe;
    inst->model = model;
    inst->logging_on = loggingOn;
    inst->name = malloc(strlen(instanceName) + 1);
    inst->core_size = aligned(sizeof(tp_core)) + aligned(sizeof(double) * (size_t)model->n_variables) +
                      aligned(model->data_size);
    inst->core = calloc(1, inst->core_size);
    if (!inst->name || !inst->core) {
        free(inst->name);
        free(inst->core);
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->v = (double*)((char*)inst->core + aligned(sizeof(tp_core)));
    inst->data = (char*)inst->v + aligned(sizeof(double) * (size_t)model->n_variables);
    set_starts(inst);
    inst->core->mode = MODE_INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    tp_instance* inst = c;
    if (!inst) return;
    free(inst->core);
    free(inst->name);
    free(inst);
}

/* ---- initialisation, termination, reset ----------------------------------------- */
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2SetupExperiment", MODE_BIT(MODE_INSTANTIATED))) return fmi2Error;
    if (!isfinite(startTime)) {
        log_message(inst, fmi2Error, "%s: fmi2SetupExperiment: startTime must be finite", inst->name);
        return fmi2Error;
    }
    inst->core->start_time = inst->core->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2EnterInitializationMode", MODE_BIT(MODE_INSTANTIATED))) return fmi2Error;
    inst->core->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2ExitInitializationMode", MODE_BIT(MODE_INITIALIZATION))) return fmi2Error;
    inst->core->mode = MODE_STEP;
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
    return fmi2OK; /* as the Python FMUs: the failure is logged now and reported by the first doStep */
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2Terminate", MODE_BIT(MODE_STEP))) return fmi2Error;
    inst->core->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    tp_instance* inst = c;
    if (!inst) return fmi2Error;
    memset(inst->core, 0, inst->core_size);
    set_starts(inst);
    inst->core->mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---- get and set ----------------------------------------------------------------- */
/* FMI 2.0, 4.2.4: get from initialisation on (not while only instantiated), set before and in step mode */
#define GETTERS (MODE_BIT(MODE_INITIALIZATION) | MODE_BIT(MODE_STEP) | MODE_BIT(MODE_TERMINATED))
#define SETTERS (MODE_BIT(MODE_INSTANTIATED) | MODE_BIT(MODE_INITIALIZATION) | MODE_BIT(MODE_STEP))

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2GetReal", GETTERS)) return fmi2Error;
    if (nvr && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        if (!variable(inst, "fmi2GetReal", vr[k], TP_REAL)) return fmi2Error;
        value[k] = inst->v[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2GetInteger", GETTERS)) return fmi2Error;
    if (nvr && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        if (!variable(inst, "fmi2GetInteger", vr[k], TP_INTEGER)) return fmi2Error;
        value[k] = (fmi2Integer)inst->v[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2GetBoolean", GETTERS)) return fmi2Error;
    if (nvr && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        if (!variable(inst, "fmi2GetBoolean", vr[k], TP_BOOLEAN)) return fmi2Error;
        value[k] = inst->v[vr[k]] != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr;
    (void)value;
    tp_instance* inst = c;
    if (!inst) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    log_message(inst, fmi2Error, "%s: fmi2GetString: %s has no String variables", inst->name, inst->model->identifier);
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2SetReal", SETTERS)) return fmi2Error;
    if (nvr && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        const tp_variable* var = variable(inst, "fmi2SetReal", vr[k], TP_REAL);
        if (!var || !may_set(inst, "fmi2SetReal", var)) return fmi2Error;
        inst->v[vr[k]] = value[k]; /* a non-finite input fails the next doStep, naming it */
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2SetInteger", SETTERS)) return fmi2Error;
    if (nvr && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        const tp_variable* var = variable(inst, "fmi2SetInteger", vr[k], TP_INTEGER);
        if (!var || !may_set(inst, "fmi2SetInteger", var)) return fmi2Error;
        inst->v[vr[k]] = (double)value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2SetBoolean", SETTERS)) return fmi2Error;
    if (nvr && (!vr || !value)) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) {
        const tp_variable* var = variable(inst, "fmi2SetBoolean", vr[k], TP_BOOLEAN);
        if (!var || !may_set(inst, "fmi2SetBoolean", var)) return fmi2Error;
        inst->v[vr[k]] = value[k] ? 1.0 : 0.0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return fmi2GetString(c, vr, nvr, (fmi2String*)value);
}

/* ---- FMU state: a copy of the instance's core block ------------------------------ */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state)
{
    tp_instance* inst = c;
    if (!inst || !state) return fmi2Error;
    void* copy = *state ? *state : malloc(inst->core_size);
    if (!copy) return fmi2Error;
    memcpy(copy, inst->core, inst->core_size);
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    tp_instance* inst = c;
    if (!inst) return fmi2Error;
    if (!state) {
        log_message(inst, fmi2Error, "%s: fmi2SetFMUstate: the state is NULL (none was got with fmi2GetFMUstate)",
                    inst->name);
        return fmi2Error;
    }
    memcpy(inst->core, state, inst->core_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state)
{
    if (!c || !state) return fmi2Error;
    free(*state);
    *state = NULL;
    return fmi2OK;
}

/* serialised: the GUID (a state of another model or build is refused), then the core */
#define GUID_FIELD 64

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size)
{
    tp_instance* inst = c;
    if (!inst || !state || !size) return fmi2Error;
    *size = GUID_FIELD + inst->core_size;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    tp_instance* inst = c;
    if (!inst || !state || !bytes || size < GUID_FIELD + inst->core_size) return fmi2Error;
    memset(bytes, 0, GUID_FIELD);
    strncpy(bytes, inst->model->guid, GUID_FIELD - 1);
    memcpy(bytes + GUID_FIELD, state, inst->core_size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate* state)
{
    tp_instance* inst = c;
    if (!inst || !bytes || !state) return fmi2Error;
    if (size != GUID_FIELD + inst->core_size || strncmp(bytes, inst->model->guid, GUID_FIELD) != 0) {
        log_message(inst, fmi2Error, "%s: fmi2DeSerializeFMUstate: the state is not one of this build of %s",
                    inst->name, inst->model->identifier);
        return fmi2Error;
    }
    void* copy = malloc(inst->core_size);
    if (!copy) return fmi2Error;
    memcpy(copy, bytes + GUID_FIELD, inst->core_size);
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    tp_instance* inst = c;
    if (inst) log_message(inst, fmi2Error, "%s: fmi2GetDirectionalDerivative is not provided", inst->name);
    return fmi2Error;
}

/* ---- co-simulation ---------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    tp_instance* inst = c;
    if (inst) log_message(inst, fmi2Error, "%s: fmi2SetRealInputDerivatives: canInterpolateInputs is false", inst->name);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    tp_instance* inst = c;
    if (inst) log_message(inst, fmi2Error, "%s: fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0", inst->name);
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    tp_instance* inst = c;
    if (!inst || refuse_mode(inst, "fmi2DoStep", MODE_BIT(MODE_STEP))) return fmi2Error;
    tp_core* core = inst->core;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    if (core->failed) {
        log_message(inst, fmi2Error, "%s: refusing to step at t=%.9g s after an earlier failure: %s", inst->name, t,
                    core->failure);
        return fmi2Discard;
    }
    if (!(h > 0.0) || !isfinite(h) || !isfinite(t)) {
        log_message(inst, fmi2Error, "%s: fmi2DoStep: the step from t=%.9g s must have a finite size > 0 s, got %.9g",
                    inst->name, t, h);
        return fmi2Error;
    }
    if (!(fabs(t - core->time) <= 1e-9 * fmax(1.0, fabs(core->time)))) { /* FMI 2.0, 4.2.4 */
        log_message(inst, fmi2Error,
                    "%s: fmi2DoStep from t=%.17g s, but the last step ended at t=%.17g s: communication points "
                    "follow on (or the FMU state is restored first)", inst->name, t, core->time);
        return fmi2Error;
    }
    char message[2 * TP_MESSAGE_SIZE];
    if (check_finite(inst, TP_INPUT, "input", t, message, sizeof message)) return fail(inst, message);
    tp_error err = {{0}, {0}};
    if (inst->model->advance(inst, t, h, &err) != 0) {
        snprintf(message, sizeof message, "step from t=%.9g s failed: %s: %s", t, err.kind, err.message);
        return fail(inst, message);
    }
    if (check_finite(inst, TP_OUTPUT, "output", t + h, message, sizeof message) ||
        check_internal_finite(inst, t + h, message, sizeof message))
        return fail(inst, message);
    core->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    tp_instance* inst = c;
    if (inst) log_message(inst, fmi2Error, "%s: fmi2CancelStep: doStep is synchronous", inst->name);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value)
{
    (void)s, (void)value;
    tp_instance* inst = c;
    if (inst) log_message(inst, fmi2Error, "%s: fmi2GetStatus: no asynchronous step is pending (doStep is synchronous)",
                          inst->name);
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value)
{
    if (!c || !value) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((tp_instance*)c)->core->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value)
{
    if (!c || !value) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}
