"""FMU state: get/set and serialise the whole internal state; fmi2Reset."""
import math

import pytest

from fmu_util import LoadedFmu

#: Each FMU driven into an interesting state: inputs per step k
SCENARIOS = {
    "TractionMotor": lambda k: {"T_e_ref": 200.0 if k < 25 else -80.0, "omega_motor": 6.0 + 0.01 * k},
    "RollerRig": lambda k: {"T_e": 150.0 if k % 40 < 25 else -20.0, "mu0": 0.06, "A": 0.4, "B": 0.2},
    "ReadhesionController": lambda k: {"omega_ref": 2 * math.pi + 0.5,
                                       "omega_motor": 2 * math.pi + 0.5 * (1 - math.exp(-k / 20)),
                                       "i_a": 1.0, "u_a": 10.0},
}
H = 1e-4


def run(fmu, name, k0, n):
    rows = []
    for k in range(k0, k0 + n):
        fmu.set(**SCENARIOS[name](k))
        assert fmu.step(H) == 0
        rows.append(fmu.get(*fmu.outputs()))
    return rows


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_restored_state_reproduces_the_steps_bit_for_bit(plant_fmus, name):
    fmu = LoadedFmu(plant_fmus[name])
    try:
        run(fmu, name, 0, 20)
        saved, saved_time = fmu.fmu.getFMUstate(), fmu.time
        first = run(fmu, name, 20, 30)
        fmu.fmu.setFMUstate(saved)
        fmu.time = saved_time
        again = run(fmu, name, 20, 30)
        assert again == first
        # and the steps after the state did change the outputs: the test can fail
        assert first[0] != first[-1]
        fmu.fmu.freeFMUstate(saved)
    finally:
        fmu.close()


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_serialised_state_restores_bit_for_bit(plant_fmus, name):
    fmu = LoadedFmu(plant_fmus[name])
    try:
        run(fmu, name, 0, 15)
        state = fmu.fmu.getFMUstate()
        blob = fmu.fmu.serializeFMUstate(state)
        fmu.fmu.freeFMUstate(state)
        saved_time = fmu.time
        first = run(fmu, name, 15, 20)
        restored = fmu.fmu.deSerializeFMUstate(blob)
        fmu.fmu.setFMUstate(restored)
        fmu.time = saved_time
        assert run(fmu, name, 15, 20) == first
    finally:
        fmu.close()


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_reset_returns_to_the_initial_state(plant_fmus, name):
    fmu = LoadedFmu(plant_fmus[name])
    try:
        first = run(fmu, name, 0, 25)
        fmu.fmu.reset()
        fmu.initialise()
        assert run(fmu, name, 0, 25) == first
    finally:
        fmu.close()
