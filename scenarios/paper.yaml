name: paper
description: >
  The main job: the paper scenario (Zhao & Liang, eq. 3-10, 3-11, Table 1) without
  re-adhesion control, with the paper's published controller and with the robust one
  (the controller FMU's default), and the paper's comparison figures (Fig. 10 to 14).
runs:
  without controller: paper-without-controller.yaml
  paper's method: paper-method.yaml
  with controller: paper-with-controller.yaml
figures:
  - file: ../results/paper/fig10-wheel-speed.png
    title: "Fig. 10: wheel speed with and without re-adhesion control"
    y: rig.omega_wheel
    ylabel: wheel speed [rad/s]
    zooms: &slips [[1.5, 1.508], [2.5, 2.508], [3.0, 3.008]]  # speed steps where the wheel slips: wet rail, mu0 = 0.06 up and down
  - file: ../results/paper/fig11-roller-speed.png
    title: "Fig. 11: roller speed with and without re-adhesion control"
    y: rig.omega_roller
    ylabel: roller speed [rad/s]
    zooms: *slips
  - file: ../results/paper/fig12-creepage.png
    title: "Fig. 12: creepage with and without re-adhesion control"
    y: rig.creepage
    scale: {rig.creepage: 100}
    ylabel: creepage [%]
    zooms: *slips
  - file: ../results/paper/fig13-creep-force.png
    title: "Fig. 13: creep force with and without re-adhesion control"
    y: rig.creep_force
    ylabel: creep force per wheel [N]
    zooms: *slips
  - file: ../results/paper/fig14-creepage-force.png
    title: "Fig. 14: creepage - creep force with and without re-adhesion control"
    x: rig.creepage
    y: rig.creep_force
    scale: {rig.creepage: 100}
    xlabel: creepage [%]
    ylabel: creep force per wheel [N]
    zooms: *slips
report:
  kind: paper
  folder: ../results/paper
  without: without controller
  with: with controller
  published: paper's method
