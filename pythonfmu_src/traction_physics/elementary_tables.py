"""The constants of the elementary functions (elementary.py; the C twin's are the same doubles in
native/traction_physics/elementary_tables.h), written as the hexadecimal doubles they are.
Each is a value computed to 80 decimal digits and rounded once (tests/native/elementary_constants.py
derives them anew and the tests compare both files against it):

- ``EXP_*``: 32 / ln 2; ln 2 / 32 as a head of 32 bits and its tail; 2^(j/32) for j = 0..31 as the
  nearest double and the nearest double to the rest; 1/n! for n = 3..6.
- ``LOG_*``: ln 2 as a head of 42 bits and its tail; sqrt(1/2); 2/(2i+1) for i = 1..11.
- ``PIO2_*``: pi/2 as three heads of 33 bits, each with the nearest double to what is left after it
  (Cody and Waite's reduction); 2/pi; the Taylor coefficients of sin (x^3 to x^19) and cos (x^4 to x^18).
- ``ATAN_*``: the series' (-1)^k/(2k+1) for k = 1..9; atan(j/16) for j = 0..39 and pi/2 - atan(j/16)
  for j = 0..7, each as the nearest double and the nearest double to the rest.
"""
from __future__ import annotations


def _doubles(*texts: str) -> tuple[float, ...]:
    return tuple(map(float.fromhex, texts))


EXP_INV_STEP = float.fromhex("0x1.71547652b82fep+5")
EXP_STEP_HEAD = float.fromhex("0x1.62e42fee00000p-6")
EXP_STEP_TAIL = float.fromhex("0x1.a39ef35793c76p-38")
EXP_TABLE_HI = _doubles(
    "0x1.0000000000000p+0", "0x1.059b0d3158574p+0", "0x1.0b5586cf9890fp+0",
    "0x1.11301d0125b51p+0", "0x1.172b83c7d517bp+0", "0x1.1d4873168b9aap+0",
    "0x1.2387a6e756238p+0", "0x1.29e9df51fdee1p+0", "0x1.306fe0a31b715p+0",
    "0x1.371a7373aa9cbp+0", "0x1.3dea64c123422p+0", "0x1.44e086061892dp+0",
    "0x1.4bfdad5362a27p+0", "0x1.5342b569d4f82p+0", "0x1.5ab07dd485429p+0",
    "0x1.6247eb03a5585p+0", "0x1.6a09e667f3bcdp+0", "0x1.71f75e8ec5f74p+0",
    "0x1.7a11473eb0187p+0", "0x1.82589994cce13p+0", "0x1.8ace5422aa0dbp+0",
    "0x1.93737b0cdc5e5p+0", "0x1.9c49182a3f090p+0", "0x1.a5503b23e255dp+0",
    "0x1.ae89f995ad3adp+0", "0x1.b7f76f2fb5e47p+0", "0x1.c199bdd85529cp+0",
    "0x1.cb720dcef9069p+0", "0x1.d5818dcfba487p+0", "0x1.dfc97337b9b5fp+0",
    "0x1.ea4afa2a490dap+0", "0x1.f50765b6e4540p+0",
)
EXP_TABLE_LO = _doubles(
    "0x0.0p+0", "0x1.d73e2a475b465p-55", "0x1.8a62e4adc610bp-54",
    "-0x1.6c51039449b3ap-54", "-0x1.19041b9d78a76p-55", "0x1.e016e00a2643cp-54",
    "0x1.9b07eb6c70573p-54", "0x1.612e8afad1255p-55", "0x1.6f46ad23182e4p-55",
    "-0x1.63aeabf42eae2p-54", "0x1.ada0911f09ebcp-55", "0x1.89b7a04ef80d0p-59",
    "0x1.d4397afec42e2p-56", "-0x1.07abe1db13cadp-55", "0x1.6324c054647adp-54",
    "-0x1.383c17e40b497p-54", "-0x1.bdd3413b26456p-54", "-0x1.16e4786887a99p-55",
    "-0x1.41577ee04992fp-55", "-0x1.d4c1dd41532d8p-54", "0x1.6e9f156864b27p-54",
    "-0x1.75fc781b57ebcp-57", "0x1.c7c46b071f2bep-56", "-0x1.d2f6edb8d41e1p-54",
    "0x1.7a1cd345dcc81p-54", "-0x1.5584f7e54ac3bp-56", "0x1.11065895048ddp-55",
    "0x1.503cbd1e949dbp-56", "0x1.2ed02d75b3707p-55", "-0x1.1a5cd4f184b5cp-54",
    "-0x1.e9c23179c2893p-54", "0x1.9d3e12dd8a18bp-54",
)
EXP_TAYLOR = _doubles(
    "0x1.5555555555555p-3", "0x1.5555555555555p-5", "0x1.1111111111111p-7",
    "0x1.6c16c16c16c17p-10",
)
LOG_LN2_HEAD = float.fromhex("0x1.62e42fefa3800p-1")
LOG_LN2_TAIL = float.fromhex("0x1.ef35793c76730p-45")
LOG_SQRT_HALF = float.fromhex("0x1.6a09e667f3bcdp-1")
LOG_SERIES = _doubles(
    "0x1.5555555555555p-1", "0x1.999999999999ap-2", "0x1.2492492492492p-2",
    "0x1.c71c71c71c71cp-3", "0x1.745d1745d1746p-3", "0x1.3b13b13b13b14p-3",
    "0x1.1111111111111p-3", "0x1.e1e1e1e1e1e1ep-4", "0x1.af286bca1af28p-4",
    "0x1.8618618618618p-4", "0x1.642c8590b2164p-4",
)
PIO2_HEAD1 = float.fromhex("0x1.921fb54400000p+0")
PIO2_TAIL1 = float.fromhex("0x1.0b4611a626331p-34")
PIO2_HEAD2 = float.fromhex("0x1.0b4611a600000p-34")
PIO2_TAIL2 = float.fromhex("0x1.3198a2e037073p-69")
PIO2_HEAD3 = float.fromhex("0x1.3198a2e000000p-69")
PIO2_TAIL3 = float.fromhex("0x1.b839a252049c1p-104")
TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
SIN_TAYLOR = _doubles(
    "-0x1.5555555555555p-3", "0x1.1111111111111p-7", "-0x1.a01a01a01a01ap-13",
    "0x1.71de3a556c734p-19", "-0x1.ae64567f544e4p-26", "0x1.6124613a86d09p-33",
    "-0x1.ae7f3e733b81fp-41", "0x1.952c77030ad4ap-49", "-0x1.2f49b46814157p-57",
)
COS_TAYLOR = _doubles(
    "0x1.5555555555555p-5", "-0x1.6c16c16c16c17p-10", "0x1.a01a01a01a01ap-16",
    "-0x1.27e4fb7789f5cp-22", "0x1.1eed8eff8d898p-29", "-0x1.93974a8c07c9dp-37",
    "0x1.ae7f3e733b81fp-45", "-0x1.6827863b97d97p-53",
)
ATAN_SERIES = _doubles(
    "-0x1.5555555555555p-2", "0x1.999999999999ap-3", "-0x1.2492492492492p-3",
    "0x1.c71c71c71c71cp-4", "-0x1.745d1745d1746p-4", "0x1.3b13b13b13b14p-4",
    "-0x1.1111111111111p-4", "0x1.e1e1e1e1e1e1ep-5", "-0x1.af286bca1af28p-5",
)
ATAN_TABLE_HI = _doubles(
    "0x0.0p+0", "0x1.ff55bb72cfdeap-5", "0x1.fd5ba9aac2f6ep-4",
    "0x1.7b97b4bce5b02p-3", "0x1.f5b75f92c80ddp-3", "0x1.362773707ebccp-2",
    "0x1.6f61941e4def1p-2", "0x1.a64eec3cc23fdp-2", "0x1.dac670561bb4fp-2",
    "0x1.0657e94db30d0p-1", "0x1.1e00babdefeb4p-1", "0x1.345f01cce37bbp-1",
    "0x1.4978fa3269ee1p-1", "0x1.5d58987169b18p-1", "0x1.700a7c5784634p-1",
    "0x1.819d0b7158a4dp-1", "0x1.921fb54442d18p-1", "0x1.a1a25f2c82506p-1",
    "0x1.b034f38649c88p-1", "0x1.bde70ed439fe7p-1", "0x1.cac7c57846f9ep-1",
    "0x1.d6e57cf4f0acap-1", "0x1.e24dd44c855d1p-1", "0x1.ed0d97c9041c9p-1",
    "0x1.f730bd281f69bp-1", "0x1.006132e34d617p+0", "0x1.04e67277a01d7p+0",
    "0x1.092ce471853ccp+0", "0x1.0d38f2c5ba09fp+0", "0x1.110eb007f39f7p+0",
    "0x1.14b1dd5f90ce1p+0", "0x1.1825f074030d9p+0", "0x1.1b6e192ebbe44p+0",
    "0x1.1e8d473c5d5cap+0", "0x1.21862f3fade36p+0", "0x1.245b4faf23111p+0",
    "0x1.270ef55a53a25p+0", "0x1.29a33f97bdbeap+0", "0x1.2c1a241d66dc3p+0",
    "0x1.2e75728833a54p+0",
)
ATAN_TABLE_LO = _doubles(
    "0x0.0p+0", "-0x1.c934d86d23f1dp-60", "-0x1.cd37686760c17p-59",
    "0x1.347b0b4f881cap-58", "0x1.8ab6e3cf7afbdp-57", "-0x1.963a544b672d8p-57",
    "-0x1.c63aae6f6e918p-56", "-0x1.24dec1b50b7ffp-56", "0x1.a2b7f222f65e2p-56",
    "-0x1.d5b495f6349e6p-56", "-0x1.928df287a668fp-58", "0x1.1021137c71102p-55",
    "0x1.2419a87f2a458p-56", "0x1.0028e4bc5e7cap-57", "-0x1.8c34d25aadef6p-56",
    "-0x1.bf76229d3b917p-56", "0x1.1a62633145c07p-55", "-0x1.8b4c3611182fcp-57",
    "-0x1.be88d6936f833p-55", "-0x1.a2b56372c05efp-56", "0x1.0dae13ad18a6bp-55",
    "-0x1.763b9456ae66ep-55", "0x1.f7ac612ab33d8p-55", "-0x1.2629e3b5da490p-58",
    "0x1.007887af0cbbdp-56", "0x1.b343dfa868d93p-54", "0x1.7115496c13eb6p-57",
    "0x1.269f9b3e200c2p-55", "-0x1.bd0dc231bfd70p-54", "-0x1.12b2ff85e5500p-54",
    "-0x1.212d570a63fa2p-56", "-0x1.9523f0af0d3b5p-58", "0x1.b1b466a88828ep-54",
    "0x1.40b5b2505c143p-54", "0x1.4887628d68748p-54", "-0x1.bcadba0fe318bp-54",
    "-0x1.a66b1af5f84fbp-54", "0x1.20768f82d028dp-54", "0x1.82b2d58b6a8e9p-54",
    "0x1.16e3ef7326bdap-56",
)
ATAN_COMPLEMENT_HI = _doubles(
    "0x1.921fb54442d18p+0", "0x1.82250768ac529p+0", "0x1.7249faa996a21p+0",
    "0x1.62acbeaca61b8p+0", "0x1.5368c951e9cfdp+0", "0x1.4495d86823225p+0",
    "0x1.3647503caf55cp+0", "0x1.288bfa3512419p+0",
)
ATAN_COMPLEMENT_LO = _doubles(
    "0x1.1a62633145c07p-54", "-0x1.e78c96d05afcbp-58", "0x1.a8cc1e7480c68p-54",
    "0x1.c6ac9f134fa91p-60", "-0x1.96f47948a99f1p-54", "0x1.4d29adbab2a62p-54",
    "0x1.17e21d9a42c9ap-55", "0x1.8e684e7a2281bp-56",
)
