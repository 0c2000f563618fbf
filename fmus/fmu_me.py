"""Model exchange: an FMU's ODE integrated between communication points, with its events.

In Continuous-Time Mode the FMU gives dx/dt = f(t, x) for the inputs held; this module
integrates it with an explicit one-step method and handles the three kinds of event of FMI
2.0 §3.1 / FMI 3.0 §3.1 in Event Mode, with event iteration (newDiscreteStates /
updateDiscreteStates until no new discrete states are needed):

- **state events**: an event indicator z_i changes domain (z > 0 to z <= 0 or back) over a
  step; the time is located by bisection on the step size θ·dt (each trial one method step
  from the step's start) down to 1e-12 (1 + |t|) s, and the event is taken on the new side;
- **time events**: the next event time the FMU announces is hit exactly (the step is cut);
- **step events**: completedIntegratorStep asks for Event Mode after an accepted step.

A terminate request (from event iteration or completedIntegratorStep) ends the integration
at that time: ``advance`` returns it, and the block ends the run there.

Methods (``me_method``): ``cvode`` (the default), SUNDIALS CVode's BDF (fmu_cvode: stiff,
error control |e_i| <= tol (|x_i| + nominal_i)), its zero-crossing search locating state
events, restarted after every event and whenever the held inputs change, no internal step
longer than ``me_max_step`` (default: a fiftieth of the run, fmpy's bound); ``rk4``, classical
fourth order with ``me_substeps`` equal steps per communication step, whose local error is
estimated by step doubling on the first sub-step of every communication step (Richardson:
(x_h - x_h/2·2) / 15) and warned about once when it exceeds the tolerance; ``dopri5``,
Dormand–Prince 5(4) with error control on |err_i| <= tol (|x_i| + nominal_i), its step kept
across calls.

The tolerance (``me_tolerance``) defaults to the FMU's DefaultExperiment tolerance, capped
at DEFAULT_TOLERANCE: the FMU's own value is often a loose one for interactive tools (Roberts
says 1e-4), and a diagram's ME node should not be the least accurate part of the run.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from .fmu_errors import FMUStepError

METHODS = ("cvode", "rk4", "dopri5")
MAX_EVENT_ITERATIONS = 1000
DEFAULT_TOLERANCE = 1e-10


class IntegrationWarning(UserWarning):
    """A fixed-step model-exchange integration whose error estimate exceeds the tolerance."""


@dataclass(frozen=True)
class MEOptions:
    """Integration options of a model-exchange node (the node keys me_method, me_substeps,
    me_tolerance, me_max_step)."""

    method: str = "cvode"
    substeps: int = 10
    tolerance: float = DEFAULT_TOLERANCE
    max_step: float | None = None  # CVode's longest internal step (s); None: a fiftieth of the run


# Dormand–Prince 5(4) tableau
_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_A = ((), (1 / 5,), (3 / 40, 9 / 40), (44 / 45, -56 / 15, 32 / 9),
      (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
      (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
      (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84))
_B5 = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0)
_E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)  # b5 - b4


class ModelExchange:
    """The continuous-time part of an FMU instance (``inst``: an fmu_api.Fmi2/Fmi3)."""

    def __init__(self, inst, nx: int, nz: int, options: MEOptions, who: str, noset: bool = True,
                 span: float | None = None):
        self.inst, self.nx, self.nz, self.opt, self.who = inst, nx, nz, options, who
        # CVode's step bound: me_max_step, else a fiftieth of the run's span (s) when known
        self.max_step = options.max_step or (span / 50.0 if span else float("inf"))
        self.noset = noset  # noSetFMUStatePriorToCurrentPoint: no rollback to before this point
        self._xa = (inst.TYPES["Float64" if inst.major == 3 else "Real"] * max(nx, 1))()
        self._dxa = type(self._xa)()
        self._za = (type(self._xa)._type_ * max(nz, 1))()
        self.x: list[float] = []
        self.flags: list[bool] = []
        self.next_time: float | None = None
        self.nominal = [1.0] * nx
        self._h = None  # dopri5's current step
        self._cvode = None  # fmu_cvode.CVodeStepper, made at the first step
        self._restart = True  # CVode: a discontinuity since its last step (event, new inputs, restore)
        self._warned = False
        self.events = 0

    # -- event mode ------------------------------------------------------------------------
    def start(self, t0: float) -> float | None:
        """After exitInitializationMode (the FMU is in Event Mode): iterate, enter
        Continuous-Time Mode; a terminate request at t0 is returned."""
        return self._settle(t0)

    def in_event_mode(self, t: float, action) -> float | None:
        """Enter Event Mode at t, run action() (e.g. setting discrete inputs), iterate, leave."""
        self._restart = True
        self.inst.enter_event_mode()
        action()
        return self._settle(t)

    def _settle(self, t: float) -> float | None:
        inst = self.inst
        for _ in range(MAX_EVENT_ITERATIONS):
            info = inst.update_discrete_states()
            if info.terminate:
                return t
            if not info.again:
                break
        else:
            raise FMUStepError(f"{self.who}: event iteration at t = {t:.9g} s did not converge in "
                               f"{MAX_EVENT_ITERATIONS} iterations")
        inst.enter_continuous_time_mode()
        self.next_time = info.next_time
        if self.nx:
            inst.get_continuous_states(self._xa, self.nx)
            self.x = self._xa[:self.nx]
            if self.opt.method != "cvode":
                inst.get_nominals(self._xa, self.nx)
                self.nominal = [abs(v) or 1.0 for v in self._xa[:self.nx]]
        self.flags = self._domains()
        return None

    def _domains(self) -> list[bool]:
        if not self.nz:
            return []
        self.inst.get_event_indicators(self._za, self.nz)
        return [z > 0.0 for z in self._za[:self.nz]]

    # -- continuous-time mode ----------------------------------------------------------------
    def _f(self, t: float, x: list[float]) -> list[float]:
        inst, n = self.inst, self.nx
        inst.set_time(t)
        if n:
            self._xa[:n] = x
            inst.set_continuous_states(self._xa, n)
            inst.get_derivatives(self._dxa, n)
            return self._dxa[:n]
        return []

    def _put(self, t: float, x: list[float]) -> None:
        self.inst.set_time(t)
        if self.nx:
            self._xa[:self.nx] = x
            self.inst.set_continuous_states(self._xa, self.nx)

    def _rk4(self, t, x, dt):
        k1 = self._f(t, x)
        k2 = self._f(t + dt / 2, [a + dt / 2 * b for a, b in zip(x, k1)])
        k3 = self._f(t + dt / 2, [a + dt / 2 * b for a, b in zip(x, k2)])
        k4 = self._f(t + dt, [a + dt * b for a, b in zip(x, k3)])
        return [a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)], 0.0

    def _dopri(self, t, x, dt):
        ks = [self._f(t, x)]
        for i in range(1, 6):
            ks.append(self._f(t + _C[i] * dt, [xj + dt * sum(a * k[j] for a, k in zip(_A[i], ks))
                                               for j, xj in enumerate(x)]))
        x5 = [xj + dt * sum(b * k[j] for b, k in zip(_B5, ks)) for j, xj in enumerate(x)]
        ks.append(self._f(t + dt, x5))
        tol = self.opt.tolerance
        err = max((abs(dt * sum(e * k[j] for e, k in zip(_E, ks))) / (tol * (max(abs(x[j]), abs(x5[j])) + nom))
                   for j, nom in enumerate(self.nominal)), default=0.0)
        return x5, err

    def _trial(self, t, x, dt):
        return (self._rk4 if self.opt.method == "rk4" else self._dopri)(t, x, dt)

    def inputs_changed(self) -> None:
        """The held inputs changed: the right-hand side jumps, CVode starts afresh."""
        self._restart = True

    def advance(self, t: float, t_end: float, h: float) -> float | None:
        """Integrate from t to t_end (one communication step of size h); return the time of
        a terminate request, or None when t_end is reached."""
        if self.opt.method == "cvode":
            return self._advance_cvode(t, t_end)
        eps = 1e-12 * (1.0 + abs(t_end))
        first = True
        while t < t_end - eps:
            dt = self._next_dt(t, t_end, h)
            if first and self.opt.method == "rk4" and not self._warned:
                self._check_rk4(t, dt)
            first = False
            target = t + dt
            if self.next_time is not None and t + eps < self.next_time <= target + eps:
                target = self.next_time  # a time event: hit it exactly
            x_new, err = self._trial(t, self.x, target - t)
            if err > 1.0:  # dopri5: reject, shrink
                self._h = (target - t) * max(0.2, 0.9 * err ** -0.2)
                continue
            if self.opt.method == "dopri5":
                self._h = (target - t) * min(5.0, 0.9 * err ** -0.2) if err > 0 else 5.0 * (target - t)
            self._put(target, x_new)
            flags = self._domains()
            state_event = flags != self.flags
            if state_event:
                target, x_new = self._locate(t, self.x, target - t)
            stop = self._accept(target, x_new, state_event)
            if stop is not None:
                return stop
            t = target
        return None

    def _advance_cvode(self, t: float, t_end: float) -> float | None:
        from .fmu_cvode import CVodeStepper

        eps = 1e-12 * (1.0 + abs(t_end))
        while t < t_end - eps:
            if self._cvode is None:
                self._cvode = CVodeStepper(self.inst, self.nx, self.nz, t, self.opt.tolerance, self.who,
                                           self.max_step)
            elif self._restart:
                self._put(t, self.x)
                self._cvode.restart(t)
            self._restart = False
            target = t_end
            if self.next_time is not None and t + eps < self.next_time <= target + eps:
                target = self.next_time  # a time event: stop there exactly
            root, t_new = self._cvode.step(t, target)
            if not root:
                t_new = target
                self.inst.set_time(t_new)
            if self.nx:
                self.inst.get_continuous_states(self._xa, self.nx)
            x_new = self._xa[:self.nx]
            stop = self._accept(t_new, x_new, root or self._domains() != self.flags)
            if stop is not None:
                return stop
            t = t_new
        return None

    def _check_rk4(self, t: float, dt: float) -> None:
        """Step doubling on one rk4 step: a warning when its local error exceeds the tolerance."""
        x = self.x
        if not x or dt <= 0:
            return
        full, _ = self._rk4(t, x, dt)
        half, _ = self._rk4(t, x, dt / 2)
        two, _ = self._rk4(t + dt / 2, half, dt / 2)
        self._put(t, x)
        tol = self.opt.tolerance
        err = max(abs(a - b) / 15.0 / (tol * (abs(a) + n)) for a, b, n in zip(two, full, self.nominal))
        if err > 1.0:
            self._warned = True
            warnings.warn(f"{self.who}: model exchange with rk4 at {dt:.3g} s per sub-step: the local error "
                          f"estimate at t = {t:.6g} s is {err:.3g} times the tolerance {tol:g}; use the default "
                          "me_method cvode, or more me_substeps", IntegrationWarning, stacklevel=2)

    def _next_dt(self, t, t_end, h):
        if self.opt.method == "rk4":
            dt = h / self.opt.substeps
        else:
            dt = self._h or h / 10
        return dt if t_end - t > dt * (1 + 1e-9) else t_end - t

    def _accept(self, t, x, state_event) -> float | None:
        self.x = x
        enter, term = self.inst.completed_integrator_step(self.noset)
        if term:
            return t
        time_event = self.next_time is not None and self.next_time <= t + 1e-12 * (1.0 + abs(t))
        if state_event or time_event or enter:
            self.events += 1
            return self.in_event_mode(t, lambda: None)
        return None

    def _locate(self, t, x, dt):
        """Bisection on θ in (0, 1]: the smallest step whose indicators left their domains."""
        lo, hi = 0.0, 1.0
        x_hi = None
        tol = 1e-12 * (1.0 + abs(t))
        while (hi - lo) * dt > tol:
            mid = 0.5 * (lo + hi)
            x_mid, _ = self._trial(t, x, mid * dt)
            self._put(t + mid * dt, x_mid)
            if self._domains() != self.flags:
                hi, x_hi = mid, x_mid
            else:
                lo = mid
        if x_hi is None:
            x_hi, _ = self._trial(t, x, dt)
        t_hi = t + hi * dt
        self._put(t_hi, x_hi)
        return t_hi, x_hi

    def state(self) -> dict:
        return {"x": list(self.x), "next_time": self.next_time, "flags": list(self.flags), "h": self._h}

    def restore(self, s: dict) -> None:
        self.x, self.next_time, self.flags, self._h = list(s["x"]), s["next_time"], list(s["flags"]), s["h"]
        self._restart = True
