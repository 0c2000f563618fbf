description: >
  Figure 11 of the paper. Screw single drive feed speed (2.6 mm/s). The paper shows steady state after about 2 s of adjustment.
extends: ../single_drive.yaml
overrides: {command.shape: constant, command.speed: 2.6 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
