#include "unfused.h" /* first: no fused multiply-add in this file */

#include "errors.h"

#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int tp_fail(tp_error* err, const char* kind, const char* format, ...)
{
    if (err) {
        snprintf(err->kind, sizeof err->kind, "%s", kind);
        va_list args;
        va_start(args, format);
        vsnprintf(err->message, sizeof err->message, format, args);
        va_end(args);
    }
    return -1;
}

/* float_repr_style 'short': the fewest significant digits that round-trip, written in
 * fixed notation when the decimal exponent is in [-4, 16), else as d.ddde+XX. */
const char* tp_repr(double x, char* buf, size_t size)
{
    if (isnan(x)) return snprintf(buf, size, "nan"), buf;
    if (isinf(x)) return snprintf(buf, size, x < 0 ? "-inf" : "inf"), buf;
    char sci[40];
    for (int digits = 1; digits <= 17; ++digits) {
        snprintf(sci, sizeof sci, "%.*e", digits - 1, x);
        if (strtod(sci, NULL) == x) break;
    }
    /* sci is [-]d[.ddd]e(+|-)XX */
    const char* mantissa = sci[0] == '-' ? sci + 1 : sci;
    char* e = strchr(sci, 'e');
    int exponent = atoi(e + 1);
    *e = '\0';
    char digits[20];
    size_t n = 0;
    for (const char* p = mantissa; *p; ++p)
        if (*p >= '0' && *p <= '9') digits[n++] = *p; /* not the point, whatever the locale writes */
    digits[n] = '\0';
    const char* sign = x < 0 || (x == 0 && signbit(x)) ? "-" : "";
    if (exponent < -4 || exponent >= 16) {
        if (n == 1) snprintf(buf, size, "%s%ce%c%02d", sign, digits[0], exponent < 0 ? '-' : '+', abs(exponent));
        else snprintf(buf, size, "%s%c.%se%c%02d", sign, digits[0], digits + 1, exponent < 0 ? '-' : '+',
                      abs(exponent));
    } else if (exponent < 0) {
        snprintf(buf, size, "%s0.%0*d%s", sign, -exponent - 1, 0, digits);
        if (exponent == -1) snprintf(buf, size, "%s0.%s", sign, digits);
    } else if ((size_t)exponent + 1 >= n) {
        snprintf(buf, size, "%s%s%0*d.0", sign, digits, (int)((size_t)exponent + 1 - n), 0);
        if ((size_t)exponent + 1 == n) snprintf(buf, size, "%s%s.0", sign, digits);
    } else {
        snprintf(buf, size, "%s%.*s.%s", sign, exponent + 1, digits, digits + exponent + 1);
    }
    return buf;
}

const char* tp_format_g(double x, int digits, char* buf, size_t size)
{
    snprintf(buf, size, "%.*g", digits, x);
    const char* point = localeconv()->decimal_point;
    const size_t width = strlen(point);
    char* at = width && strcmp(point, ".") != 0 ? strstr(buf, point) : NULL;
    if (at) {
        *at = '.';
        memmove(at + 1, at + width, strlen(at + width) + 1);
    }
    return buf;
}
