/* A plain C program that runs an SSP archive in Ecos through its C API (libecosc, the library
 * ecospy ships), with no Python in the process: tests/native/test_native_hosts.py runs the all-native
 * loop in it. It initialises the archive's parameter set "initialValues", steps one step at a
 * time and prints, after each step, the listed real variables (tab-separated, full precision).
 *
 * usage: ecos_host LIBECOSC SSP STEP STEPS INSTANCE::VARIABLE [...]
 * (the prototypes are libecosc's, as ecospy declares them; libecosc needs Intel TBB's
 * libtbb.so.12 on the library path) */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>

#include "dynamic_library.h"

typedef void* (*create_fn)(const char*, double);
typedef bool (*init_fn)(void*, double, const char*);
typedef double (*step_fn)(void*, size_t);
typedef bool (*get_real_fn)(void*, const char*, double*);
typedef bool (*simulation_fn)(void*);
typedef void (*destroy_fn)(void*);
typedef const char* (*last_error_fn)(void);
typedef void (*log_level_fn)(const char*);

int main(int argc, char** argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: ecos_host LIBECOSC SSP STEP STEPS INSTANCE::VARIABLE [...]\n");
        return 2;
    }
    void* lib = open_library(argv[1]);
    last_error_fn last_error = (last_error_fn)symbol(lib, "ecos_last_error_msg");
    ((log_level_fn)symbol(lib, "ecos_set_log_level"))("err"); /* stdout carries the values */
    void* simulation = ((create_fn)symbol(lib, "ecos_simulation_create_from_ssp"))(argv[2], atof(argv[3]));
    if (!simulation) {
        fprintf(stderr, "ecos_simulation_create_from_ssp failed: %s\n", last_error());
        return 1;
    }
    if (!((init_fn)symbol(lib, "ecos_simulation_init"))(simulation, 0.0, "initialValues")) {
        fprintf(stderr, "ecos_simulation_init failed: %s\n", last_error());
        return 1;
    }
    step_fn step = (step_fn)symbol(lib, "ecos_simulation_step");
    get_real_fn get_real = (get_real_fn)symbol(lib, "ecos_simulation_get_real");
    const long steps = atol(argv[4]);
    for (long s = 0; s < steps; ++s) {
        step(simulation, 1);
        for (int k = 5; k < argc; ++k) {
            double value = 0.0;
            if (!get_real(simulation, argv[k], &value)) {
                fprintf(stderr, "no variable %s: %s\n", argv[k], last_error());
                return 1;
            }
            printf("%s%.17g", k > 5 ? "\t" : "", value);
        }
        printf("\n");
    }
    ((simulation_fn)symbol(lib, "ecos_simulation_terminate"))(simulation);
    ((destroy_fn)symbol(lib, "ecos_simulation_destroy"))(simulation);
    return 0;
}
