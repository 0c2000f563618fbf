description: >
  Figure 16 of the paper. Crawler rail dual drive feed speed (2.5 mm/s). The paper shows a stable, smooth feed where the single drive is at its critical state.
extends: ../dual_drive.yaml
overrides: {command.shape: constant, command.speed: 2.5 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
