/* The sensor model's noise generator: CPython's random.Random, so that the C and the
 * Python controller draw the same noise from the same seed (ReadhesionController's
 * noise_seed). The Mersenne Twister MT19937 (Matsumoto & Nishimura 1998) seeded as
 * random.seed(int) seeds it (init_by_array of the seed's 32-bit words), random() as
 * CPython's 53-bit random_random, gauss() as Lib/random.py's Box-Muller with its
 * cached second value. Plain data: the FMU state copies it. */
#ifndef TRACTION_PHYSICS_RANDOM_H
#define TRACTION_PHYSICS_RANDOM_H

#include <stdint.h>

#define TP_MT_N 624

typedef struct {
    uint32_t mt[TP_MT_N];
    int index;
    int has_gauss_next;
    double gauss_next;
} RandomGenerator;

/* random.Random(seed) for an integer seed with |seed| < 2^63 */
void tp_random_seed(RandomGenerator* r, long long seed);
/* random.random(): [0, 1) with 53 random bits */
double tp_random_random(RandomGenerator* r);
/* random.gauss(mu, sigma) */
double tp_random_gauss(RandomGenerator* r, double mu, double sigma);

#endif
