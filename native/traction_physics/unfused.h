/* Included first by every C file of the FMUs (the models, their physics, the FMI shell): each
 * product and each sum is rounded on its own, as in the Python models, whatever flags a host's
 * build passes. A fused multiply-add (a*b + c rounded once) gives other last bits, and the FMU's
 * sources carry no compiler flags for a host that builds them (FMI 2.0's sourceFiles, FMI 3.0's
 * buildDescription): clang contracts by default, and gcc in its GNU modes. cosim's own build
 * also passes -ffp-contract=off (cosim/fmu/c_flags.py). */
#ifndef TRACTION_PHYSICS_UNFUSED_H
#define TRACTION_PHYSICS_UNFUSED_H

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

#endif
