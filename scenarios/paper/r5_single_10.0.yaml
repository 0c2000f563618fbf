description: >
  Not a figure of the paper: an extra constant feed at 10.0 mm/s (single drive) so that the
  report can judge R5 (single and dual drive tend to coincide with rising speed) and R4 above
  the paper's overshoot limits.
extends: ../single_drive.yaml
overrides: {command.shape: constant, command.speed: 10.0 mm/s}
experiment: {stop: 6 s, output_interval: 1e-3 s}
