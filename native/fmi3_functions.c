/* The FMI 3.0 functions on the shell (fmu_shell.h), for a co-simulation FMU: the same
 * instance, state machine, checks and messages as the FMI 2.0 build (fmi2_functions.c),
 * with FMI 3.0's types (Real is fmi3Float64, Integer fmi3Int32, Boolean fmi3Boolean).
 *
 * The binary exports every function of fmi3Functions.h (fmpy binds them all): those of
 * what these FMUs are not (event mode, clocks, model exchange, scheduled execution) are in
 * fmi3_refusals.c (docs/native.md, "FMI 3.0"). */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_shell.h"

static const char* const TYPE_NAMES[] = {"Float64", "Int32", "Boolean", "String"};

/* FMI 3.0's logger takes the message as it is (no format, no instance name: the environment
 * tells the host whose it is) */
void tp_fmi3_emit(const tp_instance* inst, int status, const char* category, const char* text)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)inst->logger;
    logger(inst->environment, (fmi3Status)status, category, text);
}

/* ---- inquiry, instantiation ------------------------------------------------------- */
const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    (void)nCategories, (void)categories;
    if (!instance) return fmi3Error;
    ((tp_instance*)instance)->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath, (void)visible, (void)earlyReturnAllowed, (void)requiredIntermediateVariables;
    (void)intermediateUpdate; /* providesIntermediateUpdate is false: no intermediate variables */
    tp_instance probe = tp_probe(instanceName, (void (*)(void))logMessage, tp_fmi3_emit, instanceEnvironment,
                                 TYPE_NAMES);
    if (!instanceName || !*instanceName) {
        tp_log(&probe, TP_ERROR, "fmi3InstantiateCoSimulation: the instance name is missing");
        return NULL;
    }
    if (eventModeUsed) {
        tp_log(&probe, TP_ERROR, "%s: fmi3InstantiateCoSimulation: %s has no event mode (hasEventMode is false)",
               instanceName, TP_MODEL.identifier);
        return NULL;
    }
    if (nRequiredIntermediateVariables) {
        tp_log(&probe, TP_ERROR, "%s: fmi3InstantiateCoSimulation: %s provides no intermediate update",
               instanceName, TP_MODEL.identifier);
        return NULL;
    }
    probe.logging_on = loggingOn;
    return tp_instantiate(&probe, "fmi3InstantiateCoSimulation", "instantiation token", instantiationToken);
}

void fmi3FreeInstance(fmi3Instance instance) { tp_free_instance(instance); }

/* ---- initialisation, termination, reset ----------------------------------------- */
fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    const char* call = "fmi3EnterInitializationMode";
    const int status = tp_setup(instance, call, startTime); /* FMI 2.0's fmi2SetupExperiment, then entering */
    return (fmi3Status)(status != TP_OK ? status : tp_enter_initialization(instance, call));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return (fmi3Status)tp_exit_initialization(instance, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) { return (fmi3Status)tp_terminate(instance, "fmi3Terminate"); }
fmi3Status fmi3Reset(fmi3Instance instance) { return (fmi3Status)tp_reset(instance); }

/* ---- get and set: every reference checked first, then the values copied ------------ */
static int check_count(tp_instance* inst, const char* call, size_t nvr, size_t n_values)
{
    if (!inst || nvr == n_values) return 0;
    tp_log(inst, TP_ERROR, "%s: %s: %zu values for %zu value references (these variables are scalars)", inst->name,
           call, n_values, nvr);
    return 1;
}

#define GET(call, ctype, type, type_name, convert)                                                             \
    fmi3Status call(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, ctype values[],          \
                    size_t nValues)                                                                            \
    {                                                                                                          \
        tp_instance* inst = instance;                                                                          \
        if (tp_check_get(inst, #call, vr, nvr, values, type, type_name) || check_count(inst, #call, nvr, nValues)) \
            return fmi3Error;                                                                                  \
        for (size_t k = 0; k < nvr; ++k) values[k] = convert(inst->v[vr[k]]);                                  \
        return fmi3OK;                                                                                         \
    }
#define SET(call, ctype, type, type_name, convert)                                                             \
    fmi3Status call(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const ctype values[],    \
                    size_t nValues)                                                                            \
    {                                                                                                          \
        tp_instance* inst = instance;                                                                          \
        if (tp_check_set(inst, #call, vr, nvr, values, type, type_name) || check_count(inst, #call, nvr, nValues)) \
            return fmi3Error;                                                                                  \
        for (size_t k = 0; k < nvr; ++k) inst->v[vr[k]] = convert(values[k]);                                  \
        return fmi3OK; /* a non-finite input fails the next doStep, naming it */                              \
    }
#define AS_FLOAT64(x) (x)
#define AS_INT32(x) ((fmi3Int32)(x))
#define AS_BOOLEAN(x) ((x) != 0.0)
#define FROM_INT32(x) ((double)(x))
#define FROM_BOOLEAN(x) ((x) ? 1.0 : 0.0)

GET(fmi3GetInt32, fmi3Int32, TP_INTEGER, "Int32", AS_INT32)
GET(fmi3GetBoolean, fmi3Boolean, TP_BOOLEAN, "Boolean", AS_BOOLEAN)
SET(fmi3SetFloat64, fmi3Float64, TP_REAL, "Float64", AS_FLOAT64)
SET(fmi3SetInt32, fmi3Int32, TP_INTEGER, "Int32", FROM_INT32)
SET(fmi3SetBoolean, fmi3Boolean, TP_BOOLEAN, "Boolean", FROM_BOOLEAN)
/* FMI 3.0's independent variable, time: the value reference after the model's variables
 * (cosim/fmu/fmi3_description.py), read as the instance's time */
static int is_time(const tp_instance* inst, fmi3ValueReference vr)
{
    return vr == (fmi3ValueReference)inst->model->n_variables;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    tp_instance* inst = instance;
    const char* call = "fmi3GetFloat64";
    if (!inst || tp_refuse_mode(inst, call, TP_GETTERS) || check_count(inst, call, nvr, nValues)) return fmi3Error;
    if (nvr && (!vr || !values)) return fmi3Error;
    for (size_t k = 0; k < nvr; ++k)
        if (!is_time(inst, vr[k]) && tp_check_get(inst, call, &vr[k], 1, &values[k], TP_REAL, "Float64"))
            return fmi3Error;
    for (size_t k = 0; k < nvr; ++k) values[k] = is_time(inst, vr[k]) ? inst->core->time : inst->v[vr[k]];
    return fmi3OK;
}

/* the types none of these models has: any reference is refused, as one of another type */
GET(fmi3GetFloat32, fmi3Float32, TP_NO_TYPE, "Float32", (fmi3Float32))
GET(fmi3GetInt8, fmi3Int8, TP_NO_TYPE, "Int8", (fmi3Int8))
GET(fmi3GetUInt8, fmi3UInt8, TP_NO_TYPE, "UInt8", (fmi3UInt8))
GET(fmi3GetInt16, fmi3Int16, TP_NO_TYPE, "Int16", (fmi3Int16))
GET(fmi3GetUInt16, fmi3UInt16, TP_NO_TYPE, "UInt16", (fmi3UInt16))
GET(fmi3GetUInt32, fmi3UInt32, TP_NO_TYPE, "UInt32", (fmi3UInt32))
GET(fmi3GetInt64, fmi3Int64, TP_NO_TYPE, "Int64", (fmi3Int64))
GET(fmi3GetUInt64, fmi3UInt64, TP_NO_TYPE, "UInt64", (fmi3UInt64))
SET(fmi3SetFloat32, fmi3Float32, TP_NO_TYPE, "Float32", (double))
SET(fmi3SetInt8, fmi3Int8, TP_NO_TYPE, "Int8", (double))
SET(fmi3SetUInt8, fmi3UInt8, TP_NO_TYPE, "UInt8", (double))
SET(fmi3SetInt16, fmi3Int16, TP_NO_TYPE, "Int16", (double))
SET(fmi3SetUInt16, fmi3UInt16, TP_NO_TYPE, "UInt16", (double))
SET(fmi3SetUInt32, fmi3UInt32, TP_NO_TYPE, "UInt32", (double))
SET(fmi3SetInt64, fmi3Int64, TP_NO_TYPE, "Int64", (double))
SET(fmi3SetUInt64, fmi3UInt64, TP_NO_TYPE, "UInt64", (double))

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
{
    (void)nValues;
    return (fmi3Status)(tp_check_get(instance, "fmi3GetString", vr, nvr, values, TP_NO_TYPE, "String") ? TP_ERROR
                                                                                                       : TP_OK);
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues)
{
    (void)nValues;
    return (fmi3Status)(tp_check_set(instance, "fmi3SetString", vr, nvr, values, TP_NO_TYPE, "String") ? TP_ERROR
                                                                                                       : TP_OK);
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)valueSizes, (void)nValues;
    return (fmi3Status)(tp_check_get(instance, "fmi3GetBinary", vr, nvr, values, TP_NO_TYPE, "Binary") ? TP_ERROR
                                                                                                       : TP_OK);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes, (void)nValues;
    return (fmi3Status)(tp_check_set(instance, "fmi3SetBinary", vr, nvr, values, TP_NO_TYPE, "Binary") ? TP_ERROR
                                                                                                       : TP_OK);
}

/* ---- FMU state -------------------------------------------------------------------- */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState* state)
{
    return (fmi3Status)tp_get_state(instance, state);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    return (fmi3Status)tp_set_state(instance, "fmi3SetFMUState", state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState* state)
{
    return (fmi3Status)tp_free_state(instance, state);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t* size)
{
    return (fmi3Status)tp_serialized_size(instance, state, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte serializedState[], size_t size)
{
    return (fmi3Status)tp_serialize(instance, state, (char*)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState* state)
{
    return (fmi3Status)tp_deserialize(instance, "fmi3DeserializeFMUState", (const char*)serializedState, size, state);
}

/* ---- co-simulation ---------------------------------------------------------------- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return (fmi3Status)tp_refuse(instance, "fmi3EnterStepMode: hasEventMode is false (fmi3ExitInitializationMode "
                                           "enters step mode)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr, (void)nvr, (void)orders, (void)values, (void)nValues;
    return (fmi3Status)tp_refuse(instance, "fmi3GetOutputDerivatives: maxOutputDerivativeOrder is 0");
}

/* FMI 3.0, 4.2.4: the step is taken whole or not at all; on a failure (fmi3Discard) the FMU
 * cannot go on, and says so with terminateSimulation */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn,
                      fmi3Float64* lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    tp_instance* inst = instance;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return (fmi3Status)tp_refuse(inst, "fmi3DoStep: an output argument is NULL");
    const int status = tp_do_step(inst, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = status == TP_DISCARD;
    *lastSuccessfulTime = inst ? inst->core->time : currentCommunicationPoint;
    return (fmi3Status)status;
}
