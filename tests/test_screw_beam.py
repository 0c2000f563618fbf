"""Screw beam: rod elements vs analytic rod frequencies; ZOH step vs Radau; state round trip."""

import functools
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


@functools.lru_cache(maxsize=1)
def _shared_torque_reference():
    """Radau's solution of the N = 10 screw under the held torque step, solved once."""
    return torque_step_reference(ScrewBeam("s", {"n_elements": 10, "stepping": "dense"}), [1.0, 10.0, 0.0], 0.02)


@pytest.mark.parametrize("stepping", [{"stepping": "dense"}, {"cutoff": 0.0}], ids=["dense", "modal_all"])
def test_zoh_step_matches_radau_for_torque_step(stepping):
    """Torque step 1 N*m + friction 10 N: the ZOH step is exact for inputs held, so the block
    (dense, or modal with all modes) equals the Radau solution up to Radau's tolerance at every
    h (no error to shrink with h: h=1e-3 and h=1e-4 both sit at the ~1e-9 floor of the reference)."""
    blk = ScrewBeam("s", {"n_elements": 10, **stepping})
    cont, sol = _shared_torque_reference()
    own = blk.continuous()  # the stepping changes the discretisation, not the continuous form:
    n_x = len(own.x0)       # both params share one Radau solution (it is most of this test's time)
    assert np.array_equal(own.x0, cont.x0)
    assert np.array_equal(np.array([own.f(0, e, np.ones(3)) for e in np.eye(n_x)]),
                          np.array([cont.f(0, e, np.ones(3)) for e in np.eye(n_x)]))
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


# ---------------------------------------------------------------- modal stepping
def drive_inputs(k, h):
    """Torque with a mean (the chain feeds: theta_m grows to ~10 rad), friction and cut forces
    with content at 50, 270 and 1700 rad/s."""
    t = k * h
    return [0.3 + 0.5 * math.sin(300 * t), 20.0 * math.sin(1700 * t), 5.0 * math.sin(50 * t)]


def run_block(params, n=2000, h=1e-4):
    blk = ScrewBeam("s", params)
    blk.initialize(0.0)
    ys = []
    for k in range(n):
        blk.u[:] = drive_inputs(k, h)
        blk.do_step(k * h, h)
        ys.append(list(blk.y))
    return np.array(ys), blk


def rel_err(y, ref):
    return np.abs(y - ref).max(axis=0) / np.abs(ref).max(axis=0)


@pytest.mark.parametrize("N", [4, 10])
@pytest.mark.parametrize("fused", [True, False])
def test_modal_with_all_modes_matches_dense(N, fused, monkeypatch):
    """All modes kept: the modal step is the dense ZOH in other coordinates. Tolerance 1e-7 of
    each output's range: both carry rounding through the rigid Jordan pair (theta_m ~ 10 rad,
    F_nut = k_n b.q cancels k_n r_A theta ~ 3e6 N to ~100 N): measured 2.0e-9 (N = 4) and 6e-9
    (N = 10) between them; at N = 4 the dense block's run is itself 2.2e-9 from the run of a
    40-digit ZOH table, the modal one 1.4e-10 (rigid pair exact by construction)."""
    import crawlerfeed.blocks.screw_modal as sm
    monkeypatch.setattr(sm, "FUSED_MAX", 10 ** 6 if fused else 0)
    ref, _ = run_block({"n_elements": N, "stepping": "dense"})
    y, blk = run_block({"n_elements": N, "cutoff": 0.0})
    assert blk.n_modes == 2 * (N + 1) + 1 and blk._fused == fused       # all elastic modes
    err = rel_err(y, ref)
    print(f"N={N} fused={fused}: modal vs dense {err.max():.1e}")
    assert err.max() < 1e-7


def test_truncation_converges_and_the_static_correction_counts():
    """Kept modes 1, 3, 6 (to 296, 1812, 3560 Hz) against the full chain: the error on v_table
    and F_nut falls as modes are added, and dropping the static correction (D_res = 0) makes
    F_nut worse: the dropped modes' quasi-static share of the nut force is what it carries.
    Measured (F_nut): 5.5e-3, 4.3e-3, 9.2e-5 with it, 1.2e-2, 1.1e-2, 1.7e-4 without."""
    ref, _ = run_block({"n_elements": 20, "stepping": "dense"})
    errs = []
    for k in (1, 3, 6):
        y, blk = run_block({"n_elements": 20, "modes": k, "cutoff": 0.0})
        errs.append(rel_err(y, ref)[[3, 4]])
        blk2 = ScrewBeam("s", {"n_elements": 20, "modes": k, "cutoff": 0.0})
        blk2._D = np.zeros_like(blk2._D)
        blk2.initialize(0.0)
        ys = []
        for i in range(2000):
            blk2.u[:] = drive_inputs(i, 1e-4)
            blk2.do_step(i * 1e-4, 1e-4)
            ys.append(list(blk2.y))
        bare = rel_err(np.array(ys), ref)[[3, 4]]
        print(f"modes={k}: v_table {errs[-1][0]:.1e}, F_nut {errs[-1][1]:.1e}; without D_res F_nut {bare[1]:.1e}")
        assert bare[1] > 1.5 * errs[-1][1]
    assert errs[0][1] > errs[1][1] > errs[2][1] and errs[2].max() < 1e-3


def test_default_cutoff_and_modes_parameter():
    """The default keeps the modes up to DEFAULT_CUTOFF (6 at the paper's parameters: the docstring's
    numbers); modes: K keeps K; frequencies rise."""
    import crawlerfeed.blocks.screw_beam as sb
    blk = ScrewBeam("s", {})
    f = blk.modal.frequencies
    assert np.all(np.diff(f) >= 0) and 250 < f[0] < 350                      # first chain mode ~300 Hz
    assert blk.n_modes == 6 and f[5] <= sb.DEFAULT_CUTOFF < f[6]
    assert ScrewBeam("s", {"modes": 2, "cutoff": 0.0}).n_modes == 2
    assert ScrewBeam("s", {"modes": 9}).n_modes == 9                          # modes wins over cutoff


def test_stepping_choice_and_nut_follows_table():
    """nut_follows_table keeps the dense path (the modes move with the nut); a wrong stepping is named."""
    assert ScrewBeam("s", {"nut_follows_table": True}).modal is None
    assert ScrewBeam("s", {"stepping": "dense"}).modal is None
    with pytest.raises(Exception, match="stepping must be 'modal' or 'dense'"):
        ScrewBeam("s", {"stepping": "eigen"})


def test_modal_all_modes_against_the_45_digit_zoh_map():
    """The dual drive's screw (N = 20), all modes kept, at h = 2e-4 s against the dense block
    stepped with the 45-digit ZOH map of tests/data/golden (computed independently of both
    steppings). Measured over 200 steps, relative to each output's largest value: modal <= 1.3e-10
    (scipy's dense map: <= 4.0e-10, test_fmu_export); limit 1e-9."""
    from pathlib import Path

    import crawlerfeed.blocks.screw_beam as sb
    from crawlerfeed.diagram import load_diagram

    g = np.load(Path(__file__).parent / "data" / "golden" / "screw_expm_truth.npz")
    # the golden map was computed for the screw of identified-1 (zeta 0.05): an engine test, pinned to it
    scen = Path(__file__).resolve().parents[1] / "scenarios" / "dual_drive_id1.yaml"
    dense = load_diagram(scen, {"screw.stepping": "dense"}).nodes["screw"].block
    A, B, _ = dense.state_space()
    # the assembled A depends on the BLAS kernels in its last bits (1.3e-16 of max|A| on an AMD
    # EPYC against the machine that stored it); a perturbation that small moves the exact map by
    # ~1e-16 relative, seven orders below the 1e-9 limit, so the stored map is still the truth
    scale = np.abs(g["A"]).max()
    assert np.allclose(A, g["A"], rtol=0.0, atol=1e-14 * scale) and np.array_equal(B, g["B"]), \
        "regenerate the golden map"
    n, h = A.shape[0], float(g["h"])
    sb_zoh = sb.zoh
    sb.zoh = lambda A_, B_, h_: (g["E"][:, :n].copy(), g["E"][:, n:].copy())
    try:
        truth = _drive(dense, h)
    finally:
        sb.zoh = sb_zoh
    modal = load_diagram(scen, {"screw.cutoff": 0.0}).nodes["screw"].block
    assert modal.modal is not None and modal.n_modes == 43
    y = _drive(modal, h)
    err = rel_err(y[1:], truth[1:])
    print(f"modal vs 45-digit map: {err}")
    assert err.max() < 1e-9


def _drive(blk, h, n=200):
    blk.initialize(0.0)
    ys = [list(blk.y)]
    for k in range(n):
        t = k * h
        blk.u[:] = [0.5 * math.sin(300 * t) + 0.2, 20.0 * math.sin(1700 * t + 1), 5.0 * math.cos(900 * t)]
        blk.do_step(t, h)
        ys.append(list(blk.y))
    return np.array(ys)
