/* Signal source FMU (SignalSource.py's twin): piecewise-constant outputs from step tables, the
 * scenario's time-varying inputs carried into an SSP archive (cosim/interop/ssp.py), so that an
 * archive of native FMUs needs no Python in the host.
 *
 * Output y<k> follows the String parameter table_y<k> = "t0 v0; t1 v1; ...": at time t it is the
 * value of the last row with t_i <= t + eps (Python's bisect_right, step for step, then the first
 * row before the first time). In initialisation mode a read of an output takes its table as set so
 * far, at the start time; after doStep(t, h) it is the value at t + h. A table is read as the Python
 * reads it: ASCII text, rows split at ';', fields at white space (str.split's), each number in
 * float()'s syntax and read by strtod, which rounds correctly as CPython's dtoa does; so the
 * outputs are the Python's to the bit, and a malformed table is refused with the same message.
 *
 * The tables read are the model's cache beside the state block (the texts themselves are in an
 * FMU state: fmu_texts.c), read again when the texts may have changed (texts_version). */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "SignalSource_variables.h"
#include "fmu_shell.h"
#include "traction_physics/errors.h"

#define V(name) (inst->v[VR_##name])
#define OUTPUTS 8 /* SignalSource.OUTPUTS */
#define QUOTED 60 /* SignalSource.QUOTED: how much of a malformed row a message quotes */

static const unsigned int TABLE_VR[OUTPUTS] = {VR_table_y1, VR_table_y2, VR_table_y3, VR_table_y4,
                                               VR_table_y5, VR_table_y6, VR_table_y7, VR_table_y8};
static const unsigned int OUTPUT_VR[OUTPUTS] = {VR_y1, VR_y2, VR_y3, VR_y4, VR_y5, VR_y6, VR_y7, VR_y8};

typedef struct {
    int read;              /* holds the table of the texts of texts_version `version` */
    unsigned long version;
    size_t n, capacity;
    double* times;
    double* values;
} StepTable;

typedef struct {
    StepTable tables[OUTPUTS];
} SourceCache;

/* ---- reading a table (SignalSource.parse_table) ------------------------------------ */
/* Python's str.isspace on ASCII: the white space str.split and str.strip take */
static int is_space(char c) { return c == ' ' || (c >= '\t' && c <= '\r') || (c >= '\x1c' && c <= '\x1f'); }
static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* the end of the digits from s[i], single underscores allowed between two digits (float()'s) */
static size_t digit_part(const char* s, size_t n, size_t i)
{
    while (i < n && is_digit(s[i])) {
        ++i;
        if (i + 1 < n && s[i] == '_' && is_digit(s[i + 1])) ++i;
    }
    return i;
}

/* strtod of s[0, n) without its underscores, the point written as the C locale's (a host may
 * have set LC_NUMERIC): correctly rounded, as CPython's float() */
static double to_double(const char* s, size_t n)
{
    const char* point = localeconv()->decimal_point;
    const size_t size = n * (strlen(point) + 1) + 1;
    char small[128];
    char* text = size <= sizeof small ? small : malloc(size);
    if (!text) return NAN;
    size_t used = 0;
    for (size_t i = 0; i < n; ++i) {
        if (s[i] == '_') continue;
        if (s[i] != '.') {
            text[used++] = s[i];
            continue;
        }
        memcpy(text + used, point, strlen(point));
        used += strlen(point);
    }
    text[used] = '\0';
    const double x = strtod(text, NULL);
    if (text != small) free(text);
    return x;
}

/* Whether s[0, n) is a number in float()'s syntax (sign, digits, point, exponent) with a finite
 * value, and the value: "inf", "nan", hexadecimal and overflowing numbers are not. */
static int read_number(const char* s, size_t n, double* x)
{
    const size_t sign = n > 0 && (s[0] == '+' || s[0] == '-');
    const size_t whole = digit_part(s, n, sign);
    size_t end = whole, fraction = 0;
    if (end < n && s[end] == '.') {
        const size_t digits = digit_part(s, n, end + 1);
        fraction = digits - (end + 1);
        end = digits;
    }
    if (whole == sign && fraction == 0) return 0;
    if (end < n && (s[end] == 'e' || s[end] == 'E')) {
        size_t e = end + 1;
        e += e < n && (s[e] == '+' || s[e] == '-');
        end = digit_part(s, n, e);
        if (end == e) return 0;
    }
    if (end != n) return 0;
    *x = to_double(s, n);
    return isfinite(*x);
}

/* repr(s[:QUOTED]) as Python writes an ASCII str: its quote, \\, \t, \n, \r and \xhh escaped */
static const char* py_repr(const char* s, size_t n, char* out, size_t size)
{
    n = n < QUOTED ? n : QUOTED;
    const char quote = memchr(s, '\'', n) && !memchr(s, '"', n) ? '"' : '\'';
    size_t o = 0;
    out[o++] = quote;
    for (size_t i = 0; i < n && o + 6 < size; ++i) {
        const char c = s[i];
        const char* escape = c == '\t' ? "\\t" : c == '\n' ? "\\n" : c == '\r' ? "\\r" : NULL;
        if (escape) o += (size_t)snprintf(out + o, size - o, "%s", escape);
        else if (c == quote || c == '\\') o += (size_t)snprintf(out + o, size - o, "\\%c", c);
        else if (c < ' ' || c == '\x7f') o += (size_t)snprintf(out + o, size - o, "\\x%02x", (unsigned)c);
        else out[o++] = c;
    }
    out[o++] = quote;
    out[o] = '\0';
    return out;
}

/* One stripped row s[0, n) of the table `name` appended to t: two finite numbers, its time after the last */
static int read_row(const char* s, size_t n, const char* name, StepTable* t, tp_error* err)
{
    double x[2];
    int fields = 0;
    for (size_t i = 0; i < n && fields >= 0;) {
        while (i < n && is_space(s[i])) ++i;
        size_t end = i;
        while (end < n && !is_space(s[end])) ++end;
        fields = fields < 2 && read_number(s + i, end - i, &x[fields]) ? fields + 1 : -1;
        i = end;
    }
    char quoted[4 * QUOTED + 8];
    if (fields != 2)
        return tp_fail(err, "ValueError", "%s: table row %s: expected 'time value', two finite numbers", name,
                       py_repr(s, n, quoted, sizeof quoted));
    if (t->n > 0 && x[0] <= t->times[t->n - 1])
        return tp_fail(err, "ValueError", "%s: table row %s: its time is not after the previous row's", name,
                       py_repr(s, n, quoted, sizeof quoted));
    t->times[t->n] = x[0];
    t->values[t->n] = x[1];
    t->n += 1;
    return 0;
}

static int reserve(StepTable* t, size_t rows)
{
    if (rows <= t->capacity) return 0;
    double* times = realloc(t->times, rows * sizeof *times);
    if (times) t->times = times;
    double* values = times ? realloc(t->values, rows * sizeof *values) : NULL;
    if (values) t->values = values;
    if (!values) return -1;
    t->capacity = rows;
    return 0;
}

/* The table `name` from `text` into t: 0, or -1 with err naming the table and the row */
static int parse_table(const char* text, const char* name, StepTable* t, tp_error* err)
{
    size_t rows = 1;
    for (const char* p = text; *p; ++p) {
        if ((unsigned char)*p >= 0x80)
            return tp_fail(err, "ValueError", "%s: character %lu of the table is not ASCII", name,
                           (unsigned long)(p - text));
        rows += *p == ';';
    }
    if (reserve(t, rows) != 0) return tp_fail(err, "MemoryError", "%s: no memory for %lu rows", name, (unsigned long)rows);
    t->n = 0;
    for (const char* row = text;; ++row) {
        const char* end = row + strcspn(row, ";");
        const char* first = row;
        const char* last = end;
        while (first < last && is_space(*first)) ++first;
        while (last > first && is_space(last[-1])) --last;
        if (first < last && read_row(first, (size_t)(last - first), name, t, err) != 0) return -1;
        if (!*end) break;
        row = end;
    }
    if (t->n == 0) return tp_fail(err, "ValueError", "%s: the table has no rows (expected 't0 v0; t1 v1; ...')", name);
    return 0;
}

/* ---- the model -------------------------------------------------------------------- */
/* table k as the texts hold it now (read again if they may have changed); NULL, err set, if malformed */
static const StepTable* table(tp_instance* inst, int k, tp_error* err)
{
    if (!inst->cache) inst->cache = calloc(1, sizeof(SourceCache));
    if (!inst->cache) return tp_fail(err, "MemoryError", "no memory for the tables"), NULL;
    StepTable* t = &((SourceCache*)inst->cache)->tables[k];
    if (t->read && t->version == inst->texts_version) return t;
    t->read = 0;
    if (parse_table(inst->texts[TABLE_VR[k]], inst->model->variables[TABLE_VR[k]].name, t, err) != 0) return NULL;
    t->read = 1;
    t->version = inst->texts_version;
    return t;
}

/* bisect.bisect_right(times, x) - 1, at least 0: the row in force at x */
static double value_at(const StepTable* t, double x)
{
    size_t lo = 0, hi = t->n;
    while (lo < hi) {
        const size_t mid = (lo + hi) / 2;
        if (x < t->times[mid]) hi = mid;
        else lo = mid + 1;
    }
    return t->values[lo > 0 ? lo - 1 : 0];
}

static int set_outputs(tp_instance* inst, double time, tp_error* err)
{
    for (int k = 0; k < OUTPUTS; ++k) {
        const StepTable* t = table(inst, k, err);
        if (!t) return -1;
        inst->v[OUTPUT_VR[k]] = value_at(t, time + V(eps));
    }
    return 0;
}

/* exit of initialisation: every table read (a malformed one fails it, the outputs NaN, as the Python's) */
static int start(tp_instance* inst, tp_error* err)
{
    for (int k = 0; k < OUTPUTS; ++k) inst->v[OUTPUT_VR[k]] = NAN;
    if (!(isfinite(V(eps)) && V(eps) >= 0.0)) {
        char value[40];
        return tp_fail(err, "ValueError", "eps must be a finite number >= 0 s, got %s",
                       tp_repr(V(eps), value, sizeof value));
    }
    for (int k = 0; k < OUTPUTS; ++k)
        if (!table(inst, k, err)) return -1;
    return set_outputs(inst, inst->core->time, err);
}

static int advance(tp_instance* inst, double t, double h, tp_error* err) { return set_outputs(inst, t + h, err); }

/* in initialisation mode: output vr from its table as set so far, at the start time */
static int initial_output(tp_instance* inst, unsigned int vr, tp_error* err)
{
    int k = 0;
    while (OUTPUT_VR[k] != vr) ++k;
    const StepTable* t = table(inst, k, err);
    if (!t) return -1;
    inst->v[vr] = value_at(t, inst->core->time + V(eps));
    return 0;
}

static void internal_state(const tp_instance* inst, double* values) { (void)inst, (void)values; }

static void release(tp_instance* inst)
{
    SourceCache* cache = inst->cache;
    if (!cache) return;
    for (int k = 0; k < OUTPUTS; ++k) {
        free(cache->tables[k].times);
        free(cache->tables[k].values);
    }
    free(cache);
    inst->cache = NULL;
}

const tp_model TP_MODEL = {.identifier = TP_MODEL_IDENTIFIER, .guid = TP_MODEL_GUID, .n_variables = TP_N_VARIABLES,
                           .variables = TP_VARIABLES, .data_size = 0, .n_internal = 0, .internal_names = NULL,
                           .start = start, .advance = advance, .internal_state = internal_state,
                           .initial_output = initial_output, .release = release};
