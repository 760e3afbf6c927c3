name: line-speed-study
description: >
  Sustained traction at line speed (scenarios/line-speed.yaml, docs/line-speed.md) with and without
  re-adhesion control: the key figures (adhesion utilisation in the low-adhesion patch, time and
  distance to the target speed, creepage, slip energy, torque ripple) and their figures.
runs:
  without control:
    scenario: line-speed.yaml
    set: {controller.readhesion_enabled: false}
    csv: ../results/line-speed-without-control.csv
  with control: line-speed.yaml
figures:
  - file: ../results/line-speed/train-speed.png
    title: "Train (roller surface) speed with and without re-adhesion control"
    y: rig.v_roller
    ylabel: surface speed [m/s]
  - file: ../results/line-speed/creepage.png
    title: "Creepage with and without re-adhesion control"
    y: rig.creepage
    scale: {rig.creepage: 100}
    ylabel: creepage [%]
report:
  kind: line-speed
  folder: ../results/line-speed
  without: without control
  with: with control
