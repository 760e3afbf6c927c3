name: robustness-line-speed
description: >
  The robustness campaign's line-speed cases (docs/robustness.md, docs/line-speed.md): sustained
  traction at line speed (line-speed.yaml: field weakening, the rig as a train, a low-adhesion
  patch, measurement noise on, the speed reference) under other noise, the estimator's model off the plant, Jacobi
  coupling, another order and another rate, each case with and without re-adhesion control,
  scored on the adhesion used in the patch, the time to the target speed and the creepage.
scenario: line-speed.yaml
grid:
  controller.readhesion_enabled: [false, true]
cases:
  # 1. the scenario as it is (its noise: current 0.1 A, voltage 1 V, speed 0.01 rad/s, seed 1;
  #    the speed reference on), and without the speed reference: the motor's behaviour only
  nominal: {}
  motor-only: {controller.speed_reference: false}

  # 2. measurement noise: other seeds, and three times as much
  noise-seed-2: {controller.noise_seed: 2}
  noise-seed-3: {controller.noise_seed: 3}
  noise-x3: &noise_x3
    controller.noise_current: 0.3
    controller.noise_voltage: 3.0
    controller.noise_speed: 0.03

  # 3. the estimator's model off the plant: the train's mass (its inertia at the roller), the
  #    normal force, the rotor resistance (it follows the rotor's temperature), the magnetising inductance
  train-mass+10: &train_heavy {controller.model_J_roller: 45.851}
  train-mass-10: {controller.model_J_roller: 37.515}
  train-mass+25: {controller.model_J_roller: 52.104}  # an empty train's model on a crush-loaded one, roughly
  F_N+10: {controller.model_F_N: 5500.0}
  F_N-10: {controller.model_F_N: 4500.0}
  R_r+20: {controller.model_R_r: 2.64}
  R_r-20: {controller.model_R_r: 1.76}
  L_m-10: {controller.model_L_m: 0.3249}

  # 4. the co-simulation: Jacobi, another order, the controller at another rate
  jacobi: {algorithm: jacobi}
  order-motor-controller-rig: {order: [motor, controller, rig]}
  controller-500us: {fmus.controller.step: 5.0e-4, controller.sample_time: 5.0e-4}

  # 5. combined: three times the noise, Jacobi and the train 10 % heavier than the model
  combined: {<<: [*noise_x3, *train_heavy], algorithm: jacobi}

output:
  folder: ../results/robustness-line-speed
figure: {x: case_name, y: peak_creepage, group: controller.readhesion_enabled, file: peak-creepage.png}

# The criteria (docs/line-speed.md): the run with control, for (g) against the same case
# without control. Utilisation and creepage as a share (0.9 = 90 %), the time ratio as a ratio.
scorecard:
  control: controller.readhesion_enabled
  criteria:
    patch_adhesion_utilisation: {limit: 0.90}                           # (f)
    time_to_target_ratio_to_no_control: {limit: 0.99}                  # (g) sooner
    patch_creepage_over_optimum: {limit: 0.01}                          # (h) within the optimum + 1 point
