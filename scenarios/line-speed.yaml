name: line-speed
description: >
  Sustained traction at line speed (docs/line-speed.md): the rig as a train (the roller
  loaded with the vehicle mass one wheelset carries and its Davis running resistance), the
  drive in field weakening on a 1.5 kV DC link, full tractive effort from 5 m/s to the
  20 m/s target surface speed, through a low-adhesion patch (mu0 0.55 to 0.08 for 2 s and
  back) and a drop to wet rail (mu0 0.30) while in field weakening, measurement noise on.
  Re-adhesion control on (the robust method); line-speed-study.yaml runs it with and without.
start_time: 0.0
stop_time: 20.0
algorithm: gauss-seidel
order: [controller, motor, rig]
fmus:
  controller:
    path: ../fmus/ReadhesionController.fmu
    build: ReadhesionController
    step: 1.0e-4
    parameters:
      readhesion_enabled: true
      # the vehicle speed as a drive at line speed has it (a trailer axle, radar; here the roller's
      # encoder): the robust EKF's second measurement, so that the train's mass and the torque
      # estimate's scale need not be known exactly (docs/line-speed.md)
      speed_reference: true
      # the drive's torque command limit: full tractive effort is the speed loop at this limit
      T_max: 400.0
      # the estimator's model of the train: the vehicle as inertia at the roller,
      # J_roller + vehicle_mass R_roller^2 = 0.895 + 1019.7 x 0.2^2 (docs/line-speed.md)
      model_J_roller: 41.683
      # a speed loop for a train, not for the bare rig: 2 Hz (the default 300 Hz on the
      # train's inertia would turn 0.01 rad/s of speed noise into 24 N.m of torque)
      speed_bandwidth: 12.566370614359172
      # the creepage feedback's time constant, 30 samples (3 ms): its gain rho J |omega| / (n h)
      # grows with speed, and at 20 m/s the default 2 samples turn the creepage estimate's
      # noise into 8 N.m of torque ripple in the patch (docs/line-speed.md)
      response_samples: 30
      # measurement noise and quantisation (the robustness campaign's noise-1)
      noise_current: 0.1
      noise_voltage: 1.0
      noise_speed: 0.01
      quantum_current: 0.05
      quantum_speed: 0.001
      noise_seed: 1
  motor:
    path: ../fmus/TractionMotor.fmu
    build: TractionMotor
    step: 1.0e-4
    parameters:
      psi_r_ref: 5.0
      field_weakening: true
      # the inverter on a 1.5 kV DC link: U_dc / sqrt(3) peak phase (space-vector modulation)
      U_max: 866.0254037844386
  rig:
    path: ../fmus/RollerRig.fmu
    build: RollerRig
    step: 1.0e-4
    parameters:
      torque_profile: 1
      # 5 m/s surface speed: omega_motor = i v / R_wheel
      omega_motor_start: 150.0
      # the vehicle mass one wheelset carries, 2 F_N / g, and Davis's passenger-car
      # resistance per tonne applied to it (docs/line-speed.md)
      vehicle_mass: 1019.7162129779282
      resistance_A: 17.0
      resistance_B: 0.336
      resistance_C: 0.0170
connections:
  - {from: controller.T_e_ref, to: motor.T_e_ref}
  - {from: motor.T_e, to: rig.T_e}
  - {from: motor.T_e_mean, to: rig.T_e_mean}
  - {from: motor.T_e_start, to: rig.T_e_start}
  - {from: rig.omega_motor, to: [motor.omega_motor, controller.omega_motor]}
  - {from: rig.omega_roller, to: controller.omega_roller}
  - {from: motor.i_a, to: controller.i_a}
  - {from: motor.i_b, to: controller.i_b}
  - {from: motor.i_c, to: controller.i_c}
  - {from: motor.u_a, to: controller.u_a}
  - {from: motor.u_b, to: controller.u_b}
  - {from: motor.u_c, to: controller.u_c}
inputs:
  # the target: 20 m/s wheel surface speed, omega_motor = i v / R_wheel = 600 rad/s
  controller.omega_ref: 600.0
  # dry rail (Table 1, Polach's reading), a low-adhesion patch at 2 s for 2 s (leaves: mu0 0.08),
  # dry again, then wet rail from 4.5 s (Table 1: mu0 0.30, B 0.2); the drive is in field
  # weakening throughout (base speed 1.44 m/s)
  rig.mu0: {steps: [[0.0, 0.55], [2.0, 0.08], [4.0, 0.55], [4.5, 0.30]]}
  rig.B: {steps: [[0.0, 0.6], [2.0, 0.2], [4.0, 0.6], [4.5, 0.2]]}
  rig.A: 0.4
  rig.k_A: 1.0
  rig.k_S: 0.4
output:
  csv: ../results/line-speed.csv
  interval: 1.0e-3
  variables: ["rig.omega_*", "rig.v_*", "rig.V", "rig.creepage", "rig.creep_force", "rig.mu",
              "rig.adhesion", "rig.resistance", "rig.mu0", "rig.A", "rig.B", "rig.k_A", "rig.k_S",
              "motor.T_e", "motor.T_e_max", "motor.psi_r", "motor.psi_r_cmd", "controller.*"]
