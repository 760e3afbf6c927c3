/* A host that sets parameters in initialisation mode only and Real inputs before every step:
 *   init_params_host LIBRARY RESOURCE_URI GUID STEPS STEP_SIZE OUTPUT_VR [p|b|i:VR=VALUE | r:VR=VALUE[:SLOPE] ...]
 * p, b, i: a Real, Boolean or Integer parameter, set in initialisation mode; r: a Real input, set
 * before every step to VALUE + SLOPE t (moving inputs: every sample a fresh measurement). It prints
 * the output after each step. For the native FMUs' runs under the sanitizers
 * (tests/line_speed/test_native_line_speed.py, tests/controller/test_native_speed_reference.py). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "dynamic_library.h"
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)category;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, name, message);
}
#define LOAD(f) f##TYPE* f = (f##TYPE*)symbol(library, #f);
int main(int argc, char** argv) {
    if (argc < 7) return 2;
    void* library = open_library(argv[1]);
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2SetBoolean) LOAD(fmi2SetInteger)
    LOAD(fmi2DoStep) LOAD(fmi2GetReal)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    const int steps = atoi(argv[4]);
    const double h = atof(argv[5]);
    const fmi2ValueReference output = (fmi2ValueReference)atoi(argv[6]);
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("c_host", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False,
                                      fmi2False);
    if (!c) return 1;
    int failed = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
                 fmi2EnterInitializationMode(c) != fmi2OK;
    for (int pass = 0; pass <= steps && !failed; ++pass) {
        const double t = pass > 0 ? (pass - 1) * h : 0.0;
        for (int k = 7; k < argc && !failed; ++k) {
            const char kind = argv[k][0];
            const fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[k] + 2);
            const char* value = strchr(argv[k], '=') + 1;
            if (pass > 0 && kind != 'r') continue;
            if (kind == 'b') {
                const fmi2Boolean x = atoi(value) != 0;
                failed = fmi2SetBoolean(c, &vr, 1, &x) != fmi2OK;
            } else if (kind == 'i') {
                const fmi2Integer x = atoi(value);
                failed = fmi2SetInteger(c, &vr, 1, &x) != fmi2OK;
            } else {
                const char* slope = kind == 'r' ? strchr(value, ':') : NULL;
                const fmi2Real x = atof(value) + (slope ? atof(slope + 1) * t : 0.0);
                failed = fmi2SetReal(c, &vr, 1, &x) != fmi2OK;
            }
        }
        if (failed) break;
        if (pass == 0) {
            failed = fmi2ExitInitializationMode(c) != fmi2OK;
            continue;
        }
        fmi2Real out = 0.0;
        failed = fmi2DoStep(c, t, h, fmi2True) != fmi2OK || fmi2GetReal(c, &output, 1, &out) != fmi2OK;
        if (!failed) printf("%.17g\n", out);
    }
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    return failed ? 1 : 0;
}
