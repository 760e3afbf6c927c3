/* elementary_host IN OUT: the project's elementary functions (native/traction_physics/elementary.c)
 * on every double of the file IN (raw, little-endian), their results written to OUT in the same
 * form, six for each argument: exp, log, sin, cos, atan, square. Built for each platform, the
 * outputs must be the same bytes (tests/native/test_native_cross_elementary.py). */
#include <stdio.h>

#include "traction_physics/elementary.h"

int main(int argc, char** argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: elementary_host IN OUT\n");
        return 2;
    }
    FILE* in = fopen(argv[1], "rb");
    FILE* out = fopen(argv[2], "wb");
    if (!in || !out) {
        fprintf(stderr, "elementary_host: cannot open %s\n", !in ? argv[1] : argv[2]);
        return 2;
    }
    double x;
    while (fread(&x, sizeof x, 1, in) == 1) {
        const double y[6] = {tpm_exp(x), tpm_log(x), tpm_sin(x), tpm_cos(x), tpm_atan(x), tpm_square(x)};
        fwrite(y, sizeof y[0], 6, out);
    }
    fclose(in);
    return fclose(out) == 0 ? 0 : 1;
}
