description: >
  Figure 19 of the paper. Crawler rail dual drive feed speed (3.8 mm/s). The paper shows less fluctuation than the single drive (fig 18); with rising speed the two tend to coincide.
extends: ../dual_drive.yaml
overrides: {command.shape: constant, command.speed: 3.8 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
