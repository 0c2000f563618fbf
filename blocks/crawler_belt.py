"""Crawler guide rail chain: motor-B rotor + wheel, belt transmission, rail on its friction support."""

from __future__ import annotations

import math

import numpy as np

from crawlerfeed.block import Block, BlockError, Continuous, inp, out, param
from crawlerfeed.linalg_cache import expm

from .dahl import DAHL_ALPHA, DahlLaw
from .elastoplastic import EP_ZBA, ElastoPlasticLaw, check_zba
from .gms import GMS_PARAMETERS, GMSLaw
from .lugre import (LUGRE_PARAMETERS, LUGRE_VD, lugre_force, lugre_partials, lugre_sigma1, lugre_steady_z, lugre_values,
                    lugre_zdot)
from .stribeck import STRIBECK_DV, StribeckLaw

# the support models other than LuGre (whose step is written out inline below)
SUPPORT_LAWS = {"dahl": DahlLaw, "elastoplastic": ElastoPlasticLaw, "gms": GMSLaw, "stribeck": StribeckLaw}
SUPPORT_MODELS = ("lugre",) + tuple(SUPPORT_LAWS)

_exp = math.exp


class CrawlerBelt(Block):
    """Motor B drives the crawler rail through the wheel and the belt.

    J = J_rotor + J_wheel (rotor and wheel one rigid body: paper assumption (3); the rotor
    inertia lives here, not in motor_loop, so the belt spring stays inside one block)
    F_cr = k_cr (r_B th - x_r) + c_cr (r_B w - v_r)                  belt force [N]
    J w'     = torque - r_B F_cr                                       [rad/s^2]
    m_r v_r' = F_cr + F_table - F_support(v_r)                         [m/s^2]
    F_support: the friction model of the rail's rolling support, chosen by support_friction:
      lugre (default; bristle z, lugre.py formulas):
      z' = v_r - sigma0 |v_r| z/g(v_r),  F_support = sigma0 z + sigma1(v_r) z' + sigma2 v_r;
      dahl, elastoplastic, gms, stribeck: the laws of those blocks (their modules), with the
      same parameter names (alpha, z_ba, n_elements, attraction, dv used by their model only).
    F_table is the table-rail friction force acting on the rail (input).

    The support is a parameter, not a node of its own: it acts on the rail mass, whose belt
    mode (k_cr ~ 1e8 N/m on 30 kg, ~290 Hz, beside a bristle of 1e7 N/m with sigma1 3e3 N*s/m)
    is advanced exactly inside the block; a support node would see v_rail only at the
    communication points and return its force one exchange late, an explicit coupling of the
    rail's stiffest contact. Every model goes through the same sub-step below (its own exact
    or implicit step for the velocity held, its impulse over the sub-step for the force).

    Integration over a step h, in n_sub sub-steps of hs = h/n_sub (splitting):
    1. support force averaged over the sub-step with v_r held: predicted z1 = exact bristle
       step, F = sigma0 (z0 + z1)/2 + sigma1 (z1 - z0)/hs + sigma2 v_r0 (impulse-consistent even
       when sigma0 |v|/g * hs >> 1);
       (other models: their step with v_r0 and their mean force over it, law.mean_force);
    2. linear belt/rotor/rail part [th, w, x_r, v_r] advanced exactly (ZOH, expm once per hs)
       with torque, F_table and that force held: the stiff belt mode is exact at any h;
    3. bristle advanced by its exact solution with the mean velocity (v_r0 + v_r1)/2, so that in
       pre-sliding z follows the rail displacement. Unconditionally stable in z at
       sigma0 = 1e7 N/m; first-order splitting error in hs (measured against Radau in the tests).
    Initial state: at rest, positions relative. No direct feedthrough.
    """

    type_name = "crawler_belt"
    description = "Motor-B rotor + wheel, belt transmission stiffness, rail mass on LuGre support"
    PARAMETERS = (
        param("J_rotor", "kg*m^2", 1.74e-4, "rotor inertia of motor B", gt=0.0),
        param("J_wheel", "kg*m^2", None, "crawler wheel inertia (reflected to the motor shaft)", ge=0.0),
        param("r_B", "m/rad", None, "transmission ratio R_w/i (rail travel per motor radian)", gt=0.0),
        param("k_cr", "N/m", None, "belt transmission stiffness", gt=0.0),
        param("c_cr", "N*s/m", None, "belt transmission damping", ge=0.0),
        param("m_r", "kg", 30.0, "rail moving mass", gt=0.0),
    ) + LUGRE_PARAMETERS + (
        LUGRE_VD,
        param("n_sub", "1", 2, "sub-steps per step", kind="integer", ge=1),
        param("support_friction", None, "lugre", "friction model of the rail support: "
              + ", ".join(SUPPORT_MODELS), kind="string", tunable=False),
        DAHL_ALPHA, EP_ZBA) + GMS_PARAMETERS + (STRIBECK_DV,)
    INPUTS = (
        inp("torque", "N*m", description="motor torque on the rotor"),
        inp("F_table", "N", description="table-rail friction force acting on the rail"),
    )
    OUTPUTS = (
        out("theta_m", "rad", description="rotor angle (motor encoder)"),
        out("omega_m", "rad/s", description="rotor speed"),
        out("x_rail", "m", description="rail position"),
        out("v_rail", "m/s", description="rail velocity"),
        out("F_belt", "N", description="belt force F_cr"),
        out("F_support", "N", description="support friction force on the rail"),
    )
    state_attrs = ("x", "z", "F_sup", "xs")

    def setup(self):
        p = self.p
        model = p["support_friction"]
        if model not in SUPPORT_MODELS:
            raise BlockError(f"crawler_belt '{self.name}': parameter 'support_friction' must be one of "
                             f"{', '.join(SUPPORT_MODELS)}, got {model!r}")
        if model == "elastoplastic":
            check_zba(self.type_name, self.name, p)
        self.law = SUPPORT_LAWS[model](p) if model != "lugre" else None
        self.xs = self.law.start() if self.law else ()
        self.lu = lugre_values(p)
        self.vd = float(p["vd"])
        self.J = float(p["J_rotor"]) + float(p["J_wheel"])
        self.r, self.k, self.c, self.m = (float(p["r_B"]), float(p["k_cr"]), float(p["c_cr"]),
                                          float(p["m_r"]))
        self.n_sub = int(p["n_sub"])
        self._h = None
        self._cache = {}
        self.x = [0.0, 0.0, 0.0, 0.0]
        self.z = 0.0
        self.F_sup = 0.0
        self._gv = self._gg = self._gs = None        # last v_r, its g(v_r) and sigma1(v_r)

    def linear_part(self):
        """(A, B) of [th, w, x_r, v_r]' = A x + B [torque, F_ext] (F_ext = F_table - F_support)."""
        J, r, k, c, m = self.J, self.r, self.k, self.c, self.m
        A = np.array([[0, 1, 0, 0],
                      [-r * k * r / J, -r * c * r / J, r * k / J, r * c / J],
                      [0, 0, 0, 1],
                      [k * r / m, c * r / m, -k / m, -c / m]], float)
        B = np.array([[0, 0], [1 / J, 0], [0, 0], [0, 1 / m]], float)
        return A, B

    def _discretise(self, h):
        d = self._cache.get(h)
        if d is None:
            A, B = self.linear_part()
            Z = np.zeros((6, 6))
            Z[:4, :4], Z[:4, 4:] = A, B
            E = expm(Z * (h / self.n_sub))   # scipy's, remembered by content (no scipy import)
            d = tuple(tuple(float(v) for v in row) for row in E[:4])
            self._cache[h] = d
        self._P = d
        self._P24 = sum(d, ())                       # flat, for one unpack per step
        s0, s1, s2, Fc, Fs, vs = self.lu             # the step's constants, one unpack per step
        self._K = (s0, s0 * 0.5, s1, s2, Fc, Fs - Fc, vs, self.vd, h / self.n_sub, self.n_sub,
                   self.k, self.c, self.r)
        self._h = h

    def initialize(self, t0):
        self.x = [0.0, 0.0, 0.0, 0.0]
        self.z = 0.0
        self.xs = self.law.start() if self.law else ()
        self.F_sup = 0.0
        self._h = None
        self._gv = self._gg = self._gs = None
        self._outputs()

    def _outputs(self):
        th, w, xr, vr = self.x
        y = self.y
        y[0], y[1], y[2], y[3] = th, w, xr, vr
        y[4] = self.k * (self.r * th - xr) + self.c * (self.r * w - vr)
        y[5] = self.F_sup

    def do_step(self, t, h):
        # lugre_z_step, lugre_g, lugre_sigma1, lugre_zdot, lugre_force, _outputs written out with
        # the same arithmetic; g, sigma1 of v_r once per sub-step end (_gv, _gg, _gs: next step)
        if h != self._h:
            self._discretise(h)
        if self.law is not None:
            return self._law_step(h)
        s0, s0h, s1, s2, Fc, dF, vs, vd, hs, n_sub, k, c, rB = self._K
        (a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5,
         c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5) = self._P24
        T, Ft = self.u
        x, z = self.x, self.z
        th, w, xr, vr = x
        aT, bT, cT, dT = a4 * T, b4 * T, c4 * T, d4 * T   # the torque is held over the sub-steps
        if vr == self._gv:
            g, s1v = self._gg, self._gs
        else:
            r = vr / vs
            g = Fc + dF * _exp(-r * r)
            s1v = s1 if vd == 0.0 else lugre_sigma1(vr, s1, vd)
        for _ in range(n_sub):
            # z1 = lugre_z_step(z, vr, hs, s0, g), g = lugre_g(vr, ...)
            if vr == 0.0:
                z1 = z
            else:
                xa = s0 * abs(vr) * hs / g
                if xa < 1e-9:
                    z1 = z * (1.0 - xa) + vr * hs * (1.0 - 0.5 * xa)
                else:
                    ea = _exp(-xa)
                    z1 = z * ea + vr * hs * (1.0 - ea) / xa
            fe = Ft - (s0h * (z + z1) + s1v * (z1 - z) / hs + s2 * vr)
            th, w, xr, v1 = (
                a0 * th + a1 * w + a2 * xr + a3 * vr + aT + a5 * fe,
                b0 * th + b1 * w + b2 * xr + b3 * vr + bT + b5 * fe,
                c0 * th + c1 * w + c2 * xr + c3 * vr + cT + c5 * fe,
                d0 * th + d1 * w + d2 * xr + d3 * vr + dT + d5 * fe)
            # z = lugre_z_step(z, vm, hs, s0, lugre_g(vm, ...)), vm = (vr + v1)/2
            vm = 0.5 * (vr + v1)
            if vm != 0.0:
                r = vm / vs
                xa = s0 * abs(vm) * hs / (Fc + dF * _exp(-r * r))
                if xa < 1e-9:
                    z = z * (1.0 - xa) + vm * hs * (1.0 - 0.5 * xa)
                else:
                    ea = _exp(-xa)
                    z = z * ea + vm * hs * (1.0 - ea) / xa
            vr = v1                                  # g, s1v = lugre_g(vr), lugre_sigma1(vr)
            r = vr / vs
            g = Fc + dF * _exp(-r * r)
            if vd != 0.0:
                r = vr / vd
                s1v = s1 * _exp(-r * r)
        x[0], x[1], x[2], x[3] = th, w, xr, vr
        self.z = z
        self._gv, self._gg, self._gs = vr, g, s1v
        # F_sup = lugre_force(z, lugre_zdot(z, vr, ...), vr, s0, lugre_sigma1(vr, ...), s2)
        self.F_sup = F_sup = s0 * z + s1v * (vr - s0 * abs(vr) * z / g) + s2 * vr
        y = self.y
        y[0], y[1], y[2], y[3] = th, w, xr, vr
        y[4] = k * (rB * th - xr) + c * (rB * w - vr)
        y[5] = F_sup

    def _law_step(self, h):
        """The sub-steps of the class text with another support model (its law)."""
        law = self.law
        hs, n_sub = self._K[8], self.n_sub
        (a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5,
         c0, c1, c2, c3, c4, c5, d0, d1, d2, d3, d4, d5) = self._P24
        T, Ft = self.u
        x, xs = self.x, self.xs
        th, w, xr, vr = x
        aT, bT, cT, dT = a4 * T, b4 * T, c4 * T, d4 * T
        for _ in range(n_sub):
            xp = law.step(xs, vr, hs)
            fe = Ft - law.mean_force(xs, xp, vr, hs)
            th, w, xr, v1 = (
                a0 * th + a1 * w + a2 * xr + a3 * vr + aT + a5 * fe,
                b0 * th + b1 * w + b2 * xr + b3 * vr + bT + b5 * fe,
                c0 * th + c1 * w + c2 * xr + c3 * vr + cT + c5 * fe,
                d0 * th + d1 * w + d2 * xr + d3 * vr + dT + d5 * fe)
            xs = law.step(xs, 0.5 * (vr + v1), hs)
            vr = v1
        x[0], x[1], x[2], x[3] = th, w, xr, vr
        self.xs = xs
        self.F_sup = F_sup = law.force(xs, vr)
        self._outputs()

    def support_steady_state(self, v: float) -> list[float]:
        """The support's continuous state at steady sliding of the rail at v [m/s] (the tail of
        continuous().x after [th, w, x_r, v_r])."""
        if self.law is not None:
            return list(self.law.steady(v))
        s0, _, _, Fc, Fs, vs = self.lu
        return [lugre_steady_z(v, s0, Fc, Fs, vs)]

    def set_state(self, state):
        super().set_state(state)
        self._gv = self._gg = self._gs = None

    def continuous(self):
        A, B = self.linear_part()
        k, c, r = self.k, self.c, self.r
        law = self.law
        if law is None:
            s0, s1, s2, Fc, Fs, vs = self.lu
            vd = self.vd

            def support(xs, v):
                zd = lugre_zdot(xs[0], v, s0, Fc, Fs, vs)
                return lugre_force(xs[0], zd, v, s0, lugre_sigma1(v, s1, vd), s2), [zd]
            x0, names = np.zeros(1), ("z",)
        else:
            def support(xs, v):
                return law.cforce(xs, v), law.rate(xs, v)
            x0, names = np.asarray(law.cstart(), dtype=float), tuple(law.cnames)

        def f(t, x, u):
            F, rate = support(x[4:], x[3])
            dx = A @ x[:4] + B @ np.array([u[0], u[1] - F])
            return np.concatenate([dx, np.asarray(rate, dtype=float)])

        def g(t, x, u):
            return [x[0], x[1], x[2], x[3], k * (r * x[0] - x[2]) + c * (r * x[1] - x[3]), support(x[4:], x[3])[0]]

        jac = None
        if law is None:                      # LuGre support: analytic partials (others: differences)
            Gx0 = np.zeros((6, 5))
            Gx0[:4, :4] = np.eye(4)
            Gx0[4, :4] = [k * r, c * r, -k, -c]

            def jac(t, x, u):
                """The linear part's A, B; the support's LuGre partials in the v_r and z columns."""
                a_z, a_v, F_z, F_v = lugre_partials(x[4], x[3], s0, s1, s2, Fc, Fs, vs, vd)
                Fx = np.zeros((5, 5))
                Fx[:4, :4] = A
                Fx[:4, 3] -= B[:, 1] * F_v
                Fx[:4, 4] = -B[:, 1] * F_z
                Fx[4, 3], Fx[4, 4] = a_v, a_z
                Fu = np.zeros((5, 2))
                Fu[:4] = B
                Gx = Gx0.copy()
                Gx[5, 3], Gx[5, 4] = F_v, F_z
                return Fx, Fu, Gx, np.zeros((6, 2))

        return Continuous(np.concatenate([np.zeros(4), x0]), f, g, jac, ("theta_m", "omega_m", "x_rail", "v_rail") + names)

    def steady_state(self, speed: float, u) -> np.ndarray:
        """The rail sliding at the feed `speed` on its support (the support's steady state at
        that speed), rotor at speed/r_B, the belt undeformed (positions do not enter the
        Jacobian)."""
        V = float(speed)
        return np.array([0.0, V / self.r, 0.0, V] + self.support_steady_state(V))
