/* Doubles as CSV text, each exactly as Python's repr writes it (the shortest digits that read
 * back to the same double; fixed notation for a decimal exponent in [-4, 16), else d.ddde+XX),
 * about ten times faster than repr: the CSV writer's formatter (native/csv_writer.c).
 *
 * The shortest digits are Ryu's (Ulf Adams, "Ryu: fast float-to-string conversion", PLDI
 * 2018; github.com/ulfjack/ryu, d2s.c, Apache 2.0 / Boost), written here from its published
 * algorithm; its two tables of 128-bit powers of five are computed at build time
 * (float_repr_tables.h, cosim/master/float_format.py). tests/test_float_format.py checks the
 * text against repr on edge cases and on a million random doubles. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "float_repr.h"
#include "float_repr_tables.h" /* DOUBLE_POW5_INV_SPLIT[342][2], DOUBLE_POW5_SPLIT[326][2] (low, high) */

#define MANTISSA_BITS 52
#define EXPONENT_BITS 11
#define BIAS 1023
#define POW5_INV_BITCOUNT 125
#define POW5_BITCOUNT 125

typedef unsigned __int128 u128;

static uint32_t pow5bits(int32_t e) { return (uint32_t)(((e * 1217359) >> 19) + 1); } /* ceil(log2(5^e)), e >= 1 */
static uint32_t log10_pow2(int32_t e) { return (uint32_t)((e * 78913) >> 18); }       /* floor(log10(2^e)) */
static uint32_t log10_pow5(int32_t e) { return (uint32_t)((e * 732923) >> 20); }      /* floor(log10(5^e)) */

static uint32_t pow5_factor(uint64_t value)
{
    uint32_t count = 0;
    while (value % 5 == 0) {
        value /= 5;
        ++count;
    }
    return count;
}

static int multiple_of_pow5(uint64_t value, uint32_t p) { return pow5_factor(value) >= p; }
static int multiple_of_pow2(uint64_t value, uint32_t p) { return (value & ((1ull << p) - 1)) == 0; }

static uint64_t mul_shift(uint64_t m, const uint64_t* mul, int32_t j)
{
    const u128 b0 = (u128)m * mul[0];
    const u128 b2 = (u128)m * mul[1];
    return (uint64_t)(((b0 >> 64) + b2) >> (j - 64));
}

/* The shortest decimal m 10^e of a finite nonzero |x| (Ryu's d2d). */
static void shortest(uint64_t ieee_mantissa, uint32_t ieee_exponent, uint64_t* digits, int32_t* exponent)
{
    int32_t e2;
    uint64_t m2;
    if (ieee_exponent == 0) {
        e2 = 1 - BIAS - MANTISSA_BITS - 2;
        m2 = ieee_mantissa;
    } else {
        e2 = (int32_t)ieee_exponent - BIAS - MANTISSA_BITS - 2;
        m2 = (1ull << MANTISSA_BITS) | ieee_mantissa;
    }
    const int accept_bounds = (m2 & 1) == 0;
    const uint64_t mv = 4 * m2;
    const uint32_t mm_shift = ieee_mantissa != 0 || ieee_exponent <= 1;
    uint64_t vr, vp, vm;
    int32_t e10;
    int vm_trailing_zeros = 0, vr_trailing_zeros = 0;
    if (e2 >= 0) {
        const uint32_t q = log10_pow2(e2) - (e2 > 3);
        e10 = (int32_t)q;
        const int32_t k = POW5_INV_BITCOUNT + (int32_t)pow5bits((int32_t)q) - 1;
        const int32_t i = -e2 + (int32_t)q + k;
        vr = mul_shift(4 * m2, DOUBLE_POW5_INV_SPLIT[q], i);
        vp = mul_shift(4 * m2 + 2, DOUBLE_POW5_INV_SPLIT[q], i);
        vm = mul_shift(4 * m2 - 1 - mm_shift, DOUBLE_POW5_INV_SPLIT[q], i);
        if (q <= 21) {
            if (mv % 5 == 0) vr_trailing_zeros = multiple_of_pow5(mv, q);
            else if (accept_bounds) vm_trailing_zeros = multiple_of_pow5(mv - 1 - mm_shift, q);
            else vp -= (uint64_t)multiple_of_pow5(mv + 2, q);
        }
    } else {
        const uint32_t q = log10_pow5(-e2) - (-e2 > 1);
        e10 = (int32_t)q + e2;
        const int32_t i = -e2 - (int32_t)q;
        const int32_t k = (int32_t)pow5bits(i) - POW5_BITCOUNT;
        const int32_t j = (int32_t)q - k;
        vr = mul_shift(4 * m2, DOUBLE_POW5_SPLIT[i], j);
        vp = mul_shift(4 * m2 + 2, DOUBLE_POW5_SPLIT[i], j);
        vm = mul_shift(4 * m2 - 1 - mm_shift, DOUBLE_POW5_SPLIT[i], j);
        if (q <= 1) {
            vr_trailing_zeros = 1;
            if (accept_bounds) vm_trailing_zeros = mm_shift == 1;
            else --vp;
        } else if (q < 63) {
            vr_trailing_zeros = multiple_of_pow2(mv, q);
        }
    }
    int32_t removed = 0;
    uint8_t last_removed = 0;
    uint64_t output;
    if (vm_trailing_zeros || vr_trailing_zeros) { /* the general case (rare) */
        /* digits are removed while the interval still holds a shorter number, then (vm ending in
         * zeros) while vm ends in zero */
        for (int pass = 0; pass < 2; ++pass) {
            while (pass == 0 ? vp / 10 > vm / 10 : vm_trailing_zeros && vm % 10 == 0) {
                if (pass == 0) vm_trailing_zeros &= vm % 10 == 0;
                vr_trailing_zeros &= last_removed == 0;
                last_removed = (uint8_t)(vr % 10);
                vr /= 10;
                vp /= 10;
                vm /= 10;
                ++removed;
            }
        }
        if (vr_trailing_zeros && last_removed == 5 && vr % 2 == 0) last_removed = 4; /* round half to even */
        output = vr + ((vr == vm && (!accept_bounds || !vm_trailing_zeros)) || last_removed >= 5);
    } else { /* the common case */
        int round_up = 0;
        if (vp / 100 > vm / 100) {
            round_up = vr % 100 >= 50;
            vr /= 100;
            vp /= 100;
            vm /= 100;
            removed += 2;
        }
        while (vp / 10 > vm / 10) {
            round_up = vr % 10 >= 5;
            vr /= 10;
            vp /= 10;
            vm /= 10;
            ++removed;
        }
        output = vr + (vr == vm || round_up);
    }
    *digits = output;
    *exponent = e10 + removed;
}

static const char DIGIT_PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* The number of decimal digits of m (1 <= m < 10^17: a double's shortest digits), tried from the
 * most: most recorded values need 16 or 17. */
static int decimal_length(uint64_t m)
{
    int n = 17;
    for (uint64_t bound = 10000000000000000ull; n > 1 && m < bound; bound /= 10) --n;
    return n;
}

static void write_pair(char* at, uint32_t pair) { memcpy(at, DIGIT_PAIRS + 2 * pair, 2); }

/* m's digits, the last one just before end: eight at a time in 32-bit arithmetic while m needs
 * 64 bits, then two at a time (Ryu's d2s.c writes its digits so). */
static void write_digits(uint64_t m, char* end)
{
    while (m >> 32) {
        const uint64_t q = m / 100000000;
        const uint32_t low = (uint32_t)(m - 100000000 * q), high = low / 10000, rest = low % 10000;
        write_pair(end - 2, rest % 100);
        write_pair(end - 4, rest / 100);
        write_pair(end - 6, high % 100);
        write_pair(end - 8, high / 100);
        end -= 8;
        m = q;
    }
    uint32_t v = (uint32_t)m;
    while (v >= 100) {
        end -= 2;
        write_pair(end, v % 100);
        v /= 100;
    }
    if (v >= 10) write_pair(end - 2, v);
    else *--end = (char)('0' + v);
}

/* repr(x) into out (at least 32 bytes); returns its length. */
static int format_double(double x, char* out)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    const int negative = (int)(bits >> 63);
    const uint64_t ieee_mantissa = bits & ((1ull << MANTISSA_BITS) - 1);
    const uint32_t ieee_exponent = (uint32_t)((bits >> MANTISSA_BITS) & ((1u << EXPONENT_BITS) - 1));
    char* p = out;
    if (ieee_exponent == (1u << EXPONENT_BITS) - 1) {
        const char* text = ieee_mantissa ? "nan" : (negative ? "-inf" : "inf");
        const int n = (int)strlen(text);
        memcpy(out, text, (size_t)n);
        return n;
    }
    if (negative) *p++ = '-';
    if (ieee_exponent == 0 && ieee_mantissa == 0) {
        memcpy(p, "0.0", 3);
        return (int)(p - out) + 3;
    }
    uint64_t m;
    int32_t e;
    shortest(ieee_mantissa, ieee_exponent, &m, &e);
    char d[20];
    const int n = decimal_length(m);
    write_digits(m, d + n);
    const int sci = e + n - 1; /* the decimal exponent of the first digit */
    if (sci < -4 || sci >= 16) {
        *p++ = d[0];
        if (n > 1) {
            *p++ = '.';
            memcpy(p, d + 1, (size_t)(n - 1));
            p += n - 1;
        }
        *p++ = 'e';
        *p++ = sci < 0 ? '-' : '+';
        const int magnitude = sci < 0 ? -sci : sci;
        if (magnitude >= 100) *p++ = (char)('0' + magnitude / 100);
        *p++ = (char)('0' + magnitude / 10 % 10);
        *p++ = (char)('0' + magnitude % 10);
    } else if (sci < 0) {
        *p++ = '0';
        *p++ = '.';
        for (int z = 0; z < -sci - 1; ++z) *p++ = '0';
        memcpy(p, d, (size_t)n);
        p += n;
    } else if (sci + 1 >= n) { /* an integer: its digits, zeros, ".0" */
        memcpy(p, d, (size_t)n);
        p += n;
        for (int z = 0; z < sci + 1 - n; ++z) *p++ = '0';
        *p++ = '.';
        *p++ = '0';
    } else {
        memcpy(p, d, (size_t)(sci + 1));
        p += sci + 1;
        *p++ = '.';
        memcpy(p, d + sci + 1, (size_t)(n - sci - 1));
        p += n - sci - 1;
    }
    return (int)(p - out);
}

/* n_rows rows of n_columns doubles as CSV lines into out (room for FLOAT_REPR_MAX bytes a value
 * plus a newline a row); returns the bytes written. A value
 * with the same bits as the one above it (a parameter, a held input: a fifth of a paper run's
 * values) copies that one's text instead of formatting it again. */
__attribute__((visibility("default"))) long long cosim_format_rows(const double* values, long long n_rows,
                                                                   int n_columns, char* out)
{
    long long* above = n_rows > 1 ? malloc(sizeof *above * (size_t)n_columns) : NULL; /* where its text starts */
    char* p = out;
    for (long long r = 0; r < n_rows; ++r) {
        const double* row = values + r * n_columns;
        for (int c = 0; c < n_columns; ++c) {
            const char* start = p;
            if (above && r > 0 && memcmp(row + c, row + c - n_columns, sizeof *row) == 0) {
                const char* text = out + above[c];
                while (*text != ',' && *text != '\n') *p++ = *text++;
            } else {
                p += format_double(row[c], p);
            }
            if (above) above[c] = start - out;
            *p++ = c + 1 < n_columns ? ',' : '\n';
        }
    }
    free(above);
    return p - out;
}
