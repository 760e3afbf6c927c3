name: sweep-mu0
description: >
  The speed step (speed-step.yaml) across friction from very low to dry rail, with and without
  re-adhesion control: peak creepage, roller t90, used adhesion and estimation errors against mu0.
  Today control changes none of them: the creepage peaks 1.1 ms after the speed step, before the
  controller's slip detection fires (2.3 ms), so both series coincide (docs/sweeps.md says why).
scenario: speed-step.yaml
grid:
  rig.mu0: [0.03, 0.06, 0.1, 0.2, 0.3, 0.55]
  controller.readhesion_enabled: [false, true]
output:
  folder: ../results/sweep-mu0
figure:
  x: rig.mu0
  y: peak_creepage
  group: controller.readhesion_enabled
  file: peak-creepage-vs-mu0.png
