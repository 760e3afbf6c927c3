/* The compiled step loop's data (native/master_loop.c; its ctypes mirror is
 * cosim/master/compiled_loop.py, its sanitizer harness tests/c_host/master_loop_harness.c). */
#ifndef MASTER_LOOP_H
#define MASTER_LOOP_H

#include <stddef.h>

typedef int (*set_real_fn)(void*, const unsigned int*, size_t, const double*);
typedef int (*get_real_fn)(void*, const unsigned int*, size_t, double*);
typedef int (*set_int_fn)(void*, const unsigned int*, size_t, const int*);
typedef int (*get_int_fn)(void*, const unsigned int*, size_t, int*);
typedef int (*do_step_fn)(void*, double, double, int);

/* Batch.type: what a batch's variables are (fmi2Integer and fmi2Boolean are both int) */
enum { LOOP_REAL = 0, LOOP_INT = 1 };
/* Columns.kind: where a recorded column's value comes from */
enum { COLUMN_OUTPUT = 0, COLUMN_INPUT = 1, COLUMN_CONSTANT = 2 };
/* Failure.what: which call failed (FAILED_NOTHING: none did) */
enum { FAILED_NOTHING = 0, FAILED_SETTING_INPUTS = 1, FAILED_DO_STEP = 2, FAILED_GETTING_OUTPUTS = 3,
       FAILED_NON_FINITE_OUTPUT = 4 };

/* One fmi2Set / fmi2Get call: the variables of one type, at these positions of the node's values. */
typedef struct {
    int type; /* LOOP_REAL or LOOP_INT */
    void* function;
    const unsigned int* vrs;
    size_t n;
    const int* positions;
    double* reals; /* scratch of n values */
    int* ints;
} Batch;

typedef struct {
    void* component;
    do_step_fn do_step;
    double step_size;
    int n_inputs, n_outputs;
    double* inputs;  /* the values last set (Node.last_inputs); constant slots filled once */
    double* outputs; /* Node.current */
    double* held;    /* Node.previous: the outputs at the start of its step in progress */
    int n_in_batches, n_out_batches;
    Batch in_batches[3], out_batches[3];
    int n_links;
    const int *link_slot, *link_node, *link_output;
    int n_signals;
    const int* signal_slot;
    int signal_offset; /* its signals' columns in the signal table */
    double step_seconds, exchange_seconds;
    int ticks;          /* Node.ticks: it steps at the ticks that are multiples of this */
    long long tick_end; /* Node.tick: the tick its last step ended at; before it, readers see held */
} LoopNode;

typedef struct {
    int n_columns;
    const int* node;  /* the node whose value it records (not read for a constant) */
    const int* kind;  /* COLUMN_OUTPUT, COLUMN_INPUT or COLUMN_CONSTANT */
    const int* index; /* the slot, or the constant's index */
    const double* constants;
} Columns;

/* Where a chunk stopped: the tick and node of the failed call, what failed and its status. */
typedef struct {
    long long tick;
    int node, what, status; /* what: one of FAILED_* */
} Failure;

/* Ticks k0 .. k1 - 1. signals: a row of n_signal_columns values per tick; rows: room for a row
 * (1 + n_columns doubles) per tick on the grid. Returns the rows written; failure->what is
 * FAILED_NOTHING unless a call failed (then failure->tick and failure->node say where). */
long long cosim_run_ticks(LoopNode* nodes, int n_nodes, int jacobi, long long k0, long long k1, long long start_ns,
                          long long base_ns, const double* signals, int n_signal_columns, long long out_every,
                          const Columns* columns, double* rows, Failure* failure);

#endif
