description: >
  Figure 10 of the paper. Screw single drive feed speed (2.5 mm/s). The paper shows the velocity reaching steady state after about 2 s: the critical creeping speed of the single drive.
extends: ../single_drive.yaml
overrides: {command.shape: constant, command.speed: 2.5 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
