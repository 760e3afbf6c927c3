/* A plain C host that misuses an FMI 2.0 co-simulation FMU on purpose: 29 wrong calls and bad
 * arguments, each in a fresh instance, and prints a line per case:
 *     <case>\t<status returned>\t<messages logged at error level>\t<output unchanged: 1 or 0>
 * (tests/fmus/test_conformance.py reads it; the Python twin of this host is tests/fmus/conformance_probe.py).
 *
 * usage: misuse LIBRARY RESOURCE_URI GUID REAL_INPUT_VR REAL_OUTPUT_VR FIXED_REAL_PARAMETER_VR INTEGER_VR [FIRST]
 * (a pythonfmu FMU needs libpython preloaded and its packages on PYTHONPATH, as for host.c)
 *
 * FIRST: the index of the first case to run (default 0). A case answered by fmi2Fatal ends the
 * run, as FMI 2.0 (section 2.1.3) asks of a host: "it is not possible to call any other function
 * for any of the FMU instances", so the output is not read again ("-" in the last column), the
 * instance is not freed, and the process ends with _Exit, running none of the library's
 * destructors. The caller starts a new process at the next case. (pythonfmu 0.7 releases its
 * Python objects when it turns an exception into fmi2Fatal and again in fmi2FreeInstance; a host
 * that goes on calling corrupts the interpreter: about 1 in 40 such runs crashed at exit.)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamic_library.h"
#include "fmi2Functions.h"

#define H 1e-4
#define UNKNOWN_VR 999999u

static int errors_logged = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env, (void)instance, (void)category, (void)message;
    if (status >= fmi2Error) ++errors_logged;
}

static struct {
    fmi2InstantiateTYPE* instantiate;
    fmi2FreeInstanceTYPE* free_instance;
    fmi2SetupExperimentTYPE* setup;
    fmi2EnterInitializationModeTYPE* enter;
    fmi2ExitInitializationModeTYPE* exit_;
    fmi2TerminateTYPE* terminate;
    fmi2DoStepTYPE* step;
    fmi2GetRealTYPE* get_real;
    fmi2SetRealTYPE* set_real;
    fmi2GetIntegerTYPE* get_integer;
    fmi2SetIntegerTYPE* set_integer;
    fmi2GetBooleanTYPE* get_boolean;
    fmi2SetBooleanTYPE* set_boolean;
    fmi2GetStringTYPE* get_string;
    fmi2GetRealOutputDerivativesTYPE* get_derivatives;
    fmi2SetRealInputDerivativesTYPE* set_derivatives;
    fmi2CancelStepTYPE* cancel;
    fmi2GetStatusTYPE* get_status;
    fmi2SetFMUstateTYPE* set_state;
    fmi2DeSerializeFMUstateTYPE* deserialize;
} api;

static fmi2ValueReference input_vr, output_vr, fixed_vr, integer_vr;
static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
static const char *resources, *guid;

enum state { INSTANTIATED, INITIALISING, STEPPING, TERMINATED };

static fmi2Component start(enum state state)
{
    fmi2Component c = api.instantiate("dut", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2True);
    if (!c || state == INSTANTIATED) return c;
    api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    api.enter(c);
    if (state == INITIALISING) return c;
    api.exit_(c);
    api.step(c, 0.0, H, fmi2True);
    if (state == TERMINATED) api.terminate(c);
    return c;
}

/* the cases: each makes one wrong call on an instance in its state */
#define CASE(name) static fmi2Status name(fmi2Component c)
CASE(get_real_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2Real v; return api.get_real(c, &vr, 1, &v); }
CASE(set_real_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2Real v = 1; return api.set_real(c, &vr, 1, &v); }
CASE(get_integer_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2Integer v; return api.get_integer(c, &vr, 1, &v); }
CASE(set_integer_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2Integer v = 1; return api.set_integer(c, &vr, 1, &v); }
CASE(get_boolean_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2Boolean v; return api.get_boolean(c, &vr, 1, &v); }
CASE(set_boolean_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2Boolean v = 1; return api.set_boolean(c, &vr, 1, &v); }
CASE(get_string_unknown) { fmi2ValueReference vr = UNKNOWN_VR; fmi2String v; return api.get_string(c, &vr, 1, &v); }
CASE(set_output) { fmi2Real v = 1; return api.set_real(c, &output_vr, 1, &v); }
CASE(set_fixed) { fmi2Real v = 1; return api.set_real(c, &fixed_vr, 1, &v); }
CASE(get_real_of_integer) { fmi2Real v; return api.get_real(c, &integer_vr, 1, &v); }
CASE(set_real_of_integer) { fmi2Real v = 1; return api.set_real(c, &integer_vr, 1, &v); }
CASE(step_negative) { return api.step(c, H, -H, fmi2True); }
CASE(step_zero) { return api.step(c, H, 0.0, fmi2True); }
CASE(step_nan) { return api.step(c, H, NAN, fmi2True); }
CASE(step_gap) { return api.step(c, 6 * H, H, fmi2True); }
CASE(step_back) { return api.step(c, -H, H, fmi2True); }
CASE(step_at_start) { return api.step(c, 0.0, H, fmi2True); }
CASE(step_after) { return api.step(c, H, H, fmi2True); }
CASE(setup_again) { return api.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0); }
CASE(enter_again) { return api.enter(c); }
CASE(exit_again) { return api.exit_(c); }
CASE(get_derivatives) { fmi2Integer order = 1; fmi2Real v; return api.get_derivatives(c, &output_vr, 1, &order, &v); }
CASE(set_derivatives) { fmi2Integer order = 1; fmi2Real v = 1; return api.set_derivatives(c, &input_vr, 1, &order, &v); }
CASE(cancel_step) { return api.cancel(c); }
CASE(get_status) { fmi2Status s; return api.get_status(c, fmi2DoStepStatus, &s); }
CASE(set_null_state) { return api.set_state(c, NULL); }
CASE(deserialise_garbage) { fmi2Byte bytes[16] = "not a state at 1"; fmi2FMUstate s = NULL; return api.deserialize(c, bytes, 16, &s); }

static const struct { const char* name; enum state state; fmi2Status (*call)(fmi2Component); } CASES[] = {
    {"get Real, unknown reference", STEPPING, get_real_unknown},
    {"set Real, unknown reference", STEPPING, set_real_unknown},
    {"get Integer, unknown reference", STEPPING, get_integer_unknown},
    {"set Integer, unknown reference", STEPPING, set_integer_unknown},
    {"get Boolean, unknown reference", STEPPING, get_boolean_unknown},
    {"set Boolean, unknown reference", STEPPING, set_boolean_unknown},
    {"get String, unknown reference", STEPPING, get_string_unknown},
    {"set Real on an output", STEPPING, set_output},
    {"set a fixed parameter in step mode", STEPPING, set_fixed},
    {"get Real of a non-Real variable", STEPPING, get_real_of_integer},
    {"set Real of a non-Real variable", STEPPING, set_real_of_integer},
    {"do step, negative step size", STEPPING, step_negative},
    {"do step, zero step size", STEPPING, step_zero},
    {"do step, NaN step size", STEPPING, step_nan},
    {"do step, a gap in the communication points", STEPPING, step_gap},
    {"do step, back in time", STEPPING, step_back},
    {"do step before initialisation", INSTANTIATED, step_at_start},
    {"do step in initialisation mode", INITIALISING, step_at_start},
    {"do step after terminate", TERMINATED, step_after},
    {"setup experiment in step mode", STEPPING, setup_again},
    {"enter initialisation in step mode", STEPPING, enter_again},
    {"exit initialisation in step mode", STEPPING, exit_again},
    {"exit initialisation before entering it", INSTANTIATED, exit_again},
    {"get output derivatives", STEPPING, get_derivatives},
    {"set input derivatives", STEPPING, set_derivatives},
    {"cancel step without an asynchronous step", STEPPING, cancel_step},
    {"get status of an asynchronous step", STEPPING, get_status},
    {"set FMU state to null", STEPPING, set_null_state},
    {"deserialise garbage as FMU state", STEPPING, deserialise_garbage},
};

int main(int argc, char** argv)
{
    if (argc != 8 && argc != 9) {
        fprintf(stderr, "usage: misuse LIBRARY RESOURCE_URI GUID INPUT_VR OUTPUT_VR FIXED_VR INTEGER_VR [FIRST]\n");
        return 2;
    }
    void* library = open_library(argv[1]);
    resources = argv[2];
    guid = argv[3];
    input_vr = (fmi2ValueReference)atoi(argv[4]);
    output_vr = (fmi2ValueReference)atoi(argv[5]);
    fixed_vr = (fmi2ValueReference)atoi(argv[6]);
    integer_vr = (fmi2ValueReference)atoi(argv[7]);
    const size_t first = argc == 9 ? (size_t)atoi(argv[8]) : 0;
    api.instantiate = symbol(library, "fmi2Instantiate");
    api.free_instance = symbol(library, "fmi2FreeInstance");
    api.setup = symbol(library, "fmi2SetupExperiment");
    api.enter = symbol(library, "fmi2EnterInitializationMode");
    api.exit_ = symbol(library, "fmi2ExitInitializationMode");
    api.terminate = symbol(library, "fmi2Terminate");
    api.step = symbol(library, "fmi2DoStep");
    api.get_real = symbol(library, "fmi2GetReal");
    api.set_real = symbol(library, "fmi2SetReal");
    api.get_integer = symbol(library, "fmi2GetInteger");
    api.set_integer = symbol(library, "fmi2SetInteger");
    api.get_boolean = symbol(library, "fmi2GetBoolean");
    api.set_boolean = symbol(library, "fmi2SetBoolean");
    api.get_string = symbol(library, "fmi2GetString");
    api.get_derivatives = symbol(library, "fmi2GetRealOutputDerivatives");
    api.set_derivatives = symbol(library, "fmi2SetRealInputDerivatives");
    api.cancel = symbol(library, "fmi2CancelStep");
    api.get_status = symbol(library, "fmi2GetStatus");
    api.set_state = symbol(library, "fmi2SetFMUstate");
    api.deserialize = symbol(library, "fmi2DeSerializeFMUstate");

    for (size_t k = first; k < sizeof CASES / sizeof CASES[0]; ++k) {
        fmi2Component c = start(CASES[k].state);
        if (!c) {
            fprintf(stderr, "fmi2Instantiate failed\n");
            return 1;
        }
        fmi2Real before = 0.0, after = 0.0;
        if (CASES[k].state != INSTANTIATED) api.get_real(c, &output_vr, 1, &before);
        errors_logged = 0;
        const fmi2Status status = CASES[k].call(c);
        const int logged = errors_logged;
        if (status == fmi2Fatal) { /* no further call to any instance (FMI 2.0, 2.1.3) */
            printf("%s\t%d\t%d\t-\n", CASES[k].name, (int)status, logged);
            fflush(stdout);
            _Exit(0);
        }
        if (CASES[k].state != INSTANTIATED) api.get_real(c, &output_vr, 1, &after);
        printf("%s\t%d\t%d\t%d\n", CASES[k].name, (int)status, logged,
               before == after || (isnan(before) && isnan(after)));
        api.free_instance(c);
    }
    /* a pythonfmu FMU: release its interpreter state before exit (as host.c does; docs/fmus.md) */
    release_pythonfmu(library);
    return 0;
}
