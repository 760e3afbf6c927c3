/* A plain C program that runs an SSP archive in libcosim through its C API (libcosimc, the
 * library libcosimpy wraps), with no Python in the process: tests/native/test_native_hosts.py runs the
 * all-native loop in it. It steps the system one base step at a time and prints, after each
 * step, the listed real variables (tab-separated, full precision, one line a step).
 *
 * usage: libcosim_host LIBCOSIMC SSP STEPS SLAVE=VR [SLAVE=VR ...]
 * (the prototypes below are libcosimc's, as libcosimpy declares them) */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamic_library.h"

#define SLAVE_NAME_MAX_SIZE 1024

typedef struct {
    char name[SLAVE_NAME_MAX_SIZE];
    int index;
} slave_info;

typedef void* (*ssp_create_fn)(const char*, int, int64_t);
typedef void* (*observer_create_fn)(void);
typedef int (*add_observer_fn)(void*, void*);
typedef int (*step_fn)(void*, int64_t);
typedef int (*num_slaves_fn)(void*);
typedef int (*slave_infos_fn)(void*, slave_info*, size_t);
typedef int (*get_real_fn)(void*, int, const uint32_t*, size_t, double*);
typedef int (*destroy_fn)(void*);
typedef const char* (*last_error_fn)(void);

int main(int argc, char** argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: libcosim_host LIBCOSIMC SSP STEPS SLAVE=VR [SLAVE=VR ...]\n");
        return 2;
    }
    void* lib = open_library(argv[1]);
    last_error_fn last_error = (last_error_fn)symbol(lib, "cosim_last_error_message");
    ((int (*)(int))symbol(lib, "cosim_log_set_output_level"))(4); /* errors only: stdout carries the values */
    void* execution = ((ssp_create_fn)symbol(lib, "cosim_ssp_execution_create"))(argv[2], 0, 0);
    if (!execution) {
        fprintf(stderr, "cosim_ssp_execution_create failed: %s\n", last_error());
        return 1;
    }
    void* observer = ((observer_create_fn)symbol(lib, "cosim_last_value_observer_create"))();
    if (((add_observer_fn)symbol(lib, "cosim_execution_add_observer"))(execution, observer) != 0) return 1;
    const int n_slaves = ((num_slaves_fn)symbol(lib, "cosim_execution_get_num_slaves"))(execution);
    slave_info* infos = calloc((size_t)n_slaves, sizeof *infos);
    ((slave_infos_fn)symbol(lib, "cosim_execution_get_slave_infos"))(execution, infos, (size_t)n_slaves);
    const int n = argc - 4;
    int* slave = calloc((size_t)n, sizeof *slave);
    uint32_t* vr = calloc((size_t)n, sizeof *vr);
    for (int k = 0; k < n; ++k) {
        char* spec = argv[4 + k];
        char* eq = strchr(spec, '=');
        if (!eq) return 2;
        *eq = '\0';
        slave[k] = -1;
        for (int s = 0; s < n_slaves; ++s)
            if (strcmp(infos[s].name, spec) == 0) slave[k] = infos[s].index;
        if (slave[k] < 0) {
            fprintf(stderr, "no slave %s\n", spec);
            return 2;
        }
        vr[k] = (uint32_t)strtoul(eq + 1, NULL, 10);
    }
    step_fn step = (step_fn)symbol(lib, "cosim_execution_step");
    get_real_fn get_real = (get_real_fn)symbol(lib, "cosim_observer_slave_get_real");
    const long steps = atol(argv[3]);
    for (long s = 0; s < steps; ++s) {
        if (step(execution, 1) != 0) {
            fprintf(stderr, "step %ld failed: %s\n", s, last_error());
            return 1;
        }
        for (int k = 0; k < n; ++k) {
            double value = 0.0;
            if (get_real(observer, slave[k], &vr[k], 1, &value) != 0) return 1;
            printf("%s%.17g", k ? "\t" : "", value);
        }
        printf("\n");
    }
    ((destroy_fn)symbol(lib, "cosim_execution_destroy"))(execution);
    ((destroy_fn)symbol(lib, "cosim_observer_destroy"))(observer);
    free(infos);
    free(slave);
    free(vr);
    return 0;
}
