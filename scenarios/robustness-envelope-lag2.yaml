name: robustness-envelope-lag2
description: >
  The robustness envelope (robustness-envelope.yaml: the same 200 drawn cases, seed 2026) with the
  oracle cutting two samples after the slip begins instead of one: the best a controller that sees a
  slip one sample later than the lag-1 oracle can do, for bench/first_slip_signal.py's bound
  (docs/robustness.md, "What a controller reading the motor can reach in the envelope").
scenario: paper-with-controller.yaml
builds: native   # every FMU native: --python runs the Python builds
grid:
  controller.readhesion_enabled: [false, true]
envelope:
  samples: 200
  seed: 2026
  noisy: {friction_estimate_error: {limit: 0.25}}   # as the matrix's noise cases
output:
  folder: ../results/robustness-envelope-lag2
figure: {x: case_name, y: peak_creepage, group: controller.readhesion_enabled, file: peak-creepage.png}
scorecard:
  control: controller.readhesion_enabled
  oracle: {lag: 2}
  criteria:
    low_adhesion_peak_creepage: {limit: 0.06, mu0_max: 0.15, oracle_margin: 1.1}   # (a)
    t90_ratio_to_no_control: {limit: 1.25}                              # (b)
    t90_ratio_to_bound: {limit: 1.3, adhesion_limited: 0.8}             # (b)
    speed_hold_error: {limit: 0.01}                                     # (c)
    friction_estimate_error: {limit: 0.15, slip_threshold: 0.01}        # (d)
    friction_estimate_below_half: {limit: 0.02}                         # (d)
    ample_adhesion_torque_ratio: {limit: 0.95, mu0_min: 0.5}            # (e)
