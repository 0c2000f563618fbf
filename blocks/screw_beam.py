"""Ball-screw chain of the single drive: motor-A rotor, coupling, FE screw, nut, table.

Also exposes ``rod_matrices`` (the bare rod with chosen end conditions) for validation.
"""

from __future__ import annotations

import math

import numpy as np

from crawlerfeed.block import Block, Continuous, inp, out, param
from crawlerfeed.linalg_cache import eigh
from crawlerfeed.blocks.screw_fe import ramp, rod_assemble, rod_element, rod_matrices, zoh
from crawlerfeed.blocks.screw_modal import DEFAULT_CUTOFF, ModalStepping

__all__ = ["ScrewBeam", "ramp", "rod_assemble", "rod_element", "rod_matrices", "zoh"]


class ScrewBeam(ModalStepping, Block):
    """Screw single-drive mechanics: motor-A rotor + coupling + FE ball screw + nut + table.

    DOF q = [theta_m, u_0, th_0, ..., u_N, th_N, x_t] (rad, m, rad, ..., m):
    - rotor J_rotor (motor A's rotor inertia lives here, not in motor_loop: the rotor on the
      coupling, sqrt(k_c/J_rotor) ~ 9.3e3 rad/s, must not cross a block boundary at h = 1e-4 s);
    - coupling k_c, c_c between theta_m and th_0;
    - screw: N two-node rod elements with axial u and torsion th, consistent mass
      (docs/MODEL.md section 3); fixed-end bearing k_b on u_0; support end gives no axial stiffness
      (fixed-free axially), torsion free at the far end; structural damping of screw+bearing
      as modal damping zeta on its elastic modes (its rigid rotation undamped);
    - nut at x_nut (default L/2, the paper's assumption (1)), shape functions N1, N2 of the
      element holding it: delta = x_t - u(x_nut) - r_A th(x_nut), r_A = lead/(2 pi);
      F_nut = k_n delta + c_n d(delta)/dt acts +F_nut axially and +r_A F_nut as torque on the screw;
    - table folded in (sqrt(k_n/m_t) ~ 3.7e3 rad/s must not cross a block boundary):
      m_t x_t'' = -F_nut - F_friction + F_cut.
    M q'' + C q'' + K q = B [torque, F_friction, F_cut]; linear time-invariant for a fixed nut.
    do_step: exact ZOH discretisation x+ = Phi x + Gamma u (scipy expm, computed once per step
    size), one matvec. nut_follows_table: the nut point moves with the table, re-discretised
    (expm again) whenever the table travelled more than rediscretise_distance since the last one.
    Initial state: at rest, all positions relative (x_table = 0). No direct feedthrough.

    table = false leaves the table out, for a diagram that has it as its own node: inputs
    [torque, x_table, v_table], outputs theta_m, omega_m, x_nut and v_nut (the screw side of
    the nut, -b.q), F_nut = k_n (x_table + b.q) + c_n (v_table + b.q') with direct
    feedthrough from x_table and v_table, theta_screw_end; the nut spring stays in this block.
    Over a step the held x_table and v_table are taken as the table's mean position and
    velocity, the position ramped with that velocity, x_table + v_table (tau - h/2), tau in
    [0, h] (exact discretisation of the ramp, ``ramp``): held at a constant, the stiff nut would be
    kicked by k_n v h (40 N at 1 mm/s and h = 1e-4 s) every step. With inputs held at the
    trapezoid of the table's start and end values (iterative coupling, extrapolation 1) the
    ramp passes through both end positions for a constant table acceleration.
    stepping: modal (default) steps the chain in its modes (blocks/screw_modal.py), dense one
    ZOH matvec of the whole state.
    """

    type_name = "screw_beam"
    description = "Motor-A rotor, coupling, FE ball screw (axial+torsion), nut spring and table"
    PARAMETERS = (
        param("E", "Pa", 2.06e11, "Young's modulus of the screw", gt=0.0, finite=True),
        param("G", "Pa", 7.92e10, "shear modulus of the screw", gt=0.0, finite=True),
        param("rho", "kg/m^3", 7850.0, "density of the screw", gt=0.0, finite=True),
        param("d", "m", 0.025, "screw (root) diameter", gt=0.0, finite=True),
        param("lead", "m", 0.005, "screw lead p; r_A = p/(2 pi)", gt=0.0, finite=True),
        param("length", "m", 1.0, "screw length between bearings", gt=0.0, finite=True),
        param("n_elements", "1", 20, "number of rod elements N (the set-up grows as N^3: 400 takes "
              "about a second, 4000 minutes and gigabytes)", kind="integer", tunable=False, ge=1, le=400),
        param("k_b", "N/m", 5e8, "fixed-end bearing axial stiffness", gt=0.0, finite=True),
        param("k_n", "N/m", 4e8, "nut axial stiffness", gt=0.0, finite=True),
        param("c_n", "N*s/m", 4.4e3, "nut damping", ge=0.0),
        param("k_c", "N*m/rad", 1.5e4, "coupling torsional stiffness", gt=0.0, finite=True),
        param("c_c", "N*m*s/rad", 0.065, "coupling torsional damping", ge=0.0),
        param("zeta", "1", 0.02, "modal damping ratio of screw + bearing", ge=0.0),
        param("J_rotor", "kg*m^2", 1.74e-4, "rotor inertia of motor A", gt=0.0, finite=True),
        param("m_t", "kg", 30.0, "table (moving) mass", gt=0.0, finite=True),
        param("nut_position", "m", -1.0, "nut distance from the fixed end at x_table=0 (< 0: L/2)",
              le="length"),
        param("nut_follows_table", None, False, "move the nut point with the table", kind="boolean",
              tunable=False),
        param("rediscretise_distance", "m", 0.01, "table travel that triggers re-discretisation", gt=0.0, finite=True),
        param("table", None, True, "fold the table in (false: the table is another node, coupled by the nut "
              "force)", kind="boolean", tunable=False),
        param("stepping", None, "modal", "modal (the chain's modes, O(modes) per step) | dense (one ZOH "
              "matvec of the whole state)", kind="string", tunable=False),
        param("modes", "1", 0, "elastic chain modes kept by the modal stepping (0: those up to cutoff)",
              kind="integer", tunable=False, ge=0),
        param("cutoff", "Hz", DEFAULT_CUTOFF, "modal stepping keeps the modes up to this frequency (0: all) "
              "unless modes is given; "
              "the dropped ones as a static correction", tunable=False, ge=0.0),
    )
    INPUTS = (
        inp("torque", "N*m", description="motor torque on the rotor"),
        inp("F_friction", "N", description="friction force on the table (acts as -F_friction)"),
        inp("F_cut", "N", description="cutting / external force on the table"),
    )
    OUTPUTS = (
        out("theta_m", "rad", description="rotor angle (motor encoder)"),
        out("omega_m", "rad/s", description="rotor speed"),
        out("x_table", "m", description="table position"),
        out("v_table", "m/s", description="table velocity"),
        out("F_nut", "N", description="nut force"),
        out("theta_screw_end", "rad", description="screw angle at the free end"),
    )
    state_attrs = ("_xu", "_nut_x", "_nut_ref", "_ext")
    SPLIT_INPUTS = (
        inp("torque", "N*m", description="motor torque on the rotor"),
        inp("x_table", "m", description="table position"),
        inp("v_table", "m/s", description="table velocity"),
    )
    SPLIT_OUTPUTS = (
        out("theta_m", "rad", description="rotor angle (motor encoder)"),
        out("omega_m", "rad/s", description="rotor speed"),
        out("x_nut", "m", description="screw-side position of the nut u + r_A theta"),
        out("v_nut", "m/s", description="screw-side velocity of the nut"),
        out("F_nut", "N", description="nut force on the table (acts as -F_nut)", depends_on=("x_table", "v_table")),
        out("theta_screw_end", "rad", description="screw angle at the free end"),
    )

    def declare_ports(self):
        if self.p["table"]:
            return list(self.INPUTS), list(self.OUTPUTS)
        return list(self.SPLIT_INPUTS), list(self.SPLIT_OUTPUTS)

    # ------------------------------------------------------------------ structure
    def setup(self):
        p = self.p
        N = int(p["n_elements"])
        self.N = N
        self.L = float(p["length"])
        self.r_A = float(p["lead"]) / (2.0 * math.pi)
        x0 = float(p["nut_position"])
        self.nut_x0 = 0.5 * self.L if x0 < 0 else x0
        self._table = bool(p["table"])
        self.n = 2 * (N + 1) + 1 + self._table  # DOFs
        self.i_tab = self.n - 1 if self._table else None
        self.i_end = 2 * N + 2                # th_N (rotor at 0, node j: u at 1+2j, th at 2+2j)
        self._build_fixed_parts()
        self._nut_x = self.nut_x0
        self._nut_ref = 0.0
        self._cache = {}
        self._h = self._last_nut = None
        self._follow = bool(p["nut_follows_table"])
        self._ybuf = np.zeros(6)
        self._z = self._ext = None
        self.modal = self._modal_setup()
        self._buffers(2 * self.n if self.modal is None else 2 * self.n_modes + 2)

    def _buffers(self, m: int):
        """Two buffers [x (m), u (3) | y (6)], used in turn: one step reads [x; u] from one and
        writes [x+; y] into the other, so the state is never copied; _xu is the current one."""
        self._m = m
        self._bufs = (np.zeros(m + 6), np.zeros(m + 6))
        self._vin = tuple(b[:m + 3] for b in self._bufs)
        self._vy = tuple(b[m:] for b in self._bufs)
        self._cur = 0
        self._xu = self._bufs[0]

    def _build_fixed_parts(self):
        p, N, n = self.p, self.N, self.n
        Kr, Mr = rod_assemble(N, self.L, float(p["E"]), float(p["G"]), float(p["rho"]), float(p["d"]))
        Kr[0, 0] += float(p["k_b"])                          # fixed-end bearing on u_0
        w2, V = eigh(Kr, Mr)         # scipy's, remembered by content: a second load imports no scipy
        w = np.sqrt(np.clip(w2, 0.0, None))
        elastic = w > 1e-6 * w.max()                         # drop the rigid screw rotation
        Ve = V[:, elastic]
        Cr = Mr @ Ve @ np.diag(2.0 * float(p["zeta"]) * w[elastic]) @ Ve.T @ Mr
        M = np.zeros((n, n))
        K = np.zeros((n, n))
        C = np.zeros((n, n))
        r = slice(1, n - 1)
        r = slice(1, 2 * (N + 1) + 1)
        M[r, r], K[r, r], C[r, r] = Mr, Kr, Cr
        M[0, 0] = float(p["J_rotor"])
        if self._table:
            M[-1, -1] = float(p["m_t"])
        cpl = np.zeros(n)
        cpl[0], cpl[2] = 1.0, -1.0                           # theta_m - th_0
        K += float(p["k_c"]) * np.outer(cpl, cpl)
        C += float(p["c_c"]) * np.outer(cpl, cpl)
        self.M, self.K0, self.C0 = M, K, C
        Bf = np.zeros((n, 3))
        Bf[0, 0] = 1.0                                       # torque on the rotor
        if self._table:
            Bf[-1, 1] = -1.0                                 # -F_friction on the table
            Bf[-1, 2] = 1.0                                  # +F_cut on the table
        self.Bf = Bf
        self.Minv = np.linalg.inv(M)

    def nut_vector(self, x_nut: float) -> np.ndarray:
        """b with delta = b . q (linear shape functions of the element holding the nut)."""
        N, l = self.N, self.L / self.N
        x = min(max(x_nut, 0.0), self.L)
        e = min(int(x / l), N - 1)
        xi = (x - e * l) / l
        b = np.zeros(self.n)
        if self._table:
            b[-1] = 1.0
        for j, Nj in ((e, 1.0 - xi), (e + 1, xi)):
            b[1 + 2 * j] -= Nj
            b[2 + 2 * j] -= self.r_A * Nj
        return b

    def matrices(self, x_nut: float | None = None):
        """(M, C, K, Bf, b) of the second-order system for the nut at x_nut (table left out: the
        table's x and v enter through Bf's columns 1, 2 as -k_n b x_table - c_n b v_table)."""
        b = self.nut_vector(self._nut_x if x_nut is None else x_nut)
        kn, cn = float(self.p["k_n"]), float(self.p["c_n"])
        K = self.K0 + kn * np.outer(b, b)
        C = self.C0 + cn * np.outer(b, b)
        Bf = self.Bf
        if not self._table:
            Bf = Bf.copy()
            Bf[:, 1], Bf[:, 2] = -kn * b, -cn * b
        return self.M, C, K, Bf, b

    def state_space(self, x_nut: float | None = None):
        """(A, B, Cy): x' = A x + B u, y = Cy x + D u with x = [q, q'] and the block's outputs
        (D = direct(): zero with the table folded in)."""
        M, C, K, Bf, b = self.matrices(x_nut)
        n = self.n
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self.Minv @ K
        A[n:, n:] = -self.Minv @ C
        B = np.zeros((2 * n, 3))
        B[n:] = self.Minv @ Bf
        Cy = np.zeros((6, 2 * n))
        Cy[0, 0] = 1.0
        Cy[1, n] = 1.0
        if self._table:
            Cy[2, self.i_tab] = 1.0
            Cy[3, n + self.i_tab] = 1.0
        else:
            Cy[2, :n], Cy[3, n:] = -b, -b
        Cy[4, :n] = float(self.p["k_n"]) * b
        Cy[4, n:] = float(self.p["c_n"]) * b
        Cy[5, self.i_end] = 1.0
        return A, B, Cy

    def direct(self) -> np.ndarray:
        """D of y = Cy x + D u: the nut force's feedthrough from the table's x and v (table left out)."""
        D = np.zeros((6, 3))
        if not self._table:
            D[4, 1], D[4, 2] = float(self.p["k_n"]), float(self.p["c_n"])
        return D

    def _discretise(self, h: float):
        key = (h, self._nut_x)
        d = self._cache.get(key)
        if d is None:
            if self.modal is None:
                Phi, Gam, Cy, D, _ = self.step_matrices(h)
            else:                            # few modes: the modal state in one small matvec
                Phi, Gam = self.truncated.tables(h)[:2]
                Cy, D = self.truncated.Cm, self._D
            PG = np.hstack([Phi, Gam])
            # one matvec gives the new state and the outputs at t+h: [x+; y] = [PG; Cy PG + [0 D]] [x; u]
            Y = Cy @ PG
            Y[:, -3:] += D
            d = (np.ascontiguousarray(np.vstack([PG, Y])), np.ascontiguousarray(Cy))
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = d
        self._S, self._Cy = d
        self._h = h

    def step_matrices(self, h: float):
        """(Phi, Gamma, Cy, D_step, D) of the dense step, x+ = Phi x + Gamma u, y(t+h) = Cy x+ +
        D_step u, and y = Cy x + D u in compute_outputs: exact ZOH, with the table position
        ramped when the table is left out (also the coupling stability check's surrogate; the
        modal stepping differs from it by its truncation only)."""
        A, B, Cy = self.state_space()
        Phi, Gam = zoh(A, B, h)
        D = self.direct()
        D_step = D.copy()
        if not self._table:                  # x_table ramped with v_table, centred on the step
            Gam[:, 2] += ramp(A, B[:, 1], h) - 0.5 * h * Gam[:, 1]
            D_step[4, 2] += 0.5 * h * D[4, 1]
        return Phi, Gam, Cy, D_step, D

    # ------------------------------------------------------------------ life cycle
    def initialize(self, t0):
        self._nut_x = self.nut_x0
        self._nut_ref = 0.0
        self._h = None
        self._last_nut = None
        if self.modal is None:
            self._xu[:] = 0.0
            A, B, self._Cy = self.state_space()
            self._Dt = self.direct()
            self._outputs()
            return
        self._modal_initialize()

    def _outputs(self):
        np.dot(self._Cy, self._xu[:2 * self.n], out=self._ybuf)
        if not self._table:
            self._ybuf[4] += self._Dt[4, 1] * self.u[1] + self._Dt[4, 2] * self.u[2]
        self.y[:] = self._ybuf.tolist()

    def compute_outputs(self, t):
        if not self._table:                  # F_nut follows the table's inputs directly
            self.y[4] = float(self._Cy[4] @ self._xu[:2 * self.n]) + self._Dt[4, 1] * self.u[1] + self._Dt[4, 2] * self.u[2]

    def do_step(self, t, h):
        if self.modal is not None and not self._fused:
            return self._modal_step(h)
        if self._follow:
            xt = self._xu[self.i_tab] if self._table else self.u[1]
            if abs(xt - self._nut_ref) > self.p["rediscretise_distance"]:
                self._nut_ref = float(xt)
                self._nut_x = self.nut_x0 + self._nut_ref
        if h != self._h or self._nut_x != self._last_nut:
            self._discretise(h)
            self._last_nut = self._nut_x
        c = self._cur
        xu = self._bufs[c]
        u = self.u
        m = self._m
        xu[m] = u[0]
        xu[m + 1] = u[1]
        xu[m + 2] = u[2]
        c = 1 - c
        self._S.dot(self._vin[1 - c], self._bufs[c])      # [x+; y] = S [x; u]
        self._cur = c
        self._xu = self._bufs[c]
        self.y[:] = self._vy[c].tolist()

    def set_state(self, state):
        super().set_state(state)            # _xu is now a copy: bring it into the current buffer
        if self.modal is not None and not self._fused:    # z is a view of the state vector
            self._z = self._ext[:2 * self.n_modes].view(complex)
            return
        buf = self._bufs[self._cur]
        k = min(buf.size, self._xu.size)
        buf[:k] = self._xu[:k]
        self._xu = buf
        self._h = None                      # nut position may differ: re-select the matrices

    def continuous(self):
        """ODE with the nut fixed at its initial point (nut_follows_table is not represented).

        States are taken relative to the rigid rotation of the chain, xi = T^-1 x: the rotor
        angle and speed stay absolute, every other DOF is its deviation from the rigid motion
        phi theta_m (phi: 1 on the angles, 0 on the axial u, r_A on the table). In absolute
        coordinates the stiff rows of A (entries ~1e10 1/s^2) multiply angles that grow with the
        feed, and their rounding (~1e-16 |A| theta) swamps a stiff solver's Newton tolerance
        after ~0.1 s at rtol 1e-9; in relative coordinates the elastic forces see only
        deformations. K phi = 0 and C phi = 0 exactly (rigid mode), so that column is zero.
        """
        A, B, Cy = self.state_space(self.nut_x0)
        D = self.direct()
        n = self.n
        phi = np.zeros(n)
        phi[0] = 1.0
        phi[2:2 * self.N + 3:2] = 1.0                        # th_0 ... th_N
        if self._table:
            phi[-1] = self.r_A
        T = np.eye(2 * n)
        T[:n, 0] = phi
        T[n:, n] = phi
        Tinv = np.eye(2 * n)
        Tinv[1:n, 0] = -phi[1:]
        Tinv[n + 1:, n] = -phi[1:]
        AT = A @ T
        Cx = Cy @ T
        if self._table:                  # without the table the nut spring holds the rigid mode
            AT[n:, 0] = 0.0                                  # -M^-1 K phi = 0 (rigid mode)
            AT[n:, n] = 0.0                                  # -M^-1 C phi = 0
            Cx[4, 0] = Cx[4, n] = 0.0                        # F_nut: b . phi = 0
        Ax, Bx = Tinv @ AT, Tinv @ B
        Dx = D

        def f(t, x, u):
            return Ax @ x + Bx @ u

        def g(t, x, u):
            return Cx @ x + Dx @ u

        q = ["theta_m"] + [f"{a}_{k}" for k in range(self.N + 1) for a in ("u", "th")]
        q += ["x_table"] if self._table else []
        names = tuple(q + ["omega_m"] + [f"{s}_dot" for s in q[1:-1]] + (["v_table"] if self._table else
                                                                      [f"{q[-1]}_dot"]))
        return Continuous(np.zeros(2 * n), f, g, lambda t, x, u: (Ax, Bx, Cx, Dx), names)

    def steady_state(self, speed: float, u) -> np.ndarray:
        """Moving rigidly with the feed: rotor speed speed/r_A, no deformation (the elastic
        deflection under the steady load does not enter the linear Jacobian)."""
        x = np.zeros(2 * self.n)
        x[self.n] = float(speed) / self.r_A
        return x
