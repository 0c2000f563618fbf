description: >
  Figure 9 of the paper. Screw single drive feed speed (2.4 mm/s). The paper shows obvious vibration and a limit cycle: still below the critical creeping speed.
extends: ../single_drive.yaml
overrides: {command.shape: constant, command.speed: 2.4 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
