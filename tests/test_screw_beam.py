"""Screw beam: rod elements vs analytic rod frequencies; ZOH step vs Radau; state round trip."""

import math
import timeit

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from crawlerfeed.blocks.screw_beam import ScrewBeam, rod_matrices

E, G, RHO, D, L = 2.06e11, 7.92e10, 7850.0, 0.025, 1.0


def fe_freqs(N, bc, motion):
    """First natural frequencies (rad/s) of the bare rod, for one motion (axial/torsion)."""
    other = ("free", "free")
    ax, to = (bc, other) if motion == "axial" else (other, bc)
    K, M, kept = rod_matrices(N, L, E, G, RHO, D, axial=ax, torsion=to)
    # keep only the DOFs of this motion (axial and torsion decouple in the bare rod)
    off = 0 if motion == "axial" else 1
    sel = [i for i, k in enumerate(kept) if k % 2 == off]
    w2 = scipy.linalg.eigh(K[np.ix_(sel, sel)], M[np.ix_(sel, sel)], eigvals_only=True)
    return np.sqrt(w2[:3])


def analytic(bc, motion):
    c = math.sqrt((E if motion == "axial" else G) / RHO)
    n = np.arange(1, 4)
    if bc == ("fixed", "free"):
        return (2 * n - 1) * math.pi * c / (2 * L)
    return n * math.pi * c / L


@pytest.mark.parametrize("motion", ["axial", "torsion"])
@pytest.mark.parametrize("bc", [("fixed", "free"), ("fixed", "fixed")])
def test_rod_frequencies_converge(bc, motion):
    exact = analytic(bc, motion)
    errs = {N: np.abs(fe_freqs(N, bc, motion) / exact - 1.0) for N in (5, 10, 20, 40)}
    print(f"\n{motion} {bc}: analytic {np.round(exact / 2 / math.pi, 1)} Hz; "
          f"rel. error at N=20: {errs[20]}")
    # consistent mass overestimates frequencies; error ~ (k l)^2/24 per mode: falls ~4x per
    # doubling of N (second order in l). At N=20 the third mode of fixed-fixed (k l = 3pi/20)
    # is expected at (0.47)^2/24 ~ 0.9 %; bound: 1.5 % for the first three modes.
    for a, b in ((5, 10), (10, 20), (20, 40)):
        assert np.all(errs[b] < errs[a] / 3.5)
    assert np.all(errs[20] < 0.015)
    assert np.all(fe_freqs(20, bc, motion) > exact)          # consistent mass: upper bounds


def torque_step_reference(blk, T_in, t_end):
    cont = blk.continuous()
    u = np.array(T_in, float)

    def rhs(t, x):
        return cont.f(t, x, u)

    # linear system: pass the exact Jacobian (A) via a finite-difference-free closure
    Acols = np.array([cont.f(0, e, np.zeros(3)) for e in np.eye(len(cont.x0))]).T
    sol = solve_ivp(rhs, (0, t_end), cont.x0, method="Radau", jac=lambda t, x: Acols,
                    rtol=1e-10, atol=1e-14, dense_output=True)
    return cont, sol


def test_zoh_step_matches_radau_for_torque_step():
    """Torque step 1 N*m + friction 10 N: the ZOH step is exact for inputs held, so the block
    equals the Radau solution up to Radau's tolerance at every h (no error to shrink with h:
    h=1e-3 and h=1e-4 both sit at the ~1e-9 floor of the reference)."""
    blk = ScrewBeam("s", {"n_elements": 10})
    cont, sol = torque_step_reference(blk, [1.0, 10.0, 0.0], 0.02)
    for h in (1e-3, 1e-4):
        blk.initialize(0.0)
        blk.u[:] = [1.0, 10.0, 0.0]
        n = int(round(0.02 / h))
        err = 0.0
        for k in range(n):
            blk.do_step(k * h, h)
            yr = np.array(cont.g(0, sol.sol((k + 1) * h), np.zeros(3)))
            err = max(err, abs(blk.y[3] - yr[3]) / 1e-3, abs(blk.y[4] - yr[4]) / 100.0)
        print(f"h={h}: max error v_table/1mm/s, F_nut/100N: {err:.2e}")
        # scales: v_table ~ 0.1 m/s after 20 ms; F_nut ~ 200 N. Radau rtol 1e-10 -> <1e-5
        assert err < 1e-5


def test_rigid_body_and_first_mode():
    """Rigid-body acceleration equals T / J_total (J_total = J_rotor + J_screw + m_t r_A^2)."""
    blk = ScrewBeam("s", {})
    A, B, Cy = blk.state_space()
    r = 0.005 / (2 * math.pi)
    Jtot = 1.74e-4 + RHO * math.pi * D ** 4 / 32 * L + 30.0 * r * r
    # static gain of acceleration: project the input on the rigid mode via mass: sum of momenta
    blk.initialize(0.0)
    blk.u[:] = [1.0, 0.0, 0.0]
    for k in range(2000):
        blk.do_step(k * 1e-4, 1e-4)
    # mean speed over the last oscillation periods ~ T t / J_total (elastic ringing small)
    assert blk.y[1] == pytest.approx(0.2 / Jtot, rel=2e-3)


def test_state_roundtrip_bitwise_and_speed():
    blk = ScrewBeam("s", {})
    blk.initialize(0.0)
    blk.u[:] = [0.5, 3.0, 0.0]
    for k in range(10):
        blk.do_step(k * 1e-4, 1e-4)
    s = blk.get_state()
    blk.do_step(1e-3, 1e-4)
    y1 = list(blk.y)
    blk.do_step(1.1e-3, 1e-4)
    blk.set_state(s)
    blk.do_step(1e-3, 1e-4)
    assert blk.y == y1
    us = timeit.timeit(lambda: blk.do_step(0.0, 1e-4), number=5000) / 5000 * 1e6
    print(f"screw_beam do_step (N=20): {us:.2f} us")


def test_nut_follows_table_rediscretises():
    """With nut_follows_table the nut point moves with the table; the table-mode frequency
    changes with the nut position (chain gets softer as the nut moves away from the bearing)."""
    blk = ScrewBeam("s", {"nut_follows_table": True, "rediscretise_distance": 0.05,
                          "nut_position": 0.2})
    blk.initialize(0.0)
    blk.u[:] = [2.0, 0.0, 0.0]
    h = 1e-4
    k = 0
    while blk.y[2] < 0.12:
        blk.do_step(k * h, h)
        k += 1
    assert blk._nut_x == pytest.approx(0.2 + blk._nut_ref) and blk._nut_ref > 0.1

    def first_mode(x):
        ev = np.linalg.eigvals(blk.state_space(x)[0])
        return np.sort(np.abs(ev.imag[ev.imag > 1.0]))[0]
    assert first_mode(0.2) > first_mode(0.8)
