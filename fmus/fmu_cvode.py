"""SUNDIALS CVode (BDF, variable order 1-5, dense Newton) over an FMU's continuous states.

The integrator is the one fmpy ships (``fmpy.sundials.CVodeSolver``, SUNDIALS 7): a stiff
solver, so stiff FMUs (Roberts, k3 = 3e7) need neither tiny steps nor a method choice.
Error control: |e_i| <= rtol |x_i| + rtol · nominal_i (absolute tolerance rtol times the
state's nominal value, as fmpy), per internal step.

Step bound ``max_step`` (s): the longest internal step; model exchange passes a fiftieth of
the run, fmpy's bound. At a tolerance the global error is the sum of the local errors the
step sequence happens to make, so CVode runs at the same rtol with different bounds differ by
about the tolerance's own global error: Roberts at rtol 1e-10 without a bound took longer
steps in its slow phase, its y1 drifted 1.7e-9, 5e-8 of y3 = 1 - y1 - y2's scale (fmpy's run:
1.1e-8); VanDerPol bounded by the communication step differs from fmpy's run by 7e-8 of x1's
scale, each 3-5e-8 from the truth. With fmpy's bound the sequences, and the results, are the same.

``CVodeStepper(inst, nx, nz, t0, rtol, who, max_step)`` integrates the FMU's ODE from its current state;
``step(t, t_out)`` returns (root found, t reached): the state is left in the FMU at the time
reached (t_out, or the first zero crossing of an event indicator before it). After an event,
or when the held inputs changed (the right-hand side jumps), ``restart(t)`` starts a new
integration from the FMU's state (order 1, a fresh step size), as after any discontinuity.
"""

from __future__ import annotations

from .fmu_errors import FMUStepError

MAX_STEPS = 100_000  # internal steps per call: a stiff system at a tight tolerance needs thousands


class _HeldInputs:
    """The inputs stay as the block set them during a call (the solver's input hook)."""

    @staticmethod
    def apply(t, **_):
        return None


class CVodeStepper:
    """CVode over the FMU instance ``inst`` (fmu_api.Fmi2/Fmi3 in Continuous-Time Mode)."""

    def __init__(self, inst, nx: int, nz: int, t0: float, rtol: float, who: str, max_step: float = float("inf")):
        from fmpy.sundials import CVodeSolver

        self.inst, self.nx, self.nz, self.who = inst, nx, nz, who
        self._solver = CVodeSolver(nx=nx, nz=nz, get_x=inst.get_continuous_states,
                                   set_x=inst.set_continuous_states, get_dx=inst.get_derivatives,
                                   get_z=inst.get_event_indicators, get_nominals=self._nominals,
                                   set_time=inst.set_time, input=_HeldInputs(), startTime=t0,
                                   relativeTolerance=rtol, maxNumSteps=MAX_STEPS, maxStep=max_step)

    def _nominals(self, x, n: int) -> None:
        self.inst.get_nominals(x, n)
        for i in range(n):  # a zero or negative nominal would make the absolute tolerance vanish
            x[i] = abs(x[i]) or 1.0

    def step(self, t: float, t_out: float) -> tuple[bool, float]:
        try:
            root, _, t_reached = self._solver.step(t, t_out)
        except RuntimeError as exc:
            raise FMUStepError(f"{self.who}: CVode failed between t = {t:.9g} s and {t_out:.9g} s: {exc}") from None
        self.inst.set_time(t_reached)
        return bool(root), t_reached

    def restart(self, t: float) -> None:
        self._solver.reset(t)
