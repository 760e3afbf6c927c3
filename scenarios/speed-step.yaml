name: speed-step
description: >
  The closed loop of the paper (speed loop, EKF and re-adhesion controller, motor, rig) at
  constant friction, with one speed-command step (2 pi to 3 pi rad/s at 0.1 s, as eq. 3-10 steps)
  and 0.5 s simulated: short enough to sweep (scenarios/sweep-mu0.yaml). Friction rig.mu0 = 0.06
  with the low-adhesion Polach parameters of Table 1 (Polach's reading); re-adhesion control on.
start_time: 0.0
stop_time: 0.5
algorithm: gauss-seidel
order: [controller, motor, rig]
fmus:
  controller:
    path: ../fmus/ReadhesionController.fmu
    build: ReadhesionController
    step: 1.0e-4
    parameters: {readhesion_enabled: true}
  motor:
    path: ../fmus/TractionMotor.fmu
    build: TractionMotor
    step: 1.0e-4
    parameters: {psi_r_ref: 5.0}
  rig:
    path: ../fmus/RollerRig.fmu
    build: RollerRig
    step: 1.0e-4
    parameters: {torque_profile: 1, omega_motor_start: 6.283185307179586}
connections:
  - {from: controller.T_e_ref, to: motor.T_e_ref}
  - {from: motor.T_e, to: rig.T_e}
  - {from: motor.T_e_mean, to: rig.T_e_mean}
  - {from: motor.T_e_start, to: rig.T_e_start}
  - {from: rig.omega_motor, to: [motor.omega_motor, controller.omega_motor]}
  - {from: motor.i_a, to: controller.i_a}
  - {from: motor.i_b, to: controller.i_b}
  - {from: motor.i_c, to: controller.i_c}
  - {from: motor.u_a, to: controller.u_a}
  - {from: motor.u_b, to: controller.u_b}
  - {from: motor.u_c, to: controller.u_c}
inputs:
  # motor speed command [rad/s]: one step of eq. 3-10
  controller.omega_ref: {steps: [[0.0, 6.283185307179586], [0.1, 9.42477796076938]]}
  rig.mu0: 0.06
  rig.A: 0.4
  rig.B: 0.2
  rig.k_A: 1.0
  rig.k_S: 0.4
output:
  csv: ../results/speed-step.csv
  interval: 1.0e-4
  variables: ["rig.omega_*", "rig.creepage", "rig.creep_force", "rig.mu", "rig.adhesion", "rig.mu0",
              "motor.T_e", "controller.*"]
