"""Servo drive + PMSM (DC-equivalent, i_d = 0) with its position / velocity / current cascade."""

from __future__ import annotations

import math

import numpy as np

from crawlerfeed.block import Block, Continuous, inp, out, param
from crawlerfeed.linalg_cache import expm

_tanh = math.tanh


class MotorLoop(Block):
    """Cascade-controlled PMSM in DC-equivalent form (i_d = 0); used for motor A and motor B.

    w* = K_pp (theta_ref - theta_fb) + omega_ff                   position P [rad/s]
    i* = K_vp (w* - w) + K_vi q_v,   q_v' = w* - w,  K_vi = K_vp/T_i   velocity PI [A]
         |i*| <= i_max (q_v frozen while limited: conditional-integration anti-windup)
    u  = K_cp (i* - i) + K_ci q_i,   q_i' = i* - i                 current PI [V]
         |u| <= U_dc/sqrt(3) (q_i frozen while limited)
    L i' = u - R i - K_e w                                         armature [A]
    torque = K_t i - T_c tanh(w/omega_s)      motor torque minus its smoothed Coulomb friction
    with w = omega_fb. T_c/omega_s * h / J_rotor < 2 keeps the explicit friction feedback stable
    (0.05/0.05 * 1e-4/1.74e-4 = 0.57 with the default values).

    The rotor inertia is NOT integrated here: the rotor sits on the coupling spring
    (sqrt(k_c/J_m) ~ 9.3e3 rad/s) which must not cross a block boundary at h = 1e-4 s, so
    J_rotor is a parameter of the mechanical block the torque drives (screw_beam,
    crawler_belt); theta_fb/omega_fb come back from it. Position command and feedback are
    ports: semi-closed loop (motor encoder) or full-closed loop (table scale through a gain
    1/r) is a wiring choice in the diagram.

    Integration: with the inputs held, the states [q_v, q_i, i] obey a linear ODE in each of
    four modes (current-reference limit on/off x voltage limit on/off). do_step uses the exact
    ZOH discretisation of the active mode (scipy expm, cached per step size): one full step if
    no limit is active at either end of the step, otherwise n_sub sub-steps with the mode
    re-chosen at the start of each sub-step. Exact (to rounding) in the linear regime at any
    h, so the 1 kHz current loop is resolved at h = 1e-4 s.
    """

    type_name = "motor_loop"
    description = "PMSM servo (DC-equivalent) with position P, velocity PI, current PI, limits"
    PARAMETERS = (
        param("K_pp", "1/s", 2.0, "position loop gain", ge=0.0),
        param("K_vp", "A*s/rad", 0.098, "velocity loop proportional gain", gt=0.0),
        param("T_i", "s", 0.01, "velocity loop integral time (0: no integral action)", ge=0.0),
        param("K_cp", "V/A", 30.1, "current loop proportional gain", gt=0.0),
        param("K_ci", "V/(A*s)", 4235.0, "current loop integral gain", ge=0.0),
        param("i_max", "A", 15.0, "current reference limit", gt=0.0),
        param("U_dc", "V", 310.0, "DC-bus voltage; |u| <= U_dc/sqrt(3)", gt=0.0),
        param("R", "ohm", 0.674, "armature resistance", gt=0.0),
        param("L", "H", 4.79e-3, "armature inductance", gt=0.0),
        param("K_t", "N*m/A", 0.636, "torque constant", gt=0.0),
        param("K_e", "V*s/rad", 0.636, "back-EMF constant", ge=0.0),
        param("T_c", "N*m", 0.05, "Coulomb friction torque of the motor", ge=0.0),
        param("omega_s", "rad/s", 0.05, "smoothing speed of the Coulomb torque (tanh)", gt=0.0),
        param("n_sub", "1", 8, "sub-steps per step while a limit is active", kind="integer", ge=1),
    )
    INPUTS = (
        inp("theta_ref", "rad", description="position command"),
        inp("theta_fb", "rad", description="position feedback"),
        inp("omega_fb", "rad/s", description="speed feedback (motor speed)"),
        inp("omega_ff", "rad/s", description="speed feedforward"),
    )
    OUTPUTS = (
        out("torque", "N*m", description="K_t i minus Coulomb friction torque", depends_on=("omega_fb",)),
        out("current", "A", description="armature current i"),
        out("voltage", "V", description="armature voltage u (limited)",
            depends_on=("theta_ref", "theta_fb", "omega_fb", "omega_ff")),
        out("omega_ref", "rad/s", description="speed reference w*",
            depends_on=("theta_ref", "theta_fb", "omega_ff")),
    )
    state_attrs = ("q_v", "q_i", "i")

    def setup(self):
        p = self.p
        self.K_pp, self.K_vp = float(p["K_pp"]), float(p["K_vp"])
        self.K_vi = self.K_vp / float(p["T_i"]) if float(p["T_i"]) > 0 else 0.0
        self.K_cp, self.K_ci = float(p["K_cp"]), float(p["K_ci"])
        self.i_max, self.U = float(p["i_max"]), float(p["U_dc"]) / math.sqrt(3.0)
        self.R_, self.L_ = float(p["R"]), float(p["L"])
        self.K_t, self.K_e = float(p["K_t"]), float(p["K_e"])
        self.T_c, self.w_s = float(p["T_c"]), float(p["omega_s"])
        self.n_sub = int(p["n_sub"])
        self._k = (self.K_pp, self.K_vp, self.K_vi, self.K_cp, self.K_ci, self.i_max, self.U,
                   self.K_t, self.T_c, self.w_s)
        self._cache = {}
        self._h = None
        self.q_v = self.q_i = self.i = 0.0

    # -- the four linear modes: x = [q_v, q_i, i], w = [e, i_lim, u_lim, omega] --------------
    def mode_matrices(self, isat: bool, usat: bool):
        Kvp, Kvi, Kcp, Kci, R, L, Ke = (self.K_vp, self.K_vi, self.K_cp, self.K_ci, self.R_,
                                        self.L_, self.K_e)
        A = np.zeros((3, 3))
        B = np.zeros((3, 4))
        # i* = (Kvp e + Kvi q_v) or i_lim
        istar_x = np.array([0.0, 0.0, 0.0]) if isat else np.array([Kvi, 0.0, 0.0])
        istar_w = np.array([0.0, 1.0, 0.0, 0.0]) if isat else np.array([Kvp, 0.0, 0.0, 0.0])
        if not isat:
            B[0, 0] = 1.0                                   # q_v' = e
        if not usat:
            A[1] = istar_x
            A[1, 2] -= 1.0                                  # q_i' = i* - i
            B[1] = istar_w
            ux = Kcp * istar_x + np.array([0.0, Kci, -Kcp])
            uw = Kcp * istar_w
        else:
            ux = np.zeros(3)
            uw = np.array([0.0, 0.0, 1.0, 0.0])
        A[2] = ux / L
        A[2, 2] -= R / L
        B[2] = uw / L
        B[2, 3] -= Ke / L
        return A, B

    def _discretise(self, h):
        d = self._cache.get(h)
        if d is None:
            d = {}
            for hh in (h, h / self.n_sub):
                for isat in (False, True):
                    for usat in (False, True):
                        A, B = self.mode_matrices(isat, usat)
                        Z = np.zeros((7, 7))
                        Z[:3, :3], Z[:3, 3:] = A, B
                        E = expm(Z * hh)   # scipy's, remembered by content (no scipy import)
                        d[(hh == h, isat, usat)] = tuple(tuple(float(v) for v in row) for row in E[:3])
            self._cache[h] = d
        self._d = d
        self._lin = sum(d[(True, False, False)], ())      # full step, linear mode, flat
        self._fast = self._k + self._lin                   # gains and _lin: one unpack per step
        self._h = h

    # -- life cycle ---------------------------------------------------------------------------
    def initialize(self, t0):
        self.q_v = self.q_i = self.i = 0.0
        self._h = None
        self.compute_outputs(t0)

    def _limits(self, e, q_v, q_i, i):
        """(isat, i_lim, usat, u_lim) for the state and held error e."""
        ist = self.K_vp * e + self.K_vi * q_v
        isat = abs(ist) > self.i_max
        if isat:
            ist = math.copysign(self.i_max, ist)
        u = self.K_cp * (ist - i) + self.K_ci * q_i
        usat = abs(u) > self.U
        if usat:
            u = math.copysign(self.U, u)
        return isat, ist, usat, u

    @staticmethod
    def _apply(P, x0, x1, x2, w0, w1, w2, w3):
        r0, r1, r2 = P
        return (r0[0] * x0 + r0[1] * x1 + r0[2] * x2 + r0[3] * w0 + r0[4] * w1 + r0[5] * w2 + r0[6] * w3,
                r1[0] * x0 + r1[1] * x1 + r1[2] * x2 + r1[3] * w0 + r1[4] * w1 + r1[5] * w2 + r1[6] * w3,
                r2[0] * x0 + r2[1] * x1 + r2[2] * x2 + r2[3] * w0 + r2[4] * w1 + r2[5] * w2 + r2[6] * w3)

    def compute_outputs(self, t):
        u = self.u
        w_ref = self.K_pp * (u[0] - u[1]) + u[3]
        w = u[2]
        isat, ist, usat, volt = self._limits(w_ref - w, self.q_v, self.q_i, self.i)
        y = self.y
        y[0] = self.K_t * self.i - self.T_c * math.tanh(w / self.w_s)
        y[1] = self.i
        y[2] = volt
        y[3] = w_ref

    def do_step(self, t, h):
        if h != self._h:
            self._discretise(h)
        # fast path, the linear regime: _limits and _apply written out (same arithmetic), the
        # gains and the full-step matrix of the linear mode unpacked from one flat tuple
        (K_pp, K_vp, K_vi, K_cp, K_ci, i_max, U, K_t, T_c, w_s,
         a0, a1, a2, a3, a4, a5, a6, b0, b1, b2, b3, b4, b5, b6,
         c0, c1, c2, c3, c4, c5, c6) = self._fast
        th_ref, th_fb, w, w_ff = self.u
        w_ref = K_pp * (th_ref - th_fb) + w_ff
        e = w_ref - w
        q_v, q_i, i = self.q_v, self.q_i, self.i
        ist = K_vp * e + K_vi * q_v
        volt = K_cp * (ist - i) + K_ci * q_i
        if -i_max <= ist <= i_max and -U <= volt <= U:
            x0 = a0 * q_v + a1 * q_i + a2 * i + a3 * e + a4 * ist + a5 * volt + a6 * w
            x1 = b0 * q_v + b1 * q_i + b2 * i + b3 * e + b4 * ist + b5 * volt + b6 * w
            x2 = c0 * q_v + c1 * q_i + c2 * i + c3 * e + c4 * ist + c5 * volt + c6 * w
            ist1 = K_vp * e + K_vi * x0
            volt1 = K_cp * (ist1 - x2) + K_ci * x1
            if -i_max <= ist1 <= i_max and -U <= volt1 <= U:
                self.q_v, self.q_i, self.i = x0, x1, x2
                y = self.y
                y[0] = K_t * x2 - T_c * _tanh(w / w_s)
                y[1] = x2
                y[2] = volt1
                y[3] = w_ref
                return
        # a limit is active at one end of the step: sub-steps, the mode chosen at each start
        d = self._d
        for _ in range(self.n_sub):
            isat, ist, usat, volt = self._limits(e, q_v, q_i, i)
            q_v, q_i, i = self._apply(d[(False, isat, usat)], q_v, q_i, i, e, ist, volt, w)
        self.q_v, self.q_i, self.i = q_v, q_i, i
        self.compute_outputs(t + h)

    def continuous(self):
        """ODE of [q_v, q_i, i] with the limits as saturations and conditional integration."""

        def f(t, x, u):
            w = u[2]
            e = self.K_pp * (u[0] - u[1]) + u[3] - w
            isat, ist, usat, volt = self._limits(e, x[0], x[1], x[2])
            return np.array([0.0 if isat else e,
                             0.0 if usat else ist - x[2],
                             (volt - self.R_ * x[2] - self.K_e * w) / self.L_])

        def g(t, x, u):
            w = u[2]
            w_ref = self.K_pp * (u[0] - u[1]) + u[3]
            isat, ist, usat, volt = self._limits(w_ref - w, x[0], x[1], x[2])
            return [self.K_t * x[2] - self.T_c * math.tanh(w / self.w_s), x[2], volt, w_ref]

        de = np.array([self.K_pp, -self.K_pp, -1.0, 1.0])      # e = K_pp (theta_ref - theta_fb) + omega_ff - w
        dw = np.array([0.0, 0.0, 1.0, 0.0])

        def jac(t, x, u):
            """The active mode's matrices (mode_matrices) chained to the ports; the limits'
            values are constants of the mode."""
            w = u[2]
            e = self.K_pp * (u[0] - u[1]) + u[3] - w
            isat, _, usat, _ = self._limits(e, x[0], x[1], x[2])
            A, B = self.mode_matrices(isat, usat)
            Fu = np.outer(B[:, 0], de) + np.outer(B[:, 3], dw)
            ist_x = np.zeros(3) if isat else np.array([self.K_vi, 0.0, 0.0])
            ist_u = np.zeros(4) if isat else self.K_vp * de
            volt_x = np.zeros(3) if usat else self.K_cp * ist_x + np.array([0.0, self.K_ci, -self.K_cp])
            volt_u = np.zeros(4) if usat else self.K_cp * ist_u
            sech2 = 1.0 - math.tanh(w / self.w_s) ** 2
            Gx = np.array([[0.0, 0.0, self.K_t], [0.0, 0.0, 1.0], volt_x, [0.0, 0.0, 0.0]])
            Gu = np.array([-self.T_c / self.w_s * sech2 * dw, np.zeros(4), volt_u,
                           [self.K_pp, -self.K_pp, 0.0, 1.0]])
            return A, Fu, Gx, Gu

        return Continuous(np.zeros(3), f, g, jac, ("q_v", "q_i", "i"))

    def steady_state(self, speed: float, u) -> np.ndarray:
        """The unloaded loop, [q_v, q_i, i] = 0: in its unsaturated mode the Jacobian does not
        depend on these states (the load torque, unknown to this block, would only shift them)."""
        return np.zeros(3)
