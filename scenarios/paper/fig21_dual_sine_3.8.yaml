description: >
  Figure 21 of the paper. Dual drive sinusoidal feed, amplitude 3.8 mm/s. The paper shows less fluctuation than the single drive (fig 23); both fluctuate where the velocity crosses zero, the dual drive clearly less.
  The paper does not state the period; 4 s is used here (two periods in the run, so that the
  run shows four zero crossings; the metric uses the second period).
extends: ../dual_drive.yaml
overrides: {command.shape: sine, command.speed: 3.8 mm/s, command.period: 4 s}
experiment: {stop: 8 s, output_interval: 1e-3 s}
