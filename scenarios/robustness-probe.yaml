name: robustness-probe
description: >
  Cases outside the robustness campaign's matrix (other noise seeds, combined model errors, another
  rate), with the campaign's criteria: the controller tried on what it was not tuned for (docs/robustness.md).
scenario: paper-with-controller.yaml
grid:
  controller.readhesion_enabled: [false, true]
cases:
  noise-seed-7: &noise
    controller.noise_current: 0.1
    controller.noise_voltage: 1.0
    controller.noise_speed: 0.01
    controller.quantum_current: 0.05
    controller.quantum_speed: 0.001
    controller.noise_seed: 7
  noise-seed-11: {<<: *noise, controller.noise_seed: 11}
  F_N+5-inertia-5: {controller.model_F_N: 5250.0, controller.model_J_motor: 0.01425,
                    controller.model_J_wheel: 0.85025, controller.model_J_roller: 0.85025}
  R_r+10-L_m+3: {controller.model_R_r: 2.42, controller.model_L_m: 0.3600}
  controller-200us: {fmus.controller.step: 2.0e-4, controller.sample_time: 2.0e-4}
  low-mu0-0.08: {"inputs.rig.mu0.steps[2][1]": 0.08}
  noise-controller-1ms: {<<: *noise, controller.noise_seed: 5, fmus.controller.step: 1.0e-3,
                         controller.sample_time: 1.0e-3}
output:
  folder: ../results/robustness-probe
scorecard:
  control: controller.readhesion_enabled
  criteria:
    low_adhesion_peak_creepage: {limit: 0.06, mu0_max: 0.15}
    t90_ratio_to_no_control: {limit: 1.25}
    t90_ratio_to_bound: {limit: 1.3, adhesion_limited: 0.8}
    speed_hold_error: {limit: 0.01}
    friction_estimate_error: {limit: 0.15, slip_threshold: 0.01}
    friction_estimate_below_half: {limit: 0.02}
    ample_adhesion_torque_ratio: {limit: 0.95, mu0_min: 0.5}
  cases:
    noise-seed-7: &noisy {friction_estimate_error: {limit: 0.25}}
    noise-seed-11: *noisy
    noise-controller-1ms: *noisy
