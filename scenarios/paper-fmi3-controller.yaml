name: paper-fmi3-controller
description: >
  The paper scenario (paper-with-controller.yaml: Zhao & Liang, section 4.2, eq. 3-10, 3-11, Table 1)
  with the FMI 3.0 native controller (cosim build --native --fmi3) beside the FMI 2.0 native motor and
  rig (cosim build --native): one master runs both FMI versions. The same C model behind either
  interface, so the result is paper-with-controller.yaml's with --native, to the byte
  (tests/master/test_fmi3_master.py). The compiled loop calls FMI 2.0 only: this run takes the Python loop.
start_time: 0.0
stop_time: 3.5
algorithm: gauss-seidel
order: [controller, motor, rig]
fmus:
  controller:
    path: ../fmus/native-fmi3/ReadhesionController.fmu
    build: ReadhesionController
    step: 1.0e-4
    parameters: {readhesion_enabled: true}
  motor:
    path: ../fmus/native/TractionMotor.fmu
    build: TractionMotor
    step: 1.0e-4
    parameters: {psi_r_ref: 5.0}
  rig:
    path: ../fmus/native/RollerRig.fmu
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
  # eq. 3-10: motor speed command [rad/s]
  controller.omega_ref:
    steps: [[0.0, 6.283185307179586], [0.5, 9.42477796076938], [1.0, 6.283185307179586],
            [1.5, 9.42477796076938], [2.0, 6.283185307179586], [2.5, 9.42477796076938],
            [3.0, 6.283185307179586]]
  # eq. 3-11 and Table 1 (Polach's reading: A = 0.4, B = 0.6 / 0.2 / 0.2 s/m): dry, wet, low
  rig.mu0: {steps: [[0.0, 0.55], [1.2, 0.30], [2.2, 0.06]]}
  rig.B: {steps: [[0.0, 0.6], [1.2, 0.2], [2.2, 0.2]]}
  rig.A: 0.4
  rig.k_A: 1.0
  rig.k_S: 0.4
output:
  csv: ../results/paper-fmi3-controller.csv
  interval: 1.0e-4
  variables: ["rig.omega_*", "rig.v_*", "rig.V", "rig.creepage", "rig.creep_force", "rig.mu",
              "rig.adhesion", "rig.mu0", "motor.T_e", "motor.psi_r", "motor.i_*", "motor.u_*",
              "controller.*"]
