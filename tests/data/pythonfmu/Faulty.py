"""A pythonfmu model (built into an FMU by the tests)."""
import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Faulty(Fmi2Slave):
    description = "y = u until t_fail; then doStep fails (mode 0) or y is NaN (mode 1)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.t_fail = 1.0
        self.mode = 0.0
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("t_fail", causality=Fmi2Causality.parameter, variability="tunable"))
        self.register_variable(Real("mode", causality=Fmi2Causality.parameter, variability="tunable"))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if current_time >= self.t_fail - 1e-12:
            if self.mode == 0.0:
                return False
            self.y = math.nan
            return True
        self.y = self.u
        return True
