description: >
  Figure 22 of the paper. Single drive sinusoidal feed, amplitude 2.5 mm/s. The paper shows more fluctuation than the dual drive (fig 20), most visibly where the velocity crosses zero.
  The paper does not state the period; 4 s is used here (two periods in the run, so that the
  run shows four zero crossings; the metric uses the second period).
extends: ../single_drive.yaml
overrides: {command.shape: sine, command.speed: 2.5 mm/s, command.period: 4 s}
experiment: {stop: 8 s, output_interval: 1e-3 s}
