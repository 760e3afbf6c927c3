/* A plain C host for the native signal source (native/SignalSource.c), with no Python in the process:
 *   signal_source_host LIBRARY RESOURCE_URI GUID START STEP STEPS [T:VR=TABLE | T:VR=@FILE | E:VR=EPS | O:VR ...]
 * T: a String parameter (a step table, or the text of FILE), E: a Real parameter (eps), both set in
 * initialisation mode; O: an output to print. It sets the host's locale from the environment first
 * (setlocale(LC_ALL, ""): a host may run in one whose decimal point is a comma) and prints the
 * outputs, as the hex of their bits (exact, and the same in every locale), once in initialisation
 * mode, once after it and after each doStep(START + k STEP, STEP). On the way it checks, and exits
 * non-zero naming what failed: the texts read back as set; a state saved half-way, serialised and
 * restored, repeats the second half to the bit; a truncated serialised state is refused; after a
 * reset, a malformed first table is an error when the outputs (its own among them) are read in
 * initialisation mode, and fails the first doStep (tests/fmus/test_native_signal_source.py, plain and under ASan/UBSan). */
#include <locale.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "dynamic_library.h" /* load_library, optional_symbol, load_error */

#define MAX_OUTPUTS 8
#define MAX_LINE (MAX_OUTPUTS * 17 + 2)

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env, (void)category;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, name, message);
}

static char* read_file(const char* path)
{
    FILE* file = fopen(path, "rb");
    if (!file) return NULL;
    fseek(file, 0, SEEK_END);
    const long size = ftell(file);
    fseek(file, 0, SEEK_SET);
    char* text = malloc((size_t)size + 1);
    if (text && fread(text, 1, (size_t)size, file) != (size_t)size) text[0] = '\0';
    if (text) text[size] = '\0';
    fclose(file);
    return text;
}

#define CHECK(condition, what) if (!(condition)) { fprintf(stderr, "failed: %s\n", what); return 1; }

typedef struct { /* the FMI functions the host calls */
    fmi2InstantiateTYPE* instantiate;
    fmi2SetupExperimentTYPE* setup;
    fmi2EnterInitializationModeTYPE* enter;
    fmi2ExitInitializationModeTYPE* exit;
    fmi2ResetTYPE* reset;
    fmi2SetRealTYPE* set_real;
    fmi2GetRealTYPE* get_real;
    fmi2SetStringTYPE* set_string;
    fmi2GetStringTYPE* get_string;
    fmi2DoStepTYPE* step;
    fmi2TerminateTYPE* terminate;
    fmi2FreeInstanceTYPE* free_instance;
    fmi2GetFMUstateTYPE* get_state;
    fmi2SetFMUstateTYPE* set_state;
    fmi2FreeFMUstateTYPE* free_state;
    fmi2SerializedFMUstateSizeTYPE* serialized_size;
    fmi2SerializeFMUstateTYPE* serialize;
    fmi2DeSerializeFMUstateTYPE* deserialize;
} Api;

typedef struct { /* what the command line asks */
    double start, h, eps;
    int steps, n_tables, n_outputs, has_eps;
    fmi2ValueReference table_vr[MAX_OUTPUTS], output_vr[MAX_OUTPUTS], eps_vr;
    char* tables[MAX_OUTPUTS];
} Run;

/* (POSIX's way to take a function from dlsym: through a void pointer of the same representation) */
#define LOAD(field, name) if (!(*(void**)&api->field = optional_symbol(library, name))) return fprintf(stderr, "no %s\n", name), 2;

static int load(void* library, Api* api)
{
    LOAD(instantiate, "fmi2Instantiate") LOAD(setup, "fmi2SetupExperiment")
    LOAD(enter, "fmi2EnterInitializationMode") LOAD(exit, "fmi2ExitInitializationMode") LOAD(reset, "fmi2Reset")
    LOAD(set_real, "fmi2SetReal") LOAD(get_real, "fmi2GetReal") LOAD(set_string, "fmi2SetString")
    LOAD(get_string, "fmi2GetString") LOAD(step, "fmi2DoStep") LOAD(terminate, "fmi2Terminate")
    LOAD(free_instance, "fmi2FreeInstance") LOAD(get_state, "fmi2GetFMUstate") LOAD(set_state, "fmi2SetFMUstate")
    LOAD(free_state, "fmi2FreeFMUstate") LOAD(serialized_size, "fmi2SerializedFMUstateSize")
    LOAD(serialize, "fmi2SerializeFMUstate") LOAD(deserialize, "fmi2DeSerializeFMUstate")
    return 0;
}

static int parse(int argc, char** argv, Run* run)
{
    /* the numbers are read in the locale set: the test writes them without a point (25e-2, 1e-4) */
    run->start = strtod(argv[4], NULL), run->h = strtod(argv[5], NULL), run->steps = atoi(argv[6]);
    for (int k = 7; k < argc; ++k) {
        const char kind = argv[k][0];
        const fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[k] + 2);
        const char* value = strchr(argv[k], '=') ? strchr(argv[k], '=') + 1 : "";
        if (kind == 'T' && run->n_tables < MAX_OUTPUTS) {
            char* text = value[0] == '@' ? read_file(value + 1) : malloc(strlen(value) + 1);
            CHECK(text, value);
            if (value[0] != '@') strcpy(text, value);
            run->table_vr[run->n_tables] = vr, run->tables[run->n_tables++] = text;
        } else if (kind == 'E') {
            run->eps_vr = vr, run->eps = strtod(value, NULL), run->has_eps = 1;
        } else if (kind == 'O' && run->n_outputs < MAX_OUTPUTS) {
            run->output_vr[run->n_outputs++] = vr;
        }
    }
    return 0;
}

/* the outputs now, as the hex of their bits, into line */
static int outputs(const Api* api, fmi2Component c, const Run* run, char* line)
{
    fmi2Real out[MAX_OUTPUTS];
    CHECK(api->get_real(c, run->output_vr, (size_t)run->n_outputs, out) == fmi2OK, "fmi2GetReal");
    line[0] = '\0';
    for (int k = 0; k < run->n_outputs; ++k) {
        unsigned long long bits;
        memcpy(&bits, &out[k], sizeof bits);
        sprintf(line + strlen(line), "%s%016llx", k ? " " : "", bits);
    }
    return 0;
}

static int initialise(const Api* api, fmi2Component c, const Run* run)
{
    CHECK(api->setup(c, fmi2False, 0.0, run->start, fmi2False, 0.0) == fmi2OK, "fmi2SetupExperiment");
    CHECK(api->enter(c) == fmi2OK, "fmi2EnterInitializationMode");
    CHECK(api->set_string(c, run->table_vr, (size_t)run->n_tables, (const fmi2String*)run->tables) == fmi2OK,
          "fmi2SetString");
    CHECK(!run->has_eps || api->set_real(c, &run->eps_vr, 1, &run->eps) == fmi2OK, "fmi2SetReal eps");
    for (int k = 0; k < run->n_tables; ++k) {
        fmi2String text = NULL;
        CHECK(api->get_string(c, &run->table_vr[k], 1, &text) == fmi2OK && strcmp(text, run->tables[k]) == 0,
              "the text read back");
    }
    return 0;
}

/* lines[0]: in initialisation mode, lines[1] after it, lines[k + 2] after step k; the state after
 * step steps/2 serialised into *saved */
static int first_run(const Api* api, fmi2Component c, const Run* run, char (*lines)[MAX_LINE], fmi2Byte** saved,
                     size_t* size)
{
    for (int pass = -2; pass < run->steps; ++pass) {
        if (pass == -1) CHECK(api->exit(c) == fmi2OK, "fmi2ExitInitializationMode");
        if (pass >= 0) CHECK(api->step(c, run->start + pass * run->h, run->h, fmi2True) == fmi2OK, "fmi2DoStep");
        if (outputs(api, c, run, lines[pass + 2])) return 1;
        printf("%s\n", lines[pass + 2]);
        if (pass != run->steps / 2) continue;
        fmi2FMUstate state = NULL;
        CHECK(api->get_state(c, &state) == fmi2OK && api->serialized_size(c, state, size) == fmi2OK, "fmi2GetFMUstate");
        *saved = malloc(*size);
        CHECK(*saved && api->serialize(c, state, *saved, *size) == fmi2OK, "fmi2SerializeFMUstate");
        CHECK(api->get_state(c, &state) == fmi2OK, "fmi2GetFMUstate into the state got before");
        CHECK(api->free_state(c, &state) == fmi2OK, "fmi2FreeFMUstate");
    }
    return 0;
}

/* back to the half-way state through its bytes: the same second half, to the bit */
static int replay(const Api* api, fmi2Component c, const Run* run, char (*lines)[MAX_LINE], const fmi2Byte* saved,
                  size_t size)
{
    fmi2FMUstate state = NULL;
    CHECK(api->deserialize(c, saved, size - 1, &state) == fmi2Error, "a truncated state refused");
    CHECK(api->deserialize(c, saved, size, &state) == fmi2OK, "fmi2DeSerializeFMUstate");
    CHECK(api->set_state(c, state) == fmi2OK && api->free_state(c, &state) == fmi2OK, "fmi2SetFMUstate");
    for (int pass = run->steps / 2 + 1; pass < run->steps; ++pass) {
        char line[MAX_LINE];
        CHECK(api->step(c, run->start + pass * run->h, run->h, fmi2True) == fmi2OK, "fmi2DoStep after the state");
        if (outputs(api, c, run, line)) return 1;
        CHECK(strcmp(line, lines[pass + 2]) == 0, "the second half again from the restored state");
    }
    return 0;
}

/* after a reset, a malformed first table: refused when read in initialisation mode, fails the first step */
static int malformed(const Api* api, fmi2Component c, const Run* run)
{
    const fmi2String text = "0 1; 0.5";
    fmi2Real out[MAX_OUTPUTS];
    CHECK(api->reset(c) == fmi2OK && api->setup(c, fmi2False, 0.0, run->start, fmi2False, 0.0) == fmi2OK &&
          api->enter(c) == fmi2OK && api->set_string(c, run->table_vr, 1, &text) == fmi2OK, "reset");
    CHECK(api->get_real(c, run->output_vr, (size_t)run->n_outputs, out) == fmi2Error, "a malformed table read early");
    CHECK(api->exit(c) == fmi2OK && api->step(c, run->start, run->h, fmi2True) == fmi2Discard,
          "a malformed table fails the first step");
    return 0;
}

int main(int argc, char** argv)
{
    if (argc < 7) return 2;
    setlocale(LC_ALL, "");
    fprintf(stderr, "the host's decimal point: '%s'\n", localeconv()->decimal_point);
    void* library = load_library(argv[1]);
    if (!library) return fprintf(stderr, "%s\n", load_error()), 2;
    Api api;
    Run run = {0};
    if (load(library, &api) || parse(argc, argv, &run)) return 2;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = api.instantiate("c_host", fmi2CoSimulation, argv[3], argv[2], &callbacks, fmi2False, fmi2True);
    CHECK(c, "fmi2Instantiate");
    char(*lines)[MAX_LINE] = calloc((size_t)run.steps + 2, MAX_LINE);
    fmi2Byte* saved = NULL;
    size_t size = 0;
    const int failed = !lines || initialise(&api, c, &run) || first_run(&api, c, &run, lines, &saved, &size) ||
                       (saved && replay(&api, c, &run, lines, saved, size)) || malformed(&api, c, &run);
    api.terminate(c);
    api.free_instance(c);
    for (int k = 0; k < run.n_tables; ++k) free(run.tables[k]);
    free(lines);
    free(saved);
    return failed;
}
