/* A host that is not a Python process: load an FMI 2.0 co-simulation FMU through its
 * C API, set constant inputs, step it and print an output after every step.
 *
 * usage: host LIBRARY RESOURCE_URI GUID STEPS STEP_SIZE OUTPUT_VR [INPUT_VR=VALUE ...]
 *
 * A pythonfmu FMU needs the host to provide libpython (LD_PRELOAD) and a Python path
 * with the FMU's packages (PYTHONPATH); see docs/third-party.md. Before exiting, the
 * host releases pythonfmu's global state through its exported finalizePythonInterpreter
 * (pythonfmu 0.7 otherwise frees it twice at exit).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamic_library.h" /* (also for Windows: cross-built and run under wine, tests/native/test_native_cross.py) */
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)category;
    fprintf(stderr, "[%s status %d] %s\n", instance ? instance : "", (int)status, message ? message : "");
}

#define LOAD(name) name##TYPE* name = (name##TYPE*)symbol(library, #name);

/* the inputs VR=VALUE: their value references and values (room for one at least) */
static void read_inputs(int n, char** specs, fmi2ValueReference** vrs, fmi2Real** values)
{
    *vrs = calloc((size_t)n + 1, sizeof **vrs);
    *values = calloc((size_t)n + 1, sizeof **values);
    for (int k = 0; k < n; ++k) {
        char* eq = strchr(specs[k], '=');
        if (!eq) {
            fprintf(stderr, "input %s is not VR=VALUE\n", specs[k]);
            exit(2);
        }
        *eq = '\0';
        (*vrs)[k] = (fmi2ValueReference)atoi(specs[k]);
        (*values)[k] = atof(eq + 1);
    }
}

int main(int argc, char** argv)
{
    if (argc < 7) {
        fprintf(stderr, "usage: host LIBRARY RESOURCE_URI GUID STEPS STEP_SIZE OUTPUT_VR [VR=VALUE ...]\n");
        return 2;
    }
    void* library = open_library(argv[1]);
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)

    int steps = atoi(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference output = (fmi2ValueReference)atoi(argv[6]);
    int n_inputs = argc - 7;
    fmi2ValueReference* vrs;
    fmi2Real* values;
    read_inputs(n_inputs, argv + 7, &vrs, &values);

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("c_host", fmi2CoSimulation, argv[3], argv[2], &callbacks,
                                      fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 1;
    }
    int failed = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK
              || fmi2EnterInitializationMode(c) != fmi2OK
              || fmi2SetReal(c, vrs, (size_t)n_inputs, values) != fmi2OK
              || fmi2ExitInitializationMode(c) != fmi2OK;
    for (int k = 0; !failed && k < steps; ++k) {
        fmi2Real out = 0.0;
        failed = fmi2SetReal(c, vrs, (size_t)n_inputs, values) != fmi2OK
              || fmi2DoStep(c, k * h, h, fmi2True) != fmi2OK
              || fmi2GetReal(c, &output, 1, &out) != fmi2OK;
        if (!failed)
            printf("%.17g\n", out);
    }
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    release_pythonfmu(library);
    free(vrs);
    free(values);
    return failed ? 1 : 0;
}
