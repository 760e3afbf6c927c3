# expect: has an archive entry that escapes its folder ('../evil.txt')
name: plant-step
description: 'The plant (motor, rig) under the speed loop alone, re-adhesion control
  off: a pi rad/s speed step at low adhesion (mu0 = 0.06), the case the co-simulation
  is checked against the monolithic reference with.

  '
start_time: 0.0
stop_time: 0.04
algorithm: gauss-seidel
order:
- controller
- motor
- rig
fmus:
  controller:
    path: ../fmus/ReadhesionController.fmu
    step: 0.0001
    parameters:
      readhesion_enabled: false
  motor:
    path: ../fmus/Escapes.fmu
    step: 0.0001
  rig:
    path: ../fmus/RollerRig.fmu
    step: 0.0001
    parameters:
      torque_profile: 1
connections:
- from: controller.T_e_ref
  to: motor.T_e_ref
- from: motor.T_e
  to: rig.T_e
- from: motor.T_e_mean
  to: rig.T_e_mean
- from: motor.T_e_start
  to: rig.T_e_start
- from: rig.omega_motor
  to:
  - motor.omega_motor
  - controller.omega_motor
- from: motor.i_a
  to: controller.i_a
- from: motor.i_b
  to: controller.i_b
- from: motor.i_c
  to: controller.i_c
- from: motor.u_a
  to: controller.u_a
- from: motor.u_b
  to: controller.u_b
- from: motor.u_c
  to: controller.u_c
inputs:
  controller.omega_ref:
    steps:
    - - 0.0
      - 6.283185307179586
    - - 0.005
      - 9.42477796076938
  rig.mu0: 0.06
  rig.A: 0.4
  rig.B: 0.2
  rig.k_A: 1.0
  rig.k_S: 0.4
output:
  csv: ../results/out.csv
  interval: 0.0001
  variables:
  - rig.*
  - controller.T_e_ref
