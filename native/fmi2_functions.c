/* The FMI 2.0 co-simulation functions on the shell (fmu_shell.h): each checks what is
 * FMI 2.0's own (the FMU type, the types of its arguments) and hands the rest over. */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_shell.h"

static const char* const TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};

/* the message is the format (FMI 2.0, 2.1.5): a host such as fmpy passes it on unformatted, so
 * it carries no conversion; a literal % is written %% */
static void emit(const tp_instance* inst, int status, const char* category, const char* text)
{
    char escaped[8 * TP_MESSAGE_SIZE];
    size_t n = 0;
    for (const char* p = text; *p && n + 2 < sizeof escaped; ++p) {
        if (*p == '%') escaped[n++] = '%';
        escaped[n++] = *p;
    }
    escaped[n] = '\0';
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    logger(inst->environment, inst->name, (fmi2Status)status, category, escaped);
}

/* ---- inquiry, instantiation ------------------------------------------------------- */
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

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    tp_instance probe = tp_probe(instanceName, functions ? (void (*)(void))functions->logger : NULL, emit,
                                 functions ? functions->componentEnvironment : NULL, TYPE_NAMES);
    if (!instanceName || !*instanceName) {
        tp_log(&probe, TP_ERROR, "fmi2Instantiate: the instance name is missing");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        tp_log(&probe, TP_ERROR, "%s: fmi2Instantiate: %s is a co-simulation FMU only", instanceName,
               TP_MODEL.identifier);
        return NULL;
    }
    probe.logging_on = loggingOn;
    return tp_instantiate(&probe, "fmi2Instantiate", "GUID", fmuGUID);
}

void fmi2FreeInstance(fmi2Component c) { tp_free_instance(c); }

/* ---- initialisation, termination, reset ----------------------------------------- */
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    return (fmi2Status)tp_setup(c, "fmi2SetupExperiment", startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return (fmi2Status)tp_enter_initialization(c, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return (fmi2Status)tp_exit_initialization(c, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c) { return (fmi2Status)tp_terminate(c, "fmi2Terminate"); }
fmi2Status fmi2Reset(fmi2Component c) { return (fmi2Status)tp_reset(c); }

/* ---- get and set: every reference checked first, then the values copied ------------ */
#define GET(call, ctype, type, convert)                                                         \
    fmi2Status call(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, ctype value[]) \
    {                                                                                           \
        tp_instance* inst = c;                                                                  \
        if (tp_check_get(inst, #call, vr, nvr, value, type, TYPE_NAMES[type])) return fmi2Error; \
        for (size_t k = 0; k < nvr; ++k) value[k] = convert(inst->v[vr[k]]);                    \
        return fmi2OK;                                                                          \
    }
#define SET(call, ctype, type, convert)                                                               \
    fmi2Status call(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const ctype value[]) \
    {                                                                                                 \
        tp_instance* inst = c;                                                                        \
        if (tp_check_set(inst, #call, vr, nvr, value, type, TYPE_NAMES[type])) return fmi2Error;      \
        for (size_t k = 0; k < nvr; ++k) inst->v[vr[k]] = convert(value[k]);                          \
        return fmi2OK; /* a non-finite input fails the next doStep, naming it */                     \
    }
#define AS_REAL(x) (x)
#define AS_INTEGER(x) ((fmi2Integer)(x))
#define AS_BOOLEAN(x) ((x) != 0.0 ? fmi2True : fmi2False)
#define FROM_INTEGER(x) ((double)(x))
#define FROM_BOOLEAN(x) ((x) ? 1.0 : 0.0)

GET(fmi2GetReal, fmi2Real, TP_REAL, AS_REAL)
GET(fmi2GetInteger, fmi2Integer, TP_INTEGER, AS_INTEGER)
GET(fmi2GetBoolean, fmi2Boolean, TP_BOOLEAN, AS_BOOLEAN)
SET(fmi2SetReal, fmi2Real, TP_REAL, AS_REAL)
SET(fmi2SetInteger, fmi2Integer, TP_INTEGER, FROM_INTEGER)
SET(fmi2SetBoolean, fmi2Boolean, TP_BOOLEAN, FROM_BOOLEAN)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    tp_instance* inst = c; /* the texts stay until they are set again, the instance reset or a state set */
    if (tp_check_get(inst, "fmi2GetString", vr, nvr, value, TP_STRING, TYPE_NAMES[TP_STRING])) return fmi2Error;
    for (size_t k = 0; k < nvr; ++k) value[k] = inst->texts[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return (fmi2Status)tp_set_texts(c, "fmi2SetString", vr, nvr, value, TYPE_NAMES[TP_STRING]);
}

/* ---- FMU state -------------------------------------------------------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) { return (fmi2Status)tp_get_state(c, state); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    return (fmi2Status)tp_set_state(c, "fmi2SetFMUstate", state);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state) { return (fmi2Status)tp_free_state(c, state); }

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size)
{
    return (fmi2Status)tp_serialized_size(c, state, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    return (fmi2Status)tp_serialize(c, state, bytes, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate* state)
{
    return (fmi2Status)tp_deserialize(c, "fmi2DeSerializeFMUstate", bytes, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return (fmi2Status)tp_refuse(c, "fmi2GetDirectionalDerivative is not provided");
}

/* ---- co-simulation ---------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return (fmi2Status)tp_refuse(c, "fmi2SetRealInputDerivatives: canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return (fmi2Status)tp_refuse(c, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)tp_do_step(c, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return (fmi2Status)tp_refuse(c, "fmi2CancelStep: doStep is synchronous");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value)
{
    (void)s, (void)value;
    return (fmi2Status)tp_refuse(c, "fmi2GetStatus: no asynchronous step is pending (doStep is synchronous)");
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
