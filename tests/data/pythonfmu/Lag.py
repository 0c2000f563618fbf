"""A pythonfmu model (built into an FMU by the tests and benchmarks/bench_fmu.py)."""
import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Lag(Fmi2Slave):
    description = "first-order lag T y' = u - y, exact for an input held over the step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.T = 0.05
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("T", causality=Fmi2Causality.parameter, variability="tunable"))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        a = math.exp(-step_size / self.T)
        self.y = a * self.y + (1.0 - a) * self.u
        return True
