/* native/master_loop.c driven by a C program, for the sanitizers (tests/master/test_compiled_loop.py):
 * two fake FMUs (a gain every tick, an integrator every second tick: fmi2-shaped functions) wired in a loop, one signal,
 * Gauss-Seidel then Jacobi, rows recorded every other tick, a failing step at last. Prints the
 * rows and the failure; the test checks them against the arithmetic done here by hand. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "master_loop.h"

/* a fake FMU: state[0] input u, state[1] output y, state[2] 1 for the integrator, state[3] fail after t */
static int set_real(void* c, const unsigned int* vr, size_t n, const double* v)
{
    double* s = c;
    for (size_t k = 0; k < n; ++k) s[vr[k]] = v[k];
    return 0;
}
static int get_real(void* c, const unsigned int* vr, size_t n, double* v)
{
    double* s = c;
    for (size_t k = 0; k < n; ++k) v[k] = s[vr[k]];
    return 0;
}
static int get_int(void* c, const unsigned int* vr, size_t n, int* v)
{
    double* s = c;
    for (size_t k = 0; k < n; ++k) v[k] = (int)s[vr[k]] * 2;
    return 0;
}
static int do_step(void* c, double t, double h, int no_set_prior)
{
    (void)no_set_prior;
    double* s = c;
    if (t >= s[3]) return 3; /* fmi2Error */
    s[1] = s[2] != 0.0 ? s[1] + h * s[0] : 0.5 * s[0];
    return 0;
}

int main(void)
{
    for (int jacobi = 0; jacobi <= 1; ++jacobi) {
        double gain[4] = {0.0, 0.0, 0.0, 1e9}, integrator[4] = {0.0, 1.0, 1.0, 0.00045};
        const unsigned int vr_u = 0, vr_y = 1, vr_yy[2] = {1, 1};
        const int p0 = 0, p01[2] = {0, 1};
        double in0[1] = {0.0}, out0[1] = {0.0}, held0[1], in1[2] = {0.0, 0.0}, out1[2] = {1.0, 2.0}, held1[2];
        double scratch[6];
        int ints[2];
        LoopNode nodes[2];
        memset(nodes, 0, sizeof nodes);
        /* node 0, the gain: u from the signal; node 1, the integrator: u from the gain's y */
        const int signal_slot = 0, link_slot = 0, link_node = 0, link_output = 0;
        nodes[0] = (LoopNode){gain, do_step, 1e-4, 1, 1, in0, out0, held0, 1, 1,
                              {{0, (void*)set_real, &vr_u, 1, &p0, scratch, ints}},
                              {{0, (void*)get_real, &vr_y, 1, &p0, scratch + 1, ints}},
                              0, NULL, NULL, NULL, 1, &signal_slot, 0, 0.0, 0.0, 1, 0};
        nodes[1] = (LoopNode){integrator, do_step, 2e-4, 1, 2, in1, out1, held1, 1, 2,
                              {{0, (void*)set_real, &vr_u, 1, &p0, scratch + 2, ints}},
                              {{0, (void*)get_real, &vr_y, 1, &p0, scratch + 3, ints},
                               {1, (void*)get_int, vr_yy + 1, 1, p01 + 1, scratch + 4, ints}},
                              1, &link_slot, &link_node, &link_output, 0, NULL, 0, 0.0, 0.0, 2, 0};
        const int col_node[4] = {0, 1, 1, -1}, col_kind[4] = {0, 0, 1, 2}, col_index[4] = {0, 0, 0, 0};
        const double constants[1] = {42.0};
        const Columns columns = {4, col_node, col_kind, col_index, constants};
        double signals[8], rows[8 * 5];
        for (int k = 0; k < 8; ++k) signals[k] = 1.0 + k;
        Failure failure;
        const long long n = cosim_run_ticks(nodes, 2, jacobi, 0, 8, 0, 100000, signals, 1, 2, &columns, rows, &failure);
        for (long long r = 0; r < n; ++r)
            printf("%d\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\n", jacobi, rows[r * 5], rows[r * 5 + 1], rows[r * 5 + 2],
                   rows[r * 5 + 3], rows[r * 5 + 4]);
        printf("failure\t%d\t%lld\t%d\t%d\t%d\n", jacobi, failure.tick, failure.node, failure.what, failure.status);
    }
    return 0;
}
