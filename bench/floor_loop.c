/* The floor of a co-simulation loop over FMI 2.0 co-simulation FMUs: a bare C program that does
 * only the calls a Gauss-Seidel master must make each step (for each FMU in order: one
 * fmi2SetReal of its connected and scheduled inputs, fmi2DoStep, one fmi2GetReal of the outputs
 * another FMU reads), with no recording, no signals computed beyond a table of changes and no
 * Python. bench/single_run.py writes its plan from a scenario and times it beside the masters.
 *
 * usage: floor_loop PLAN   prints the loop's wall seconds (CLOCK_MONOTONIC)
 * PLAN, one item a line:
 *   steps N STEP
 *   fmu LIBRARY RESOURCE_URI GUID INSTANCE       (in the master's order)
 *   param FMU r|i|b VR VALUE                     (before initialisation mode)
 *   input FMU VR VALUE                           (a real input's value from t = 0, set in initialisation mode)
 *   link FMU VR FROM_FMU FROM_VR                 (FMU's real input VR reads FROM_FMU's output FROM_VR)
 *   change STEP FMU VR VALUE                     (a scheduled input's new value from step STEP on, in step order)
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define MAX_FMUS 8
#define MAX_VARS 64
#define MAX_CHANGES 4096

typedef struct {
    void* library;
    fmi2Component component;
    fmi2SetRealTYPE* set_real;
    fmi2GetRealTYPE* get_real;
    fmi2DoStepTYPE* do_step;
    int n_in, n_out;
    fmi2ValueReference in_vr[MAX_VARS], out_vr[MAX_VARS];
    double in[MAX_VARS], out[MAX_VARS];
    int from_fmu[MAX_VARS], from_slot[MAX_VARS]; /* -1: a scheduled input, held in in[] */
} Node;

typedef struct {
    long step;
    int fmu, slot;
    double value;
} Change;

static Node nodes[MAX_FMUS];
static Change changes[MAX_CHANGES];
static int n_nodes, n_changes;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    (void)category;
    if (status > fmi2OK) fprintf(stderr, "[%s status %d] %s\n", instance ? instance : "", (int)status, message);
}

static void fail(const char* what)
{
    fprintf(stderr, "floor_loop: %s\n", what);
    exit(2);
}

static void* symbol(void* library, const char* name)
{
    void* f = dlsym(library, name);
    if (!f) fail(name);
    return f;
}

static int slot_of(fmi2ValueReference* vrs, int* n, fmi2ValueReference vr)
{
    for (int k = 0; k < *n; ++k)
        if (vrs[k] == vr) return k;
    if (*n == MAX_VARS) fail("too many variables");
    vrs[*n] = vr;
    return (*n)++;
}

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void add_fmu(const char* library_path, const char* uri, const char* guid, const char* name)
{
    if (n_nodes == MAX_FMUS) fail("too many FMUs");
    Node* node = &nodes[n_nodes++];
    node->library = dlopen(library_path, RTLD_NOW | RTLD_LOCAL);
    if (!node->library) fail(dlerror());
    fmi2InstantiateTYPE* instantiate = symbol(node->library, "fmi2Instantiate");
    node->set_real = symbol(node->library, "fmi2SetReal");
    node->get_real = symbol(node->library, "fmi2GetReal");
    node->do_step = symbol(node->library, "fmi2DoStep");
    node->component = instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2False);
    if (!node->component) fail("fmi2Instantiate failed");
    fmi2SetupExperimentTYPE* setup = symbol(node->library, "fmi2SetupExperiment");
    if (setup(node->component, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning) fail("fmi2SetupExperiment");
}

static void set_parameter(Node* node, char type, fmi2ValueReference vr, double value)
{
    fmi2Status status;
    if (type == 'r') {
        status = node->set_real(node->component, &vr, 1, &value);
    } else {
        fmi2Integer v = (fmi2Integer)value;
        const char* name = type == 'i' ? "fmi2SetInteger" : "fmi2SetBoolean";
        fmi2SetIntegerTYPE* set = symbol(node->library, name); /* (fmi2Boolean is an int as well) */
        status = set(node->component, &vr, 1, &v);
    }
    if (status > fmi2Warning) fail("setting a parameter");
}

static void read_plan(FILE* plan, long* steps, double* h)
{
    char kind[16], a[4096], b[4096], c[256], d[256];
    char type;
    int i, j;
    unsigned vr, from_vr;
    double value;
    while (fscanf(plan, "%15s", kind) == 1) {
        if (!strcmp(kind, "steps")) {
            if (fscanf(plan, "%ld %lf", steps, h) != 2) fail("bad steps line");
        } else if (!strcmp(kind, "fmu")) {
            if (fscanf(plan, "%4095s %4095s %255s %255s", a, b, c, d) != 4) fail("bad fmu line");
            add_fmu(a, b, c, d);
        } else if (!strcmp(kind, "param")) {
            if (fscanf(plan, "%d %c %u %lf", &i, &type, &vr, &value) != 4 || i >= n_nodes) fail("bad param line");
            set_parameter(&nodes[i], type, vr, value);
        } else if (!strcmp(kind, "input")) {
            if (fscanf(plan, "%d %u %lf", &i, &vr, &value) != 3 || i >= n_nodes) fail("bad input line");
            int k = slot_of(nodes[i].in_vr, &nodes[i].n_in, vr);
            nodes[i].in[k] = value;
            nodes[i].from_fmu[k] = -1;
        } else if (!strcmp(kind, "link")) {
            if (fscanf(plan, "%d %u %d %u", &i, &vr, &j, &from_vr) != 4 || i >= n_nodes || j >= n_nodes)
                fail("bad link line");
            int k = slot_of(nodes[i].in_vr, &nodes[i].n_in, vr);
            nodes[i].from_fmu[k] = j;
            nodes[i].from_slot[k] = slot_of(nodes[j].out_vr, &nodes[j].n_out, from_vr);
        } else if (!strcmp(kind, "change")) {
            Change* change = &changes[n_changes];
            if (n_changes == MAX_CHANGES || fscanf(plan, "%ld %d %u %lf", &change->step, &i, &vr, &value) != 4 ||
                i >= n_nodes)
                fail("bad change line");
            change->fmu = i;
            change->slot = slot_of(nodes[i].in_vr, &nodes[i].n_in, vr);
            change->value = value;
            n_changes++;
        } else {
            fail("unknown plan line");
        }
    }
}

static void call(fmi2Status status, const char* what)
{
    if (status > fmi2Warning) fail(what);
}

static void exchange_inputs(Node* node)
{
    for (int k = 0; k < node->n_in; ++k)
        if (node->from_fmu[k] >= 0) node->in[k] = nodes[node->from_fmu[k]].out[node->from_slot[k]];
    call(node->set_real(node->component, node->in_vr, (size_t)node->n_in, node->in), "fmi2SetReal");
}

int main(int argc, char** argv)
{
    if (argc != 2) fail("usage: floor_loop PLAN");
    FILE* plan = fopen(argv[1], "r");
    if (!plan) fail("cannot open the plan");
    long steps = 0;
    double h = 0.0;
    read_plan(plan, &steps, &h);
    fclose(plan);
    for (int i = 0; i < n_nodes; ++i) {
        fmi2EnterInitializationModeTYPE* enter = symbol(nodes[i].library, "fmi2EnterInitializationMode");
        call(enter(nodes[i].component), "fmi2EnterInitializationMode");
    }
    for (int i = 0; i < n_nodes; ++i) /* the scheduled inputs' first values; the links read the start outputs */
        call(nodes[i].get_real(nodes[i].component, nodes[i].out_vr, (size_t)nodes[i].n_out, nodes[i].out), "get");
    for (int i = 0; i < n_nodes; ++i) {
        exchange_inputs(&nodes[i]);
        fmi2ExitInitializationModeTYPE* leave = symbol(nodes[i].library, "fmi2ExitInitializationMode");
        call(leave(nodes[i].component), "fmi2ExitInitializationMode");
        call(nodes[i].get_real(nodes[i].component, nodes[i].out_vr, (size_t)nodes[i].n_out, nodes[i].out), "get");
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int next = 0;
    for (long k = 0; k < steps; ++k) {
        for (; next < n_changes && changes[next].step <= k; ++next)
            nodes[changes[next].fmu].in[changes[next].slot] = changes[next].value;
        double t = (double)k * h;
        for (int i = 0; i < n_nodes; ++i) {
            Node* node = &nodes[i];
            exchange_inputs(node);
            call(node->do_step(node->component, t, h, fmi2True), "fmi2DoStep");
            call(node->get_real(node->component, node->out_vr, (size_t)node->n_out, node->out), "fmi2GetReal");
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.6f\n", (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec));
    for (int i = 0; i < n_nodes; ++i) {
        fmi2TerminateTYPE* terminate = symbol(nodes[i].library, "fmi2Terminate");
        fmi2FreeInstanceTYPE* free_instance = symbol(nodes[i].library, "fmi2FreeInstance");
        terminate(nodes[i].component);
        free_instance(nodes[i].component);
    }
    return 0;
}
