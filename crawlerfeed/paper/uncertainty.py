"""Identifiability and uncertainty of the identified set (docs/plans/identification-2.md §6, kept by identification-3.md and -4.md).

- ``profiles``: the stage objective J of each unknown over 7 log-spaced values across its
  bounds, the other unknowns at the identified point (crawlerfeed.paper.identify.evaluate);
- ``sensitivity``: S_ij = ∂ ln y_i/∂ ln θ_j by central differences (±10 %), y = (V_cr single,
  V_cr dual, settling single at 2.6, settling dual at 1.3 mm/s), V_cr by bisection (tol
  0.02 mm/s); singular values and condition number of S;
- ``monte_carlo``: every tag-A parameter of SAMPLED drawn log-uniformly over its range, the
  unknowns at the identified values; per sample both V_cr (bisection on short runs: the plan's
  proxies), the mechanism at each, and the conclusions (dual below single, R3–R6 proxies).
  One task per sample on crawlerfeed.executors (process pool or Dask); rows are appended to
  a CSV as they finish, so a long study can be stopped and its table made from what exists.

    crawlerfeed uncertainty {profiles,sensitivity,mc,table} [--samples N] [--jobs N] [--scheduler ADDR]
"""

from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path
from typing import Mapping

import numpy as np

from .identify import DUAL, FIXED, MECHANISM_HZ, SINGLE, STAGES, evaluate, plan_file
from .signals import FEED_SPEED

RESULT = plan_file("result.json")  # the project's set: the current declaration's
MC_CSV = plan_file("mc.csv")
SAMPLED = {  # tag-A parameters and their ranges (plan §6), log-uniform
    "sigma0_A": (1e6, 1e7), "sigma0_B": (1e6, 1e7), "zeta": (0.01, 0.05), "c_n": (2.2e3, 1.1e4),
    "sigma1_A": (1e3, 1e4), "sigma1_B": (1e3, 1e4), "sigma2_A": (100.0, 400.0), "sigma2_B": (50.0, 200.0),
    "Fc_A": (10.0, 22.0), "Fc_B": (3.0, 12.0), "k_b": (2.5e8, 1e9), "k_n": (2e8, 8e8),
    "m_t": (20.0, 45.0), "m_r": (20.0, 45.0), "K_pp": (1.0, 4.0), "T_c": (0.025, 0.1),
}
NODE_PARAMS = {"k_b": ["screw.k_b"], "k_n": ["screw.k_n"], "m_t": ["screw.m_t"], "m_r": ["crawler.m_r"],
               "K_pp": ["motorA.K_pp", "motorB.K_pp"], "T_c": ["motorA.T_c", "motorB.T_c"]}


def identified(path: str = RESULT) -> dict:
    r = json.loads(Path(path).read_text())
    return dict(r["identified"])


def sample_overrides(path: str, theta: Mapping[str, float], draw: Mapping[str, float]) -> dict:
    """Node overrides of diagram `path` for the identified `theta` and one MC `draw`: physical
    parameters through axis_params (Fs kept above the drawn Fc by the identified gap), node
    parameters directly, the belt re-derived by the stiffness equivalence."""
    from crawlerfeed.diagram import load_diagram

    from .axis_params import PHYSICAL, base, overrides
    from .equivalence import derive_chain_B

    b = base(path)
    phys = {**theta, **{k: v for k, v in draw.items() if k in PHYSICAL}}
    for c in ("A", "B"):
        if f"Fc_{c}" in draw and f"Fs_{c}" in theta:
            phys[f"Fs_{c}"] = draw[f"Fc_{c}"] + theta[f"Fs_{c}"] - b.get(f"Fc_{c}", 0.0)
    d = load_diagram(path)
    dual = "crawler" in d.nodes
    o = overrides(path, phys)
    for k, nodes in NODE_PARAMS.items():
        if k in draw:
            o.update({n: draw[k] for n in nodes if n.split(".")[0] in d.nodes})
    if dual:
        pA = dict(d.nodes["screw"].block.p, zeta=phys.get("zeta", b["zeta"]), c_n=phys.get("c_n", b["c_n"]),
                  **{k: draw[k] for k in ("k_b", "k_n", "m_t") if k in draw})
        cb = d.nodes["crawler"].block.p
        o.update({f"crawler.{k}": v for k, v in derive_chain_B(pA, {
            "J_rotor": float(cb["J_rotor"]), "m_r": draw.get("m_r", float(cb["m_r"])), "r_B": float(cb["r_B"])}).items()})
    return o


def _vcr(path, over, lo, hi, tol):
    """(V_cr [m/s], f_dominant at the creeping end [Hz], creeping-end run) by bisection on short runs."""
    from .critical_speed import bisect, run_constant_feed

    def ev(speeds):
        return [run_constant_feed(path, over, FEED_SPEED, v, extensions=1) for v in speeds]

    try:
        res = bisect(ev, lo, hi, tol, per_round=1, scan=2)
    except Exception as exc:  # noqa: BLE001 - a sample without a bracket is a row, not a crash
        return math.nan, math.nan, str(exc).splitlines()[0][:80]
    creep = [r for r in res.runs if r["speed"] == res.bracket[0]]
    f = creep[0]["f_dominant"] if creep else math.nan
    return res.critical_speed, f, ""


def draw_sample(index: int, seed: int) -> dict:
    """Sample `index`'s tag-A values: log-uniform over SAMPLED, an identified unknown not drawn."""
    rng = np.random.default_rng([seed, index])
    unknowns = {k for st in STAGES.values() for k in st["unknowns"]}
    return {k: float(math.exp(rng.uniform(math.log(lo), math.log(hi)))) for k, (lo, hi) in SAMPLED.items()
            if k not in unknowns}


def mc_sample(index: int, seed: int, theta: Mapping[str, float]) -> dict:
    """One Monte Carlo sample (top-level: runs in a worker); plan §6's proxies."""
    from .creep import sine_feed
    from .critical_speed import run_constant_feed

    draw = draw_sample(index, seed)
    wall0 = time.perf_counter()
    oS, oD = sample_overrides(SINGLE, theta, draw), sample_overrides(DUAL, theta, draw)
    vs, fs, es = _vcr(SINGLE, oS, 1.0e-3, 5.0e-3, 0.1e-3)
    vd, fd, ed = _vcr(DUAL, oD, 0.4e-3, 3.0e-3, 0.1e-3)
    row = {"sample": index, **draw, "vcr_single_mm_s": vs * 1e3, "f_single_hz": fs,
           "vcr_dual_mm_s": vd * 1e3, "f_dual_hz": fd, "note": "; ".join(x for x in (es, ed) if x)}
    r3 = run_constant_feed(DUAL, oD, FEED_SPEED, 2.5e-3, extensions=1)
    s38 = _constant(SINGLE, oS, 3.8e-3)
    d38, d18 = _constant(DUAL, oD, 3.8e-3), _constant(DUAL, oD, 1.8e-3)
    row.update(R3=not r3["creeping"], R4=s38["overshoot"] <= 0.05 and d18["overshoot"] <= 0.05,
               R5=d38["rms_after"] < s38["rms_after"])
    sine = {}
    for drive, path, o in (("single", SINGLE, oS), ("dual", DUAL, oD)):
        from ..compiled import default_engine, simulate
        from ..diagram import load_diagram

        d = load_diagram(path, {**o, "command.shape": "sine", FEED_SPEED: 2.5e-3, "command.period": 4.0})
        res = simulate(d, stop=8.0, output_interval=1e-3, record=["screw.v_table", "command.v_ref"],
                       engine=default_engine())
        sine[drive] = sine_feed(res, 2.5e-3, 4.0).fluct_rms
    row.update(R6=sine["dual"] < sine["single"], wall_s=time.perf_counter() - wall0)
    return row


def _constant(path, over, V):
    """Overshoot of the mean response and rms(v − V)/V over t ≥ 3 s of a 6 s run from rest."""
    from ..compiled import default_engine, simulate
    from ..diagram import load_diagram
    from .creep import constant_feed

    d = load_diagram(path, {**over, FEED_SPEED: V})
    res = simulate(d, stop=6.0, output_interval=2e-4, record=["screw.v_table"], engine=default_engine())
    m = constant_feed(res, V)
    t, v = np.asarray(res.time), np.asarray(res["screw.v_table"])
    return {"overshoot": m.overshoot, "rms_after": float(np.sqrt(np.mean((v[t >= 3.0] - V) ** 2)) / V)}


MC_FIELDS = ["sample", *SAMPLED, "vcr_single_mm_s", "f_single_hz", "vcr_dual_mm_s", "f_dual_hz",
             "R3", "R4", "R5", "R6", "wall_s", "note"]


def monte_carlo(samples: int, out: str, jobs=None, scheduler=None, seed: int = 17, log=print) -> None:
    """Append the samples not yet in `out` (CSV), one task each on the executor."""
    from ..executors import make_executor

    theta = identified()
    done = set()
    if Path(out).exists():
        with open(out, newline="") as f:
            done = {int(r["sample"]) for r in csv.DictReader(f)}
    todo = [i for i in range(samples) if i not in done]
    new = not Path(out).exists()
    with open(out, "a", newline="") as f, make_executor(jobs, scheduler) as ex:
        w = csv.DictWriter(f, MC_FIELDS, extrasaction="ignore")
        if new:
            w.writeheader()
        futs = [ex.submit(mc_sample, i, seed, theta) for i in todo]
        for k, fut in enumerate(futs):
            row = fut.result()
            w.writerow({a: (f"{b:.6g}" if isinstance(b, float) else b) for a, b in row.items()})
            f.flush()
            log(f"sample {row['sample']} ({k + 1}/{len(todo)}): V_cr {row['vcr_single_mm_s']:.3f} / "
                f"{row['vcr_dual_mm_s']:.3f} mm/s, {row['wall_s']:.0f} s")


def mc_stats(path: str) -> dict | None:
    """The Monte Carlo's numbers from its CSV rows: n, V_cr quantiles, fractions per conclusion;
    None without rows. A drive smooth at every speed its bisection tried counts its V_cr as the
    range's lower end (1.0 / 0.4 mm/s)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None

    def col(k):
        return np.array([float(r[k]) if r[k] not in ("", "nan") else np.nan for r in rows])

    vs, vd, fs, fd = col("vcr_single_mm_s"), col("vcr_dual_mm_s"), col("f_single_hz"), col("f_dual_hz")
    smooth = {}
    for v, lo, key in ((vs, 1.0, "single"), (vd, 0.4, "dual")):
        none = np.array([np.isnan(x) and f"no creeping speed between {lo:g}" in r["note"] for x, r in zip(v, rows)])
        v[none] = lo
        smooth[key] = int(none.sum())

    def q(x):
        x = x[np.isfinite(x)]
        return " / ".join(f"{v:.2f}" for v in np.percentile(x, [5, 25, 50, 75, 95])) if len(x) else "—"

    flag = {k: np.array([r[k] == "True" for r in rows]) for k in ("R3", "R4", "R5", "R6")}
    stick = (fs < MECHANISM_HZ) & (fd < MECHANISM_HZ)
    conclusions = {
        f"single V_cr by stick–slip (< {MECHANISM_HZ:g} Hz)": fs < MECHANISM_HZ,
        "dual V_cr by stick–slip": fd < MECHANISM_HZ,
        "dual below single": vd < vs,
        "R3 (dual smooth at 2.5 mm/s)": flag["R3"],
        "R4 (overshoot ≤ 5 % at single 3.8, dual 1.8)": flag["R4"],
        "R5 (dual fluctuates less at 3.8, t ≥ 3 s)": flag["R5"],
        "R6 (sine 2.5 mm/s: dual fluctuates less)": flag["R6"],
        "all of them": (vd < vs) & stick & flag["R3"] & flag["R4"] & flag["R5"] & flag["R6"],
        "all but R5": (vd < vs) & stick & flag["R3"] & flag["R4"] & flag["R6"],
    }
    flutter = []
    if rows[0].get("sigma0_A"):
        for drive, f, key in (("single", fs, "sigma0_A"), ("dual", fd, "sigma0_B")):
            s0 = col(key)
            flutter.append((drive, *[(float(np.mean(f[m] >= MECHANISM_HZ)) if m.any() else None, int(m.sum()))
                                     for m in (s0 <= 3.16e6, s0 > 3.16e6)]))
    return {"n": len(rows), "vcr": {"single": (q(vs), float(np.mean(np.abs(vs - 2.5) <= 0.1))),
                                    "dual": (q(vd), float(np.mean(np.abs(vd - 1.2) <= 0.1)))},
            "smooth": smooth, "unbracketed": int(np.isnan(vs).sum() + np.isnan(vd).sum()),
            "conclusions": {k: float(np.mean(m)) for k, m in conclusions.items()}, "flutter": flutter}


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


def mc_table(path: str) -> str:
    """The Monte Carlo's markdown tables: distributions, mechanisms, fractions per conclusion."""
    st = mc_stats(path)
    if st is None:
        return "no Monte Carlo samples yet"
    (qs, ins), (qd, ind) = st["vcr"]["single"], st["vcr"]["dual"]
    lines = [f"Monte Carlo over the tag-A ranges ({st['n']} samples; procedure: docs/plans/identification-2.md §6):", "",
             "| quantity | 5 / 25 / 50 / 75 / 95 % | |", "|---|---|---|",
             f"| V_cr single [mm/s] | {qs} | within 2.5 ± 0.1: {_pct(ins)} |",
             f"| V_cr dual [mm/s] | {qd} | within 1.2 ± 0.1: {_pct(ind)} |",
             "", f"Samples smooth at every speed tried (V_cr counted as the range's lower end, 1.0 / 0.4 mm/s): "
             f"single {st['smooth']['single']}, dual {st['smooth']['dual']}; samples without a bracket otherwise: "
             f"{st['unbracketed']}.", "", "| conclusion | holds in |", "|---|---|"]
    lines += [f"| {k} | {_pct(v)} |" for k, v in st["conclusions"].items()]
    if st["flutter"]:
        lines += ["", "| chain flutter at V_cr (f ≥ 50 Hz) | σ0 ≤ 3.16e6 N/m | σ0 > 3.16e6 N/m |", "|---|---|---|"]
        lines += [f"| {drive} (its contact's σ0) | {_pct(a)} of {na} | {_pct(b)} of {nb} |"
                  for drive, (a, na), (b, nb) in st["flutter"]]
    return "\n".join(lines)


README_BEGIN = "<!-- monte-carlo: generated by crawlerfeed uncertainty table --readme README.md -->"
README_END = "<!-- monte-carlo: end -->"


def mc_summary(path: str) -> str:
    """The front page's one Monte Carlo table, markers included: V_cr quantiles and the fraction
    of samples for which each conclusion holds."""
    st = mc_stats(path)
    if st is None:
        return f"{README_BEGIN}\n\nno Monte Carlo samples yet\n\n{README_END}\n"
    (qs, ins), (qd, ind) = st["vcr"]["single"], st["vcr"]["dual"]
    lines = [README_BEGIN, "", "| over the tag-A ranges, " + f"{st['n']} samples | 5 / 25 / 50 / 75 / 95 %, or holds in |",
             "|---|---|", f"| V_cr single [mm/s] | {qs} (2.5 ± 0.1 in {_pct(ins)}) |",
             f"| V_cr dual [mm/s] | {qd} (1.2 ± 0.1 in {_pct(ind)}) |"]
    lines += [f"| {k} | {_pct(v)} |" for k, v in st["conclusions"].items()]
    lines += ["", f"A drive that does not creep down to 1.0 / 0.4 mm/s counts that speed as its V_cr "
                  f"(single {st['smooth']['single']}, dual {st['smooth']['dual']} samples)."]
    return "\n".join(lines + ["", README_END]) + "\n"


def stored_table(path: str | Path | None = None) -> str | None:
    """mc_table of the stored Monte Carlo rows of the current identification, None without any."""
    from .identify import ROOT

    path = Path(path) if path else ROOT / MC_CSV
    return mc_table(str(path)) if path.is_file() else None


def profiles(jobs=None, scheduler=None, out=plan_file("profiles.csv"), log=print) -> None:
    """J of each unknown over 7 log-spaced values across its bounds, the others identified."""
    from ..executors import make_executor

    theta = identified()
    tasks = []
    for s, st in STAGES.items():
        for k, (lo, hi) in st["unknowns"].items():
            for v in np.geomspace(lo, hi, 7):
                th = {u: theta[u] for u in st["unknowns"]}
                th[k] = float(v)
                tasks.append((s, k, th))
    fixed = dict(FIXED, **{k: theta[k] for k in STAGES[1]["unknowns"]})
    with make_executor(jobs, scheduler) as ex, open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["stage", "parameter", "value", "J", "r_creep", "r_smooth", "r_settle", "settling_s", "c1_growth"])
        futs = [ex.submit(evaluate, s, th, fixed if s == 2 else FIXED) for s, _, th in tasks]
        for (s, k, th), fut in zip(tasks, futs):
            r = fut.result()
            w.writerow([s, k, f"{th[k]:.6g}", f"{r['J']:.6g}", f"{r['r_creep']:.4g}", f"{r['r_smooth']:.4g}",
                        f"{r['r_settle']:.4g}", r["settling_s"], r["c1_growth"]])
            f.flush()
            log(f"{k} = {th[k]:.4g}: J {r['J']:.4g}")


SENSITIVITY_STOP = 24.0  # s, the bracket runs of plans 3 and 4


def _outputs(theta: Mapping[str, float]) -> list[float]:
    """y = (V_cr single, V_cr dual [mm/s], settling single 2.6, dual 1.3 [s]) of one parameter set
    (top-level: runs in a worker; V_cr by bisection, tol 0.02 mm/s, on runs of the plan's 24 s
    bracket length: an elasticity is a difference of two brackets found the same way, so the
    length check, the mechanism and the sliding start of `critical-speed` are left out)."""
    from .axis_params import overrides
    from .critical_speed import critical_speed, run_constant_feed

    y = []
    for path, lo, hi in ((SINGLE, 1.5e-3, 4e-3), (DUAL, 0.6e-3, 2.5e-3)):
        y.append(critical_speed(path, lo, hi, 0.02e-3, overrides(path, theta), jobs=1, stop=SENSITIVITY_STOP,
                                auto_length=False, mechanism=False, sliding=False,
                                search="full").critical_speed * 1e3)   # as declared in the plan
    for path, V in ((SINGLE, 2.6e-3), (DUAL, 1.3e-3)):
        ts = run_constant_feed(path, overrides(path, theta), FEED_SPEED, V).get("settling_time")
        y.append(math.nan if ts is None else ts)
    return y


def sensitivity(jobs=None, scheduler=None, out=plan_file("sensitivity.json"), log=print) -> dict:
    """S_ij = ∂ ln y_i/∂ ln θ_j (central, ±10 %), its singular values and condition number."""
    from ..executors import make_executor

    theta = identified()
    names = [k for st in STAGES.values() for k in st["unknowns"]]
    sets = [dict(theta)] + [dict(theta, **{k: theta[k] * f}) for k in names for f in (1.1, 1 / 1.1)]
    with make_executor(jobs, scheduler) as ex:
        ys = [f.result() for f in [ex.submit(_outputs, s) for s in sets]]
    y0 = np.array(ys[0])
    S = np.zeros((len(y0), len(names)))
    for j in range(len(names)):
        up, dn = np.array(ys[1 + 2 * j]), np.array(ys[2 + 2 * j])
        S[:, j] = (np.log(up) - np.log(dn)) / (2 * math.log(1.1))
    sv = np.linalg.svd(np.nan_to_num(S), compute_uv=False)
    res = {"outputs": ["V_cr single [mm/s]", "V_cr dual [mm/s]", "settling single 2.6 [s]", "settling dual 1.3 [s]"],
           "unknowns": names, "y0": y0.tolist(), "S": S.tolist(), "singular_values": sv.tolist(),
           "condition_number": float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf,
           "runs": [{"theta": s, "y": y} for s, y in zip(sets, ys)]}
    Path(out).write_text(json.dumps(res, indent=1, default=float))
    log(json.dumps({k: res[k] for k in ("y0", "S", "singular_values", "condition_number")}, default=float))
    return res


def register(sub) -> None:
    p = sub.add_parser("uncertainty", help="profiles, sensitivity and Monte Carlo of the identified set",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("what", choices=("profiles", "sensitivity", "mc", "table"))
    p.add_argument("--samples", type=int, default=500, help="Monte Carlo samples (default 500)")
    p.add_argument("--csv", default=MC_CSV, help="Monte Carlo rows (appended)")
    p.add_argument("--jobs", type=int, default=None)
    p.add_argument("--scheduler", default=None, help="Dask scheduler address")
    p.add_argument("--readme", default=None, metavar="FILE",
                   help="table: also write the compact table between the Monte Carlo markers of FILE (README.md)")

    def run(a):
        if a.what == "profiles":
            profiles(a.jobs, a.scheduler)
        elif a.what == "sensitivity":
            sensitivity(a.jobs, a.scheduler)
        elif a.what == "mc":
            monte_carlo(a.samples, a.csv, a.jobs, a.scheduler)
        else:
            print(mc_table(a.csv))
            if a.readme:
                from .report import update_readme

                update_readme(Path(a.readme), mc_summary(a.csv), README_BEGIN, README_END)
        return 0

    p.set_defaults(func=run)
