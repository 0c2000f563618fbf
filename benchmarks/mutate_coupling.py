"""One-line mutations of crawlerfeed/coupling (the kernel's coupled strategies, and the
compiled engine's explicit coupling fmus/c/cf_explicit.c), each run
against the coupling tests: a mutant the tests do not fail on ("survived") is a defect they
would miss. Not part of the test suite (minutes per mutant on a loaded machine):

    python benchmarks/mutate_coupling.py [--only NAME] [--list]

Each mutant is applied in place (the file is checked to be unmodified first, and restored
in a finally clause), then the kill set runs with -x. The result table lists every mutant as
killed (with the first failing test) or survived; SURVIVORS below gives the reason for each
mutant that is expected to survive.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KILL_SET = ["tests/test_compiled_coupling.py", "tests/test_coupling.py", "tests/test_coupling_multirate.py", "tests/test_coupling_stability.py",
            "tests/test_kernel.py", "tests/test_adaptive.py"]

# name: (file, the exact text, its mutation)
MUTANTS = {
    "slow node steps h, not m h": ("crawlerfeed/coupling/explicit.py", "b.do_step(t, m * h)", "b.do_step(t, h)"),
    "hold ignored across rates": ("crawlerfeed/coupling/network.py",
                                  'if self.rates[s] != self.rates[d] and coupling.rate_transition == "hold":',
                                  "if False:"),
    "exact-restore check removed": ("crawlerfeed/coupling/network.py",
                                    "if any(not (a == c or abs(a - c) <= 1e-12 * max(abs(a), abs(c))) "
                                    "for a, c in zip(first, again)):", "if False:"),
    "iterative map ignores the coupling": ("crawlerfeed/coupling/stability.py",
                                           "Phi = P + Q @ np.linalg.solve(np.eye(m) - T, R)", "Phi = P"),
    "refresh of feedthrough nodes dropped (GS)": ("crawlerfeed/coupling/explicit.py",
                                                  "            if self.refresh[i]:\n",
                                                  "            if False:\n"),
    "slow feedthrough refreshed at k + 1": ("crawlerfeed/coupling/explicit.py",
                                            "u[L.input] = point(L, k + m)", "u[L.input] = point(L, k + 1)"),
    "Jacobi refresh dropped": ("crawlerfeed/coupling/explicit.py",
                               "if net.feedthrough[i] and (rates[i] == 1 or self.refresh[i]):", "if False:"),
    "extrapolation order ignored": ("crawlerfeed/coupling/network.py", "        if L.order == 0:\n"
                                    "            v = self.blocks[L.src].y[L.port]\n        else:",
                                    "        if True:\n            v = self.blocks[L.src].y[L.port]\n        else:"),
    "mean over the step taken at its start": ("crawlerfeed/coupling/extrapolation.py",
                                              "(basis(nodes, j, a) + 4.0 * basis(nodes, j, m) + basis(nodes, j, b)) / 6.0",
                                              "basis(nodes, j, a)"),
    "C: slow node steps h, not m h": ("fmus/c/cf_explicit.c", "step_node(x->c, i, t, (double)m * h)",
                                      "step_node(x->c, i, t, h)"),
    "C: refresh of feedthrough nodes dropped (GS)": ("fmus/c/cf_explicit.c", "if (x->refresh[i] && cfx_refresh(",
                                                     "if (0 && cfx_refresh("),
    "C: Jacobi refresh dropped": ("fmus/c/cf_explicit.c", "if (k % m || !x->feedthrough[i] || !(m == 1 || x->refresh[i]))",
                                  "if (1)"),
    "C: history holds one value": ("fmus/c/cf_explicit.c", "if (x->hcount[i] < CFX_DEPTH) x->hcount[i]++;",
                                   "x->hcount[i] = 1;"),
    "C: weights computed once per link": ("fmus/c/cf_explicit.c", "    if (!same) {", "    if (m->nkey == 0) {"),
    "C: extrapolation order ignored": ("fmus/c/cf_explicit.c", "if (l->order == 0) return src->y[l->port];",
                                       "return src->y[l->port];"),
    "energy: flow side uses the effort's held value": ("crawlerfeed/coupling/energy.py",
                                                      "E[1] += h * held[le.index] * 0.5 * (f0 + f)",
                                                      "E[1] += h * held[lf.index] * 0.5 * (f0 + f)"),
    "energy: rectangle instead of trapezoid": ("crawlerfeed/coupling/energy.py",
                                              "E[0] += h * held[lf.index] * 0.5 * (e0 + e)",
                                              "E[0] += h * held[lf.index] * e"),
    "iteration accepts without checking": ("crawlerfeed/coupling/iterative.py",
                                           "if bad.max() <= c.tolerance:", "if True:"),
    "Aitken factor sign flipped": ("crawlerfeed/coupling/iterative.py",
                                   "self.omega = -self.omega * float(self.last @ d) / dd",
                                   "self.omega = self.omega * float(self.last @ d) / dd"),
    "iterative restore skipped": ("crawlerfeed/coupling/iterative.py",
                                  "            if it:\n                net.restore(saved)\n",
                                  "            if False:\n                net.restore(saved)\n"),
    "hyperperiod check dropped": ("crawlerfeed/run/coupled.py", "if exp.steps % self.net.hyperperiod:",
                                  "if False:"),
    "adaptive: rejected step kept": ("crawlerfeed/run/adaptive.py", "                net.restore(saved)\n",
                                     "                pass\n"),
}

# mutants expected to survive, with the reason (none at present: the last full run killed all 16, and
# the six C mutants and the Simpson text of 'mean over the step' were killed when added;
# the first four are those the coupling tests once missed)
SURVIVORS: dict[str, str] = {}


def run(name: str, file: str, old: str, new: str) -> tuple[str, str]:
    path = ROOT / file
    dirty = subprocess.run(["git", "diff", "--quiet", "--", file], cwd=ROOT).returncode
    if dirty:
        raise SystemExit(f"{file} has uncommitted changes: commit them before mutating")
    text = path.read_text()
    if text.count(old) != 1:
        return "stale", f"the text to mutate occurs {text.count(old)} times in {file}"
    try:
        path.write_text(text.replace(old, new))
        proc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *KILL_SET],
                              cwd=ROOT, capture_output=True, text=True)
    finally:
        path.write_text(text)
    failed = [ln.split(" ")[1] for ln in proc.stdout.splitlines() if ln.startswith("FAILED")]
    return ("killed", failed[0] if failed else "(error)") if proc.returncode else ("survived",
                                                                                 SURVIVORS.get(name, "NO REASON"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="run the mutants whose name contains this")
    ap.add_argument("--list", action="store_true", help="list the mutants")
    args = ap.parse_args()
    chosen = {k: v for k, v in MUTANTS.items() if not args.only or args.only in k}
    if args.list:
        print("\n".join(chosen))
        return
    counts = {}
    for name, (file, old, new) in chosen.items():
        verdict, detail = run(name, file, old, new)
        counts[verdict] = counts.get(verdict, 0) + 1
        print(f"{verdict:8s} {name}: {detail}", flush=True)
    print(", ".join(f"{n} {v}" for v, n in sorted(counts.items())))


if __name__ == "__main__":
    main()
