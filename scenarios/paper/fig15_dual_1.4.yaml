description: >
  Figure 15 of the paper. Crawler rail dual drive feed speed (1.4 mm/s). The paper shows steady state after adjustment.
extends: ../dual_drive.yaml
overrides: {command.shape: constant, command.speed: 1.4 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
