/* misuse.c's FMI 3.0 twin: a plain C host that misuses an FMI 3.0 co-simulation FMU on purpose,
 * each wrong call in a fresh instance, and prints a line per case:
 *     <case>\t<status returned>\t<messages logged at error level>\t<output unchanged: 1 or 0>
 * (tests/native/test_native_fmi3.py reads it). The cases are misuse.c's, in FMI 3.0's calls (Real is
 * Float64, Integer Int32; fmi3EnterInitializationMode takes fmi2SetupExperiment's start time),
 * and those FMI 3.0 adds: a count of values that is not the count of references, the types, the
 * clocks, event and step mode of an FMU that has none.
 *
 * usage: misuse3 LIBRARY RESOURCE_PATH TOKEN INPUT_VR OUTPUT_VR FIXED_VR INTEGER_VR TIME_VR
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamic_library.h"
#include "fmi3Functions.h"

#define H 1e-4
#define UNKNOWN_VR 999999u

static int errors_logged = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env, (void)category, (void)message;
    if (status >= fmi3Error) ++errors_logged;
}

static struct {
    fmi3InstantiateCoSimulationTYPE* instantiate;
    fmi3FreeInstanceTYPE* free_instance;
    fmi3EnterInitializationModeTYPE* enter;
    fmi3ExitInitializationModeTYPE* exit_;
    fmi3TerminateTYPE* terminate;
    fmi3DoStepTYPE* step;
    fmi3GetFloat64TYPE* get_float64;
    fmi3SetFloat64TYPE* set_float64;
    fmi3GetInt32TYPE* get_int32;
    fmi3SetInt32TYPE* set_int32;
    fmi3GetBooleanTYPE* get_boolean;
    fmi3SetBooleanTYPE* set_boolean;
    fmi3GetStringTYPE* get_string;
    fmi3GetFloat32TYPE* get_float32;
    fmi3GetOutputDerivativesTYPE* get_derivatives;
    fmi3EnterStepModeTYPE* enter_step_mode;
    fmi3EnterEventModeTYPE* enter_event_mode;
    fmi3GetClockTYPE* get_clock;
    fmi3UpdateDiscreteStatesTYPE* update_discrete_states;
    fmi3SetFMUStateTYPE* set_state;
    fmi3DeserializeFMUStateTYPE* deserialize;
} api;

static fmi3ValueReference input_vr, output_vr, fixed_vr, integer_vr, time_vr;
static const char *resources, *token;

enum state { INSTANTIATED, INITIALISING, STEPPING, TERMINATED };

static fmi3Status step(fmi3Instance c, double t, double h)
{
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    return api.step(c, t, h, fmi3True, &event, &terminate, &early, &last);
}

static fmi3Instance start(enum state state)
{
    fmi3Instance c = api.instantiate("dut", token, resources, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0,
                                     NULL, logger, NULL);
    if (!c || state == INSTANTIATED) return c;
    api.enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
    if (state == INITIALISING) return c;
    api.exit_(c);
    step(c, 0.0, H);
    if (state == TERMINATED) api.terminate(c);
    return c;
}

/* the cases: each makes one wrong call on an instance in its state */
#define CASE(name) static fmi3Status name(fmi3Instance c)
CASE(get_float64_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3Float64 v; return api.get_float64(c, &vr, 1, &v, 1); }
CASE(set_float64_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3Float64 v = 1; return api.set_float64(c, &vr, 1, &v, 1); }
CASE(get_int32_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3Int32 v; return api.get_int32(c, &vr, 1, &v, 1); }
CASE(set_int32_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3Int32 v = 1; return api.set_int32(c, &vr, 1, &v, 1); }
CASE(get_boolean_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3Boolean v; return api.get_boolean(c, &vr, 1, &v, 1); }
CASE(set_boolean_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3Boolean v = 1; return api.set_boolean(c, &vr, 1, &v, 1); }
CASE(get_string_unknown) { fmi3ValueReference vr = UNKNOWN_VR; fmi3String v; return api.get_string(c, &vr, 1, &v, 1); }
CASE(set_output) { fmi3Float64 v = 1; return api.set_float64(c, &output_vr, 1, &v, 1); }
CASE(set_fixed) { fmi3Float64 v = 1; return api.set_float64(c, &fixed_vr, 1, &v, 1); }
CASE(set_time) { fmi3Float64 v = 1; return api.set_float64(c, &time_vr, 1, &v, 1); }
CASE(get_float64_of_integer) { fmi3Float64 v; return api.get_float64(c, &integer_vr, 1, &v, 1); }
CASE(set_float64_of_integer) { fmi3Float64 v = 1; return api.set_float64(c, &integer_vr, 1, &v, 1); }
CASE(get_float32) { fmi3Float32 v; return api.get_float32(c, &output_vr, 1, &v, 1); }
CASE(get_too_many) { fmi3Float64 v[2]; return api.get_float64(c, &output_vr, 1, v, 2); }
CASE(set_too_few) { fmi3Float64 v = 1; return api.set_float64(c, &input_vr, 1, &v, 0); }
CASE(step_negative) { return step(c, H, -H); }
CASE(step_zero) { return step(c, H, 0.0); }
CASE(step_nan) { return step(c, H, NAN); }
CASE(step_gap) { return step(c, 6 * H, H); }
CASE(step_back) { return step(c, -H, H); }
CASE(step_at_start) { return step(c, 0.0, H); }
CASE(step_after) { return step(c, H, H); }
CASE(enter_again) { return api.enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0); }
CASE(exit_again) { return api.exit_(c); }
CASE(enter_step_mode) { return api.enter_step_mode(c); }
CASE(enter_event_mode) { return api.enter_event_mode(c); }
CASE(get_clock) { fmi3Clock v; return api.get_clock(c, &output_vr, 1, &v); }
CASE(update_discrete_states)
{
    fmi3Boolean a, b, d, e, f;
    fmi3Float64 t;
    return api.update_discrete_states(c, &a, &b, &d, &e, &f, &t);
}
CASE(get_derivatives) { fmi3Int32 order = 1; fmi3Float64 v; return api.get_derivatives(c, &output_vr, 1, &order, &v, 1); }
CASE(set_null_state) { return api.set_state(c, NULL); }
CASE(deserialise_garbage) { fmi3Byte bytes[16] = "not a state at 1"; fmi3FMUState s = NULL; return api.deserialize(c, bytes, 16, &s); }

static const struct { const char* name; enum state state; fmi3Status (*call)(fmi3Instance); } CASES[] = {
    {"get Float64, unknown reference", STEPPING, get_float64_unknown},
    {"set Float64, unknown reference", STEPPING, set_float64_unknown},
    {"get Int32, unknown reference", STEPPING, get_int32_unknown},
    {"set Int32, unknown reference", STEPPING, set_int32_unknown},
    {"get Boolean, unknown reference", STEPPING, get_boolean_unknown},
    {"set Boolean, unknown reference", STEPPING, set_boolean_unknown},
    {"get String, unknown reference", STEPPING, get_string_unknown},
    {"set Float64 on an output", STEPPING, set_output},
    {"set a fixed parameter in step mode", STEPPING, set_fixed},
    {"set the independent variable", STEPPING, set_time},
    {"get Float64 of a non-Float64 variable", STEPPING, get_float64_of_integer},
    {"set Float64 of a non-Float64 variable", STEPPING, set_float64_of_integer},
    {"get Float32 of a Float64 variable", STEPPING, get_float32},
    {"get two values of one reference", STEPPING, get_too_many},
    {"set no value for one reference", STEPPING, set_too_few},
    {"do step, negative step size", STEPPING, step_negative},
    {"do step, zero step size", STEPPING, step_zero},
    {"do step, NaN step size", STEPPING, step_nan},
    {"do step, a gap in the communication points", STEPPING, step_gap},
    {"do step, back in time", STEPPING, step_back},
    {"do step before initialisation", INSTANTIATED, step_at_start},
    {"do step in initialisation mode", INITIALISING, step_at_start},
    {"do step after terminate", TERMINATED, step_after},
    {"enter initialisation in step mode", STEPPING, enter_again},
    {"exit initialisation in step mode", STEPPING, exit_again},
    {"exit initialisation before entering it", INSTANTIATED, exit_again},
    {"enter step mode without event mode", STEPPING, enter_step_mode},
    {"enter event mode without event mode", STEPPING, enter_event_mode},
    {"get a clock of an FMU without clocks", STEPPING, get_clock},
    {"update discrete states without event mode", STEPPING, update_discrete_states},
    {"get output derivatives", STEPPING, get_derivatives},
    {"set FMU state to null", STEPPING, set_null_state},
    {"deserialise garbage as FMU state", STEPPING, deserialise_garbage},
};

static void bind(void* library)
{
    api.instantiate = symbol(library, "fmi3InstantiateCoSimulation");
    api.free_instance = symbol(library, "fmi3FreeInstance");
    api.enter = symbol(library, "fmi3EnterInitializationMode");
    api.exit_ = symbol(library, "fmi3ExitInitializationMode");
    api.terminate = symbol(library, "fmi3Terminate");
    api.step = symbol(library, "fmi3DoStep");
    api.get_float64 = symbol(library, "fmi3GetFloat64");
    api.set_float64 = symbol(library, "fmi3SetFloat64");
    api.get_int32 = symbol(library, "fmi3GetInt32");
    api.set_int32 = symbol(library, "fmi3SetInt32");
    api.get_boolean = symbol(library, "fmi3GetBoolean");
    api.set_boolean = symbol(library, "fmi3SetBoolean");
    api.get_string = symbol(library, "fmi3GetString");
    api.get_float32 = symbol(library, "fmi3GetFloat32");
    api.get_derivatives = symbol(library, "fmi3GetOutputDerivatives");
    api.enter_step_mode = symbol(library, "fmi3EnterStepMode");
    api.enter_event_mode = symbol(library, "fmi3EnterEventMode");
    api.get_clock = symbol(library, "fmi3GetClock");
    api.update_discrete_states = symbol(library, "fmi3UpdateDiscreteStates");
    api.set_state = symbol(library, "fmi3SetFMUState");
    api.deserialize = symbol(library, "fmi3DeserializeFMUState");
}

int main(int argc, char** argv)
{
    if (argc != 9) {
        fprintf(stderr, "usage: misuse3 LIBRARY RESOURCE_PATH TOKEN INPUT_VR OUTPUT_VR FIXED_VR INTEGER_VR TIME_VR\n");
        return 2;
    }
    void* library = open_library(argv[1]);
    resources = argv[2];
    token = argv[3];
    fmi3ValueReference* refs[] = {&input_vr, &output_vr, &fixed_vr, &integer_vr, &time_vr};
    for (int k = 0; k < 5; ++k) *refs[k] = (fmi3ValueReference)atoi(argv[4 + k]);
    bind(library);
    for (size_t k = 0; k < sizeof CASES / sizeof CASES[0]; ++k) {
        fmi3Instance c = start(CASES[k].state);
        if (!c) {
            fprintf(stderr, "fmi3InstantiateCoSimulation failed\n");
            return 1;
        }
        fmi3Float64 before = 0.0, after = 0.0;
        if (CASES[k].state != INSTANTIATED) api.get_float64(c, &output_vr, 1, &before, 1);
        errors_logged = 0;
        const fmi3Status status = CASES[k].call(c);
        const int logged = errors_logged;
        if (CASES[k].state != INSTANTIATED) api.get_float64(c, &output_vr, 1, &after, 1);
        printf("%s\t%d\t%d\t%d\n", CASES[k].name, (int)status, logged,
               before == after || (isnan(before) && isnan(after)));
        api.free_instance(c);
    }
    return 0;
}
