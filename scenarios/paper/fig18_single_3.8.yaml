description: >
  Figure 18 of the paper. Screw single drive feed speed (3.8 mm/s). The paper shows no overshoot from this speed on, and more fluctuation than the dual drive at the same speed (fig 19).
extends: ../single_drive.yaml
overrides: {command.shape: constant, command.speed: 3.8 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
