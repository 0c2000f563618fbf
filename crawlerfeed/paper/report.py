"""The reproduction's reports as text: report.md, and the README's results table, generated
from the same report dict as report.json so that the two cannot disagree.

The README carries the table between the markers BEGIN and END; ``update_readme`` replaces
what lies between them (``crawlerfeed reproduce --readme docs/results.md``, the page that
carries the project's table), and
``readme_table(text)`` reads it back for the test that compares it with a report.
"""

from __future__ import annotations

from pathlib import Path

from ..atomic import write_text_files
from ..errors import UserError

BEGIN = "<!-- reproduce: generated from report.json, do not edit -->"
END = "<!-- reproduce: end -->"
VERDICT = {True: "yes", False: "**no**", None: "not computed"}


def _md_table(header, rows) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return lines


def _vcr(report: dict, drive: str) -> str:
    c = report["critical_speeds"].get(drive)
    if c is None:
        return "not computed"
    a, b = c["bracket_mm_s"]
    mech = c.get("mechanism")
    f = c.get("frequency_hz")
    how = f"; {mech} at {f:.2f} Hz" if mech and f is not None else ""
    band = c.get("flutter_band")
    if band:
        how += f"; flutter {band['from_mm_s']:.3f}–{band['to_mm_s']:.3f} mm/s"
    sub = c.get("subcritical") or {}
    if sub.get("range_mm_s"):
        how += f"; subcritical {sub['range_mm_s'][0]:.3f}–{sub['range_mm_s'][1]:.3f} mm/s"
    length = c.get("length") or {}
    if length.get("stop_s"):
        d = length.get("doubled")
        how += f"; {length['stop_s']:g} s runs" + (f", {d['stop_s']:g} s {'moves it' if d['moved'] else 'the same'}"
                                                   if d else "")
    return f"{c['critical_speed_mm_s']:.3f} mm/s (bracket {a:.3f}–{b:.3f}{how})"


def render_readme_table(report: dict) -> str:
    """The README's table: V_cr, the Hopf cross-check and one line per result R1–R6."""
    rows = [("V_cr single", _vcr(report, "single")), ("V_cr dual", _vcr(report, "dual"))]
    for drive in ("single", "dual"):
        h = report["critical_speeds"].get(drive, {}).get("hopf")
        rows.append((f"linear cross-check {drive}", h["note"] if h else "not computed"))
    lines = [BEGIN, ""] + _md_table(["", "ours"], rows) + [""]
    lines += _md_table(["#", "paper", "kind", "points agreeing", "agrees"],
                       [(r["id"], r["paper"], r["kind"], r["score"], VERDICT[r["agrees"]]) for r in report["results"]])
    return "\n".join(lines + ["", END]) + "\n"


def readme_table(text: str, begin: str = BEGIN, end: str = END) -> str:
    """The generated block of a README text between `begin` and `end` (markers included)."""
    if begin not in text or end not in text:
        raise UserError(f"the README has no generated table (markers {begin!r} ... {end!r})")
    a = text.index(begin)
    return text[a:text.index(end, a) + len(end)] + "\n"


def update_readme(path: Path, table: str, begin: str = BEGIN, end: str = END) -> None:
    """Replace the generated block between `begin` and `end` of file `path` by `table`."""
    text = Path(path).read_text()
    old = readme_table(text, begin, end)
    write_text_files({Path(path): text.replace(old, table, 1)})


def render_markdown(report: dict) -> str:
    L = ["# Reproduction of the paper's simulation results", "",
         "Crawler guide rail dual drive micro feed servo system (Science Progress 2021, "
         "doi 10.1177/00368504211031387), figures 8–23 and results R1–R6.", "",
         "R1 and R2 are **fits**: the unknowns of docs/identification.md were identified on them. "
         "R3–R6 are **predictions**. Both were declared, with their criteria, before the runs.", "",
         "## Results", ""]
    L += render_readme_table(report).splitlines()[1:-1]
    L += ["", "## Point by point", ""]
    for r in report["results"]:
        L.append(f"**{r['id']}** ({r['kind']}): {r['score']}")
        L += [f"- {VERDICT[p['agrees']]}: {p['point']}" if p["agrees"] is not None else f"- {p['point']}"
              for p in r["points"]]  # an uncomputed point says so itself
        L.append("")
    L += ["## Runs", ""]
    rows = []
    for r in report["runs"]:
        m = r["metrics"]
        fig = r["figure"] or "-"
        if m.get("status") != "ok":
            rows.append((fig, r["name"], r["command"], m.get("status"), "", "", "", "", ""))
        elif r["shape"] == "sine":
            rows.append((fig, r["name"], r["command"], "", "", "", "",
                         f"{m['fluct_rms'] * 1e3:.4f} / {m['fluct_peak_zero'] * 1e3:.4f} / "
                         f"{m['fluct_peak_away'] * 1e3:.4f}", f"{r['wall_s']:.1f}"))
        else:
            st = m["settling_time"]
            rows.append((fig, r["name"], r["command"],
                         f"{m.get('mechanism') or 'creeping' if m['creeping'] else 'smooth'} ({m['reason']}, "
                         f"{r['stop_s']:g} s)", f"{m['f_dominant']:.2f}", "-" if st is None else f"{st:.2f}",
                         f"{100 * m['overshoot']:.1f}".replace("-0.0", "0.0"), "", f"{r['wall_s']:.1f}"))
    L += _md_table(["fig", "scenario", "command", "creep", "dominant [Hz]", "settling [s]",
                    "overshoot of the mean [%]", "sine fluct rms / at reversal / elsewhere [mm/s]", "wall [s]"], rows)
    if report.get("parameters"):
        L += ["", "## Identified parameters (docs/identification.md)", ""]
        L += _md_table(["set", "parameter", "value", "tag", "source"],
                       [(c["set"], c["parameter"], c["value"], c["tag"], c["source"]) for c in report["parameters"]])
    if report.get("monte_carlo"):
        L += ["", "## Robustness to the lost Table 1 (stored Monte Carlo, `crawlerfeed uncertainty mc`)", "",
              report["monte_carlo"]]
    L += ["", f"Wall time {report['wall_s']:.1f} s on {report['jobs']} job(s).", ""]
    return "\n".join(L)
