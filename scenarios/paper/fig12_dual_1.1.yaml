description: >
  Figure 12 of the paper. Crawler rail dual drive feed speed (1.1 mm/s). The paper shows oscillation and a limit cycle: below the critical creeping speed of the dual drive.
extends: ../dual_drive.yaml
overrides: {command.shape: constant, command.speed: 1.1 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
