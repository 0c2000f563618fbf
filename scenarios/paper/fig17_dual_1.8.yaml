description: >
  Figure 17 of the paper. Crawler rail dual drive feed speed (1.8 mm/s). The paper shows no obvious overshoot ('over modulation') from this speed on.
extends: ../dual_drive.yaml
overrides: {command.shape: constant, command.speed: 1.8 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
