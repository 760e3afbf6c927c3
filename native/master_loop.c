/* The master's fixed-step loop, compiled (cosim/master/compiled_loop.py): the same steps as
 * the Python loop (cosim/master/step_loop.py) with the Gauss-Seidel or Jacobi algorithm
 * (cosim/master/algorithm.py) for a run whose FMUs are all in this process, at one rate or several (each FMU steps at the ticks
 * that are multiples of its own), without the Python work per call. Python hands over the FMUs' fmi2 functions and components, the wiring (which input
 * slot takes which producer's output slot, or a signal's value from a table Python fills
 * ahead), and the recorded columns; this loop sets the inputs, steps and reads the outputs
 * in the scenario's order, tick by tick over a chunk of ticks, and writes the rows (time,
 * then the columns) on the output grid, each before the tick's steps, as step_loop.Rows.record.
 *
 * The values passed to the FMUs are the same doubles as the Python loop's, so the results
 * are the same to the bit (tests/master/test_compiled_loop.py). It stops at the first call that
 * returns more than fmi2Warning or the first non-finite output, and says where; Python
 * then raises the error the Python loop would have. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <math.h>
#include <stddef.h>
#include <time.h>

#include "master_loop.h"

#define FMI2_WARNING 1

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int call_set(const LoopNode* n, const Batch* b)
{
    if (b->type == LOOP_REAL) {
        for (size_t j = 0; j < b->n; ++j) b->reals[j] = n->inputs[b->positions[j]];
        return ((set_real_fn)b->function)(n->component, b->vrs, b->n, b->reals);
    }
    for (size_t j = 0; j < b->n; ++j) b->ints[j] = (int)n->inputs[b->positions[j]];
    return ((set_int_fn)b->function)(n->component, b->vrs, b->n, b->ints);
}

static int call_get(LoopNode* n, const Batch* b)
{
    int status;
    if (b->type == LOOP_REAL) {
        status = ((get_real_fn)b->function)(n->component, b->vrs, b->n, b->reals);
        for (size_t j = 0; j < b->n; ++j) n->outputs[b->positions[j]] = b->reals[j];
    } else {
        status = ((get_int_fn)b->function)(n->component, b->vrs, b->n, b->ints);
        for (size_t j = 0; j < b->n; ++j) n->outputs[b->positions[j]] = (double)b->ints[j];
    }
    return status;
}

/* Node.outputs_as_of(k), the hold rule: a node whose step in progress began at or before k and
 * ends after it still shows the outputs it had when that step began. */
static const double* outputs_as_of(const LoopNode* n, long long k)
{
    return n->tick_end <= k ? n->outputs : n->held;
}

static void record(const LoopNode* nodes, const Columns* c, long long k, double time, double* row)
{
    row[0] = time;
    for (int j = 0; j < c->n_columns; ++j) {
        const int kind = c->kind[j];
        const LoopNode* n = &nodes[c->node[j]];
        row[1 + j] = kind == COLUMN_CONSTANT ? c->constants[c->index[j]]
                                            : (kind == COLUMN_OUTPUT ? outputs_as_of(n, k) : n->inputs)[c->index[j]];
    }
}

/* One node's step at tick k (Algorithm._advance, _stepped): its inputs (Gauss-Seidel: the newest
 * outputs; Jacobi: those as of k), then set, step, get; its outputs before the step kept in held. */
static int advance(LoopNode* nodes, int i, int jacobi, const double* signals, long long k, double t,
                   Failure* failure)
{
    LoopNode* n = &nodes[i];
    for (int j = 0; j < n->n_links; ++j) {
        const LoopNode* producer = &nodes[n->link_node[j]];
        n->inputs[n->link_slot[j]] = (jacobi ? outputs_as_of(producer, k) : producer->outputs)[n->link_output[j]];
    }
    for (int j = 0; j < n->n_signals; ++j) n->inputs[n->signal_slot[j]] = signals[n->signal_offset + j];
    const double started = seconds();
    for (int b = 0; b < n->n_in_batches; ++b) {
        const int status = call_set(n, &n->in_batches[b]);
        if (status > FMI2_WARNING) return failure->what = FAILED_SETTING_INPUTS, failure->status = status, -1;
    }
    const double stepping = seconds();
    const int status = n->do_step(n->component, t, n->step_size, 1);
    const double stepped = seconds();
    if (status > FMI2_WARNING) return failure->what = FAILED_DO_STEP, failure->status = status, -1;
    for (int j = 0; j < n->n_outputs; ++j) n->held[j] = n->outputs[j];
    n->tick_end = k + n->ticks;
    for (int b = 0; b < n->n_out_batches; ++b) {
        const int got = call_get(n, &n->out_batches[b]);
        if (got > FMI2_WARNING) return failure->what = FAILED_GETTING_OUTPUTS, failure->status = got, -1;
    }
    const double done = seconds();
    n->step_seconds += stepped - stepping;
    n->exchange_seconds += (stepping - started) + (done - stepped);
    for (int j = 0; j < n->n_outputs; ++j)
        if (!isfinite(n->outputs[j])) return failure->what = FAILED_NON_FINITE_OUTPUT, failure->status = 0, -1;
    return 0;
}

__attribute__((visibility("default"))) long long cosim_run_ticks(
    LoopNode* nodes, int n_nodes, int jacobi, long long k0, long long k1, long long start_ns, long long base_ns,
    const double* signals, int n_signal_columns, long long out_every, const Columns* columns, double* rows,
    Failure* failure)
{
    long long n_rows = 0;
    failure->what = FAILED_NOTHING;
    for (long long k = k0; k < k1; ++k) {
        const double t = (double)(start_ns + k * base_ns) / 1e9; /* Algorithm.time: integer ns, never summed */
        if (k % out_every == 0) {
            record(nodes, columns, k, t, rows + n_rows * (1 + columns->n_columns));
            ++n_rows;
        }
        const double* tick_signals = signals + (k - k0) * n_signal_columns;
        for (int i = 0; i < n_nodes; ++i) {
            if (k % nodes[i].ticks != 0) continue; /* not due: in the middle of a longer step */
            if (advance(nodes, i, jacobi, tick_signals, k, t, failure)) {
                failure->tick = k;
                failure->node = i;
                return n_rows;
            }
        }
    }
    return n_rows;
}
