/* A small FMI 2.0 co-simulation master in plain C, for running the paper scenario's FMUs on
 * other platforms (cross-built with the FMUs' toolchain, run under wine and qemu-user:
 * tests/native/test_native_cross_loop.py). Fixed step, one communication step for all FMUs, Gauss-Seidel
 * in the given order with zero-order hold, as our master does it (docs/master-algorithm.md):
 *
 *   initialisation: every FMU instantiated, fmi2SetupExperiment at the start time,
 *     fmi2EnterInitializationMode, its parameters set; then FMU by FMU in the `init` order, its
 *     inputs set (a link: the producer's output now; a table: its initial value) and
 *     fmi2ExitInitializationMode; then every output read: row 0.
 *   tick k, t_k = (start_ns + k base_ns) / 1e9, h = base_ns / 1e9: FMU by FMU in the `order`,
 *     its inputs set (a link: the producer's newest output, this tick's if it has stepped; a
 *     table: its value at tick k), fmi2DoStep(t_k, h), its outputs read; then row k + 1.
 *
 * usage: closed_loop SPEC OUT
 *
 * SPEC is a text of whitespace-separated words (a '#' word starts a comment to the end of line);
 * a double is written as the 16 hex digits of its IEEE 754 bits, so every platform reads the same
 * value whatever its C runtime's strtod does:
 *   time START_NS BASE_NS TICKS
 *   fmu NAME FOLDER MODEL GUID RESOURCE_URI   the library: FOLDER/binaries/<platform>/MODEL<ext>
 *   set NAME R|I|B VR VALUE                    a parameter, set in initialisation mode
 *   order N NAME...  /  init N NAME...         stepping order / order of leaving initialisation
 *   link NAME VR FROM FROM_VR                  a Real input fed by a Real output
 *   table NAME VR INIT N TICK VALUE ...        a Real input: INIT in initialisation, then VALUE
 *                                              from TICK on (ticks ascending, the first 0)
 *   record NAME R|I|B VR                       a column of OUT
 * OUT gets a line per tick: the tick, then each recorded value (a Real as its 16 hex digits).
 * A wrong spec or a failed FMI call: one line on stderr, exit 2 or 1.
 */
#include "dynamic_library.h" /* load_library, optional_symbol: dlopen or LoadLibraryA */
#ifdef _WIN32
#define PLATFORM "win64"
#define EXTENSION ".dll"
#else
#if defined(__aarch64__)
#define PLATFORM "aarch64-linux" /* FMI 3.0's name: FMI 2.0 has none (cosim/fmu/cross_build.py) */
#else
#define PLATFORM "linux64"
#endif
#define EXTENSION ".so"
#endif
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_FMUS 8
#define MAX_VR 256  /* value references of the paper's FMUs are below this */
#define MAX_SLOTS 64 /* inputs and recorded columns of one FMU, parameters of all */
#define WORD 1024

typedef struct {
    fmi2InstantiateTYPE* instantiate;
    fmi2SetupExperimentTYPE* setup_experiment;
    fmi2EnterInitializationModeTYPE* enter_initialization;
    fmi2ExitInitializationModeTYPE* exit_initialization;
    fmi2SetRealTYPE* set_real;
    fmi2SetIntegerTYPE* set_integer;
    fmi2SetBooleanTYPE* set_boolean;
    fmi2GetRealTYPE* get_real;
    fmi2GetIntegerTYPE* get_integer;
    fmi2GetBooleanTYPE* get_boolean;
    fmi2DoStepTYPE* do_step;
    fmi2TerminateTYPE* terminate;
    fmi2FreeInstanceTYPE* free_instance;
} Api;

typedef struct { /* one input: fed by a link (from >= 0) or a table */
    fmi2ValueReference vr;
    int from;
    fmi2ValueReference from_vr;
    double init;
    int n, next; /* the table's entries, and the one after the entry in force */
    long long* ticks;
    double* values;
} Input;

typedef struct {
    char name[64];
    Api api;
    fmi2Component c;
    Input inputs[MAX_SLOTS];
    int n_inputs;
    fmi2ValueReference reads[3][MAX_SLOTS]; /* the outputs read after a step: Real, Integer, Boolean */
    int n_reads[3];
    double real[MAX_VR]; /* the newest outputs read, by value reference: Real, Integer and Boolean */
    int integer[2][MAX_VR];
} Fmu;

typedef struct {
    int fmu, type;
    fmi2ValueReference vr;
} Column;

typedef struct {
    int fmu, type;
    fmi2ValueReference vr;
    double real;
    int integer;
} Parameter;

static struct {
    long long start_ns, base_ns, ticks;
    Fmu fmus[MAX_FMUS];
    int n_fmus, order[MAX_FMUS], n_order, init[MAX_FMUS], n_init;
    Parameter parameters[MAX_SLOTS];
    int n_parameters;
    Column columns[MAX_SLOTS * MAX_FMUS];
    int n_columns;
} sys;

static const char* spec_path;
static FILE* spec;

static void fail(int code, const char* format, ...)
{
    va_list args;
    va_start(args, format);
    fprintf(stderr, "closed_loop: ");
    vfprintf(stderr, format, args);
    fprintf(stderr, "\n");
    va_end(args);
    exit(code);
}

/* ---- reading the spec ------------------------------------------------------------ */
static int next_word(char* word)
{
    while (fscanf(spec, "%1023s", word) == 1) {
        if (word[0] != '#')
            return 1;
        int ch;
        while ((ch = fgetc(spec)) != EOF && ch != '\n') {}
    }
    return 0;
}

static void word(char* out, const char* what)
{
    if (!next_word(out))
        fail(2, "%s: ends where %s was expected", spec_path, what);
}

static long long integer(const char* what)
{
    char text[WORD], *end;
    word(text, what);
    long long value = strtoll(text, &end, 10);
    if (*end || end == text)
        fail(2, "%s: %s: expected an integer, got '%s'", spec_path, what, text);
    return value;
}

static double bits(const char* what)
{
    char text[WORD], *end;
    word(text, what);
    uint64_t pattern = strtoull(text, &end, 16);
    if (*end || strlen(text) != 16)
        fail(2, "%s: %s: expected the 16 hex digits of a double, got '%s'", spec_path, what, text);
    double value;
    memcpy(&value, &pattern, sizeof value);
    return value;
}

static int fmu_index(const char* what)
{
    char text[WORD];
    word(text, what);
    for (int i = 0; i < sys.n_fmus; ++i)
        if (strcmp(sys.fmus[i].name, text) == 0)
            return i;
    fail(2, "%s: %s: '%s' is not an fmu named before it", spec_path, what, text);
    return -1;
}

static fmi2ValueReference value_reference(const char* what)
{
    long long vr = integer(what);
    if (vr < 0 || vr >= MAX_VR)
        fail(2, "%s: %s: value reference %lld is not in 0..%d", spec_path, what, vr, MAX_VR - 1);
    return (fmi2ValueReference)vr;
}

static int type(const char* what) /* 0 Real, 1 Integer, 2 Boolean */
{
    char text[WORD];
    word(text, what);
    const char* p = strchr("RIB", text[0]);
    if (!p || text[1])
        fail(2, "%s: %s: expected R, I or B, got '%s'", spec_path, what, text);
    return (int)(p - "RIB");
}

/* ---- loading an FMU ---------------------------------------------------------------- */
static void* need(void* library, const char* name, const char* fmu)
{
    void* f = optional_symbol(library, name); /* missing: this host's own message and exit code */
    if (!f)
        fail(1, "%s: the library exports no %s", fmu, name);
    return f;
}

static void log_message(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    (void)env, (void)category;
    fprintf(stderr, "[%s status %d] %s\n", instance ? instance : "", (int)status, message ? message : "");
}

static void load_fmu(Fmu* fmu, const char* folder, const char* model, const char* guid, const char* uri)
{
    char path[3 * WORD];
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/%s" EXTENSION, folder, model);
    void* library = load_library(path);
    if (!library)
        fail(1, "%s: cannot load %s", fmu->name, path);
    Api* a = &fmu->api;
#define NEED(field, function) a->field = (function##TYPE*)need(library, #function, fmu->name)
    NEED(instantiate, fmi2Instantiate);
    NEED(setup_experiment, fmi2SetupExperiment);
    NEED(enter_initialization, fmi2EnterInitializationMode);
    NEED(exit_initialization, fmi2ExitInitializationMode);
    NEED(set_real, fmi2SetReal);
    NEED(set_integer, fmi2SetInteger);
    NEED(set_boolean, fmi2SetBoolean);
    NEED(get_real, fmi2GetReal);
    NEED(get_integer, fmi2GetInteger);
    NEED(get_boolean, fmi2GetBoolean);
    NEED(do_step, fmi2DoStep);
    NEED(terminate, fmi2Terminate);
    NEED(free_instance, fmi2FreeInstance);
#undef NEED
    static const fmi2CallbackFunctions callbacks = {log_message, calloc, free, NULL, NULL};
    fmu->c = a->instantiate(fmu->name, fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2False);
    if (!fmu->c)
        fail(1, "%s: fmi2Instantiate failed", fmu->name);
}

/* ---- the spec's directives --------------------------------------------------------- */
static void add_read(Fmu* fmu, int kind, fmi2ValueReference vr)
{
    for (int i = 0; i < fmu->n_reads[kind]; ++i)
        if (fmu->reads[kind][i] == vr)
            return;
    if (fmu->n_reads[kind] == MAX_SLOTS)
        fail(2, "%s: %s: more than %d outputs read", spec_path, fmu->name, MAX_SLOTS);
    fmu->reads[kind][fmu->n_reads[kind]++] = vr;
}

static void read_fmu(void)
{
    if (sys.n_fmus == MAX_FMUS)
        fail(2, "%s: more than %d fmus", spec_path, MAX_FMUS);
    Fmu* fmu = &sys.fmus[sys.n_fmus];
    char name[WORD], folder[WORD], model[WORD], guid[WORD], uri[WORD];
    word(name, "fmu NAME");
    if (strlen(name) >= sizeof fmu->name)
        fail(2, "%s: fmu NAME: '%s' is longer than %d characters", spec_path, name, (int)sizeof fmu->name - 1);
    strcpy(fmu->name, name);
    word(folder, "fmu FOLDER");
    word(model, "fmu MODEL");
    word(guid, "fmu GUID");
    word(uri, "fmu RESOURCE_URI");
    load_fmu(fmu, folder, model, guid, uri);
    ++sys.n_fmus;
}

static Input* new_input(Fmu* fmu)
{
    if (fmu->n_inputs == MAX_SLOTS)
        fail(2, "%s: %s: more than %d inputs", spec_path, fmu->name, MAX_SLOTS);
    Input* in = &fmu->inputs[fmu->n_inputs++];
    in->vr = value_reference("the input's VR");
    in->from = -1;
    return in;
}

static void read_link(void)
{
    Fmu* fmu = &sys.fmus[fmu_index("link NAME")];
    Input* in = new_input(fmu);
    in->from = fmu_index("link FROM");
    in->from_vr = value_reference("link FROM_VR");
    add_read(&sys.fmus[in->from], 0, in->from_vr);
}

static void read_table(void)
{
    Fmu* fmu = &sys.fmus[fmu_index("table NAME")];
    Input* in = new_input(fmu);
    in->init = bits("table INIT");
    long long n = integer("table N");
    if (n < 1 || n > 100000000)
        fail(2, "%s: %s: a table of %lld entries", spec_path, fmu->name, n);
    in->n = (int)n;
    in->ticks = malloc((size_t)n * sizeof *in->ticks);
    in->values = malloc((size_t)n * sizeof *in->values);
    if (!in->ticks || !in->values)
        fail(1, "out of memory for a table of %lld entries", n);
    for (int j = 0; j < in->n; ++j) {
        in->ticks[j] = integer("table TICK");
        in->values[j] = bits("table VALUE");
        if (j == 0 ? in->ticks[0] != 0 : in->ticks[j] <= in->ticks[j - 1])
            fail(2, "%s: %s: a table's ticks must start at 0 and ascend", spec_path, fmu->name);
    }
}

static void read_parameter(void)
{
    if (sys.n_parameters == MAX_SLOTS)
        fail(2, "%s: more than %d parameters", spec_path, MAX_SLOTS);
    Parameter* p = &sys.parameters[sys.n_parameters++];
    p->fmu = fmu_index("set NAME");
    p->type = type("set TYPE");
    p->vr = value_reference("set VR");
    if (p->type == 0)
        p->real = bits("set VALUE");
    else
        p->integer = (int)integer("set VALUE");
}

static void read_column(void)
{
    if (sys.n_columns == MAX_SLOTS * MAX_FMUS)
        fail(2, "%s: more than %d recorded columns", spec_path, MAX_SLOTS * MAX_FMUS);
    Column* col = &sys.columns[sys.n_columns++];
    col->fmu = fmu_index("record NAME");
    col->type = type("record TYPE");
    col->vr = value_reference("record VR");
    add_read(&sys.fmus[col->fmu], col->type, col->vr);
}

static void read_order(int* list, int* n, const char* what)
{
    long long count = integer(what);
    if (count < 1 || count > sys.n_fmus)
        fail(2, "%s: %s: %lld fmus, not 1..%d", spec_path, what, count, sys.n_fmus);
    for (*n = 0; *n < count; ++*n)
        list[*n] = fmu_index(what);
}

static void read_spec(void)
{
    char directive[WORD];
    while (next_word(directive)) {
        if (strcmp(directive, "time") == 0) {
            sys.start_ns = integer("time START_NS");
            sys.base_ns = integer("time BASE_NS");
            sys.ticks = integer("time TICKS");
        } else if (strcmp(directive, "fmu") == 0) read_fmu();
        else if (strcmp(directive, "order") == 0) read_order(sys.order, &sys.n_order, "order N NAME...");
        else if (strcmp(directive, "init") == 0) read_order(sys.init, &sys.n_init, "init N NAME...");
        else if (strcmp(directive, "set") == 0) read_parameter();
        else if (strcmp(directive, "link") == 0) read_link();
        else if (strcmp(directive, "table") == 0) read_table();
        else if (strcmp(directive, "record") == 0) read_column();
        else fail(2, "%s: unknown directive '%s'", spec_path, directive);
    }
    if (sys.n_fmus == 0 || sys.n_order != sys.n_fmus || sys.n_init != sys.n_fmus || sys.base_ns <= 0 ||
        sys.ticks < 0)
        fail(2, "%s: needs time, its fmus, and order and init naming each of them once", spec_path);
}

/* ---- the run ------------------------------------------------------------------------ */
static void check(fmi2Status status, const Fmu* fmu, const char* call, long long k)
{
    if (status != fmi2OK)
        fail(1, "%s: %s returned status %d at tick %lld", fmu->name, call, (int)status, k);
}

static double table_value(Input* in, long long k)
{
    while (in->next < in->n && in->ticks[in->next] <= k)
        ++in->next;
    return in->values[in->next - 1];
}

/* The FMU's inputs at tick k; k < 0: in initialisation (a link: the producer's output now) */
static void set_inputs(Fmu* fmu, long long k)
{
    fmi2ValueReference vrs[MAX_SLOTS];
    double values[MAX_SLOTS];
    for (int i = 0; i < fmu->n_inputs; ++i) {
        Input* in = &fmu->inputs[i];
        vrs[i] = in->vr;
        if (in->from < 0)
            values[i] = k < 0 ? in->init : table_value(in, k);
        else if (k < 0)
            check(sys.fmus[in->from].api.get_real(sys.fmus[in->from].c, &in->from_vr, 1, &values[i]),
                  &sys.fmus[in->from], "fmi2GetReal", 0);
        else
            values[i] = sys.fmus[in->from].real[in->from_vr];
    }
    check(fmu->api.set_real(fmu->c, vrs, (size_t)fmu->n_inputs, values), fmu, "fmi2SetReal", k < 0 ? 0 : k);
}

static void read_outputs(Fmu* fmu, long long k)
{
    double real[MAX_SLOTS];
    int integer[MAX_SLOTS];
    check(fmu->api.get_real(fmu->c, fmu->reads[0], (size_t)fmu->n_reads[0], real), fmu, "fmi2GetReal", k);
    for (int i = 0; i < fmu->n_reads[0]; ++i)
        fmu->real[fmu->reads[0][i]] = real[i];
    check(fmu->api.get_integer(fmu->c, fmu->reads[1], (size_t)fmu->n_reads[1], integer), fmu, "fmi2GetInteger", k);
    for (int i = 0; i < fmu->n_reads[1]; ++i)
        fmu->integer[0][fmu->reads[1][i]] = integer[i];
    check(fmu->api.get_boolean(fmu->c, fmu->reads[2], (size_t)fmu->n_reads[2], integer), fmu, "fmi2GetBoolean", k);
    for (int i = 0; i < fmu->n_reads[2]; ++i)
        fmu->integer[1][fmu->reads[2][i]] = integer[i];
}

static void initialise(void)
{
    for (int o = 0; o < sys.n_order; ++o) {
        Fmu* fmu = &sys.fmus[sys.order[o]];
        check(fmu->api.setup_experiment(fmu->c, fmi2False, 0.0, (double)sys.start_ns / 1e9, fmi2False, 0.0), fmu,
              "fmi2SetupExperiment", 0);
        check(fmu->api.enter_initialization(fmu->c), fmu, "fmi2EnterInitializationMode", 0);
        for (int p = 0; p < sys.n_parameters; ++p) {
            Parameter* par = &sys.parameters[p];
            if (par->fmu != sys.order[o])
                continue;
            fmi2Boolean flag = (fmi2Boolean)par->integer;
            check(par->type == 0 ? fmu->api.set_real(fmu->c, &par->vr, 1, &par->real)
                  : par->type == 1 ? fmu->api.set_integer(fmu->c, &par->vr, 1, &par->integer)
                  : fmu->api.set_boolean(fmu->c, &par->vr, 1, &flag), fmu, "setting a parameter", 0);
        }
    }
    for (int o = 0; o < sys.n_init; ++o) {
        Fmu* fmu = &sys.fmus[sys.init[o]];
        set_inputs(fmu, -1);
        check(fmu->api.exit_initialization(fmu->c), fmu, "fmi2ExitInitializationMode", 0);
    }
    for (int i = 0; i < sys.n_fmus; ++i)
        read_outputs(&sys.fmus[i], 0);
}

static void write_row(FILE* out, long long k)
{
    fprintf(out, "%lld", k);
    for (int j = 0; j < sys.n_columns; ++j) {
        const Column* col = &sys.columns[j];
        const Fmu* fmu = &sys.fmus[col->fmu];
        if (col->type == 0) {
            uint64_t pattern;
            memcpy(&pattern, &fmu->real[col->vr], sizeof pattern);
            fprintf(out, " %016" PRIx64, pattern);
        } else {
            fprintf(out, " %d", fmu->integer[col->type - 1][col->vr]);
        }
    }
    fputc('\n', out);
}

int main(int argc, char** argv)
{
    if (argc != 3)
        fail(2, "usage: closed_loop SPEC OUT");
    spec_path = argv[1];
    spec = fopen(spec_path, "r");
    if (!spec)
        fail(2, "%s: cannot be read", spec_path);
    read_spec();
    fclose(spec);
    FILE* out = fopen(argv[2], "wb"); /* "\n", not Windows' "\r\n" */
    if (!out)
        fail(2, "%s: cannot be written", argv[2]);
    initialise();
    write_row(out, 0);
    double h = (double)sys.base_ns / 1e9; /* as our master: the step from integer nanoseconds */
    for (long long k = 0; k < sys.ticks; ++k) {
        double t = (double)(sys.start_ns + k * sys.base_ns) / 1e9;
        for (int o = 0; o < sys.n_order; ++o) {
            Fmu* fmu = &sys.fmus[sys.order[o]];
            set_inputs(fmu, k);
            check(fmu->api.do_step(fmu->c, t, h, fmi2True), fmu, "fmi2DoStep", k);
            read_outputs(fmu, k);
        }
        write_row(out, k + 1);
    }
    for (int i = 0; i < sys.n_fmus; ++i) {
        check(sys.fmus[i].api.terminate(sys.fmus[i].c), &sys.fmus[i], "fmi2Terminate", sys.ticks);
        sys.fmus[i].api.free_instance(sys.fmus[i].c);
    }
    if (fclose(out) != 0)
        fail(1, "%s: writing failed", argv[2]);
    return 0;
}
