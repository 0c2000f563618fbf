description: >
  Figure 8 of the paper. Screw single drive feed speed (2.3 mm/s). The paper shows obvious vibration and a limit cycle: below the critical creeping speed.
extends: ../single_drive.yaml
overrides: {command.shape: constant, command.speed: 2.3 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
