name: robustness
description: >
  The robustness campaign (docs/robustness.md): the paper scenario (paper-with-controller.yaml)
  under measurement noise, model mismatch, other co-simulation algorithms, orders, processes and
  rates, other friction schedules and speeds, each case with and without re-adhesion control,
  and a scorecard of the criteria (a) to (e) for every case.
scenario: paper-with-controller.yaml
builds: native   # all-native: the campaign in seconds a case; --python runs it on the Python builds
grid:
  controller.readhesion_enabled: [false, true]
cases:
  # 1. the paper scenario as it is (Gauss-Seidel, order controller, motor, rig; every FMU at 1e-4 s)
  nominal: {}

  # 2. measurement noise and quantisation of the controller's currents, voltages and speed
  noise-1: &noise
    controller.noise_current: 0.1
    controller.noise_voltage: 1.0
    controller.noise_speed: 0.01
    controller.quantum_current: 0.05
    controller.quantum_speed: 0.001
    controller.noise_seed: 1
  noise-2: {<<: *noise, controller.noise_seed: 2}
  noise-3: {<<: *noise, controller.noise_seed: 3}

  # 3. the estimator's model off the plant: normal force, inertias, rotor resistance, inductance
  F_N+10: {controller.model_F_N: 5500.0}
  F_N-10: {controller.model_F_N: 4500.0}
  inertia+10: &inertia_up {controller.model_J_motor: 0.0165, controller.model_J_wheel: 0.9845,
                           controller.model_J_roller: 0.9845}
  inertia-10: {controller.model_J_motor: 0.0135, controller.model_J_wheel: 0.8055,
               controller.model_J_roller: 0.8055}
  R_r+20: {controller.model_R_r: 2.64}
  R_r-20: {controller.model_R_r: 1.76}
  L_m-10: {controller.model_L_m: 0.3249}

  # 4. the co-simulation: Jacobi, the five other Gauss-Seidel orders, the controller in a process of its own
  jacobi: {algorithm: jacobi}
  order-controller-rig-motor: {order: [controller, rig, motor]}
  order-motor-controller-rig: {order: [motor, controller, rig]}
  order-motor-rig-controller: {order: [motor, rig, controller]}
  order-rig-controller-motor: {order: [rig, controller, motor]}
  order-rig-motor-controller: {order: [rig, motor, controller]}
  own-process: {fmus.controller.process: own}

  # 5. rates: the controller's step and sample time with the plant at 1e-4 s; the plant faster
  controller-50us: {fmus.controller.step: 5.0e-5, controller.sample_time: 5.0e-5}
  controller-500us: {fmus.controller.step: 5.0e-4, controller.sample_time: 5.0e-4}
  controller-1ms: {fmus.controller.step: 1.0e-3, controller.sample_time: 1.0e-3}
  plant-50us: {fmus.motor.step: 5.0e-5, fmus.rig.step: 5.0e-5}

  # 6. friction: the low phase lower and higher, the drop during an acceleration, a recovery
  low-mu0-0.03: {"inputs.rig.mu0.steps[2][1]": 0.03, "inputs.rig.B.steps[2][1]": 0.1}
  low-mu0-0.10: {"inputs.rig.mu0.steps[2][1]": 0.10}
  low-mu0-0.15: {"inputs.rig.mu0.steps[2][1]": 0.15}
  late-drop: {"inputs.rig.mu0.steps[2][0]": 2.502, "inputs.rig.B.steps[2][0]": 2.502}
  recovery:
    inputs.rig.mu0: {steps: [[0.0, 0.55], [1.2, 0.06], [2.2, 0.55]]}
    inputs.rig.B: {steps: [[0.0, 0.6], [1.2, 0.2], [2.2, 0.6]]}

  # 7. three times the speed: every speed command and the start speed
  speed-x3:
    inputs.controller.omega_ref:
      steps: [[0.0, 18.84955592153876], [0.5, 28.274333882308138], [1.0, 18.84955592153876],
              [1.5, 28.274333882308138], [2.0, 18.84955592153876], [2.5, 28.274333882308138],
              [3.0, 18.84955592153876]]
    rig.omega_motor_start: 18.84955592153876

  # 8. combined: noise, Jacobi and every inertia 10 % high
  combined: {<<: [*noise, *inertia_up], algorithm: jacobi}

output:
  folder: ../results/robustness
figure: {x: case_name, y: peak_creepage, group: controller.readhesion_enabled, file: peak-creepage.png}

# The criteria (docs/robustness.md), each case's run with control against its run without.
# Values and limits in the criterion's unit: creepage, speed error, estimate error and torque
# ratio as a share (0.06 = 6 %), times in s, t90 ratios as ratios.
scorecard:
  control: controller.readhesion_enabled
  oracle: {lag: 1}   # every case also run by the oracle: (a)'s limit is at least 1.1 x its peak there
  criteria:
    low_adhesion_peak_creepage: {limit: 0.06, mu0_max: 0.15, oracle_margin: 1.1}   # (a)
    t90_ratio_to_no_control: {limit: 1.25}                              # (b)
    t90_ratio_to_bound: {limit: 1.3, adhesion_limited: 0.8}             # (b)
    speed_hold_error: {limit: 0.01}                                     # (c)
    friction_estimate_error: {limit: 0.15, slip_threshold: 0.01}        # (d)
    friction_estimate_below_half: {limit: 0.02}                         # (d)
    ample_adhesion_torque_ratio: {limit: 0.95, mu0_min: 0.5}            # (e)
  cases:
    nominal: {low_adhesion_peak_creepage: {limit: 0.055, oracle_margin: 0}}   # the paper's figure
    noise-1: &noisy {friction_estimate_error: {limit: 0.25}}
    noise-2: *noisy
    noise-3: *noisy
    combined: *noisy
