#include "unfused.h" /* first: no fused multiply-add in this file */

#include "random.h"
#include "elementary.h"

#include <math.h>

#define MATRIX_A 0x9908b0dfU
#define UPPER_MASK 0x80000000U
#define LOWER_MASK 0x7fffffffU

static void init_genrand(RandomGenerator* r, uint32_t s)
{
    uint32_t* mt = r->mt;
    mt[0] = s;
    for (int i = 1; i < TP_MT_N; ++i) mt[i] = 1812433253U * (mt[i - 1] ^ (mt[i - 1] >> 30)) + (uint32_t)i;
    r->index = TP_MT_N;
}

/* init_by_array, as CPython's _randommodule.c */
static void init_by_array(RandomGenerator* r, const uint32_t* key, int length)
{
    uint32_t* mt = r->mt;
    init_genrand(r, 19650218U);
    int i = 1, j = 0;
    for (int k = TP_MT_N > length ? TP_MT_N : length; k; --k) {
        mt[i] = (mt[i] ^ ((mt[i - 1] ^ (mt[i - 1] >> 30)) * 1664525U)) + key[j] + (uint32_t)j; /* non linear */
        ++i;
        ++j;
        if (i >= TP_MT_N) {
            mt[0] = mt[TP_MT_N - 1];
            i = 1;
        }
        if (j >= length) j = 0;
    }
    for (int k = TP_MT_N - 1; k; --k) {
        mt[i] = (mt[i] ^ ((mt[i - 1] ^ (mt[i - 1] >> 30)) * 1566083941U)) - (uint32_t)i; /* non linear */
        ++i;
        if (i >= TP_MT_N) {
            mt[0] = mt[TP_MT_N - 1];
            i = 1;
        }
    }
    mt[0] = 0x80000000U; /* MSB is 1, assuring a non-zero initial array */
}

void tp_random_seed(RandomGenerator* r, long long seed)
{
    /* random.seed(n): the 32-bit words of |n|, least significant first, at least one */
    unsigned long long n = seed < 0 ? 0ULL - (unsigned long long)seed : (unsigned long long)seed;
    uint32_t key[2] = {(uint32_t)(n & 0xffffffffU), (uint32_t)(n >> 32)};
    init_by_array(r, key, key[1] ? 2 : 1);
    r->has_gauss_next = 0;
    r->gauss_next = 0.0;
}

static uint32_t genrand_uint32(RandomGenerator* r)
{
    static const uint32_t mag01[2] = {0x0U, MATRIX_A};
    uint32_t* mt = r->mt;
    if (r->index >= TP_MT_N) { /* generate N words at one time */
        int kk;
        uint32_t y;
        for (kk = 0; kk < TP_MT_N - 397; ++kk) {
            y = (mt[kk] & UPPER_MASK) | (mt[kk + 1] & LOWER_MASK);
            mt[kk] = mt[kk + 397] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        for (; kk < TP_MT_N - 1; ++kk) {
            y = (mt[kk] & UPPER_MASK) | (mt[kk + 1] & LOWER_MASK);
            mt[kk] = mt[kk + (397 - TP_MT_N)] ^ (y >> 1) ^ mag01[y & 0x1U];
        }
        y = (mt[TP_MT_N - 1] & UPPER_MASK) | (mt[0] & LOWER_MASK);
        mt[TP_MT_N - 1] = mt[396] ^ (y >> 1) ^ mag01[y & 0x1U];
        r->index = 0;
    }
    uint32_t y = mt[r->index++];
    y ^= (y >> 11);
    y ^= (y << 7) & 0x9d2c5680U;
    y ^= (y << 15) & 0xefc60000U;
    y ^= (y >> 18);
    return y;
}

double tp_random_random(RandomGenerator* r)
{
    const uint32_t a = genrand_uint32(r) >> 5, b = genrand_uint32(r) >> 6;
    return ((double)a * 67108864.0 + (double)b) * (1.0 / 9007199254740992.0);
}

double tp_random_gauss(RandomGenerator* r, double mu, double sigma)
{
    double z;
    if (r->has_gauss_next) {
        z = r->gauss_next;
        r->has_gauss_next = 0;
    } else {
        const double x2pi = tp_random_random(r) * (2.0 * 3.141592653589793); /* TWOPI */
        const double g2rad = sqrt(-2.0 * tpm_log(1.0 - tp_random_random(r)));
        double cos_x, sin_x;
        tpm_cos_sin(x2pi, &cos_x, &sin_x);
        z = cos_x * g2rad;
        r->gauss_next = sin_x * g2rad;
        r->has_gauss_next = 1;
    }
    return mu + z * sigma;
}
