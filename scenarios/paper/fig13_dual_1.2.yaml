description: >
  Figure 13 of the paper. Crawler rail dual drive feed speed (1.2 mm/s). The paper shows steady state after about 2.5 s: the critical creeping speed of the dual drive.
extends: ../dual_drive.yaml
overrides: {command.shape: constant, command.speed: 1.2 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
