"""Engine subcommands: run, check, info, blocks, draw (and plot, compare in cli_results).

Everything a run's options can get wrong (signal names, output formats, unwritable targets,
the experiment) is checked before the run starts.
"""

from __future__ import annotations

import json
import sys

from . import cli_options as opt
from .coupling import cli as coupling_cli
from .errors import DiagramError, UserError


# the names other subcommands import (paper, sweep)
value = opt.value
_value = value    # the name tests/test_robustness.py knows it by



def seconds(text, what):
    """A command-line time in s ('6', '1e-4', '0.1 ms'); UserError naming the option."""
    return opt.quantity(text, "s", f"--{what}")


def add_diagram_options(p):
    p.add_argument("diagram", help="the YAML diagram file")
    p.add_argument("--set", dest="sets", action="append", default=[], type=opt.set_option,
                   metavar="NODE.PARAM=VALUE",
                   help="override a parameter: a bare number is SI (command.speed=0.0025 is 2.5 mm/s), "
                        "or give the unit: command.speed='2.5 mm/s'")
    p.add_argument("--isolate-fmus", dest="isolate_fmus", action="store_const", const="on", default=None,
                   help="run every FMU node in a worker process, so that a crash inside it ends only the run "
                        "(default: FMUs from outside this project)")
    p.add_argument("--no-isolate-fmus", dest="isolate_fmus", action="store_const", const="off",
                   help="run FMU nodes in this process (faster per step) unless a node says 'isolate: true'; "
                   "a crash inside such an FMU (a segfault, abort or exit) then ends crawlerfeed itself")


def load(args, experiment=None):
    """The checked spec of the diagram named on the command line, with its --set values."""
    from .diagram.coupling import step_problems
    from .diagram import load_spec

    spec = load_spec(args.diagram, {k: opt.value(v) for k, v in args.sets}, experiment)
    if getattr(args, "isolate_fmus", None):  # an option of every fmu: node that sets none itself
        spec = spec.with_kind_options("fmu", isolate=args.isolate_fmus == "on")
    found = step_problems(spec.coupling, spec.experiment) if spec.coupling is not None else []
    if found:   # nodes' steps against this run (its --stop/--step): found by check, before a run
        raise DiagramError(found)
    return spec


def register(sub):
    p = sub.add_parser("run", help="simulate a diagram", epilog=opt.NUMBER_RULE,
                       description="Simulate a diagram with the fixed-step master (or the monolithic "
                                   "stiff reference) and write the results.")
    add_diagram_options(p)
    p.add_argument("--stop", help="stop time, e.g. 6 or '6 s'")
    p.add_argument("--step", help="communication step, e.g. 1e-4 or '0.1 ms'")
    p.add_argument("--output-interval", help="record every ..., a multiple of the step, e.g. 1e-3 or '1 ms'")
    p.add_argument("--master", choices=("gauss-seidel", "jacobi"), help="master algorithm")
    p.add_argument("--engine", choices=("python", "compiled"),
                   help="python (the reference master, default) or compiled (the C models and C master "
                        "in-process; needs a C compiler); default: the diagram's experiment engine, else python")
    p.add_argument("--reference", action="store_true",
                   help="solve the same equations as one ODE with scipy's stiff Radau solver instead")
    p.add_argument("--rtol", type=float, default=1e-8, help="--reference: relative tolerance (default 1e-8)")
    p.add_argument("--atol", type=float, default=1e-12, help="--reference: absolute tolerance (default 1e-12)")
    p.add_argument("--max-wall", metavar="TIME", help="--reference: stop the solve after this much wall time, the "
                   "rows so far written (exit 1), e.g. 600 or '10 min' (default: no limit)")
    p.add_argument("--record", help="comma-separated signals to record besides the diagram's, e.g. relative.out")
    p.add_argument("-o", "--out", "--output", dest="out", metavar="FILE.csv|.npz|.mat", help="write the result table (format by the extension)")
    p.add_argument("--plot", metavar="FILE.png", help="plot the recorded signals (png, svg, pdf, ...)")
    p.add_argument("--signals", help="with --plot: comma-separated signals to plot (default: all recorded)")
    p.add_argument("--window", metavar="T0:T1", help="with --plot: the time span to show, e.g. 2:4 or '3 s:'")
    p.add_argument("--compare", metavar="OTHER.yaml",
                   help="with --plot: also run this diagram (with the same --set, --stop, ... options) and "
                        "draw both side by side on shared axes, e.g. the single against the dual drive")
    p.add_argument("--title", help="with --plot: the figure's title (default: the diagram's description, "
                                   "its speed and the --set overrides)")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    coupling_cli.add_coupling_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="check a diagram without running it", epilog=opt.NUMBER_RULE,
                       description="Check a diagram: exit 0 when valid, 2 with every problem on stderr.")
    add_diagram_options(p)
    coupling_cli.add_stability_options(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("info", help="show nodes, ports, parameter values, connections and execution order")
    add_diagram_options(p)
    p.add_argument("--json", action="store_true", help="print it as one JSON object")
    coupling_cli.add_stability_options(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("blocks", help="list the block types with their ports and parameters")
    p.add_argument("name", nargs="?", help="show only this block type")
    p.add_argument("--json", action="store_true", help="print it as JSON")
    p.set_defaults(func=cmd_blocks)

    p = sub.add_parser("draw", help="draw the block diagram (svg, png, pdf)",
                       description="Draw a diagram as boxes with their ports, left to right along the "
                                   "signal flow, connections labelled with signal and unit.")
    add_diagram_options(p)
    p.add_argument("-o", "--out", "--output", dest="output", required=True, metavar="FILE.svg", help="the drawing (svg, png, pdf)")
    p.set_defaults(func=cmd_draw)

    from . import cli_results

    cli_results.register(sub)


def _run_options(args, spec):
    """The spec to run (with --record) after every option is checked, before any run."""
    if args.signals and not args.plot:
        raise UserError("--signals chooses what --plot draws: add --plot FILE.png (or record more with --record)")
    if args.window and not args.plot:
        raise UserError("--window limits what --plot draws: add --plot FILE.png")
    if getattr(args, "title", None) and not args.plot:
        raise UserError("--title names what --plot draws: add --plot FILE.png")
    extra = opt.signal_list(args.record)
    if extra:
        spec = spec.with_record(list(dict.fromkeys([*spec.record, *extra])))
    unknown = [s for s in opt.signal_list(args.signals) if s not in spec.record]
    if unknown:
        from .diagram import nearest

        hints = "; ".join(f"{s!r}" + nearest(s, spec.record) for s in unknown)
        raise UserError(f"--signals: not recorded: {hints}; recorded: {', '.join(spec.record)} "
                        "(record more with --record)")
    if args.out:
        opt.check_result_path(args.out)
    if args.plot:
        opt.check_plot_path(args.plot)
    _check_window(opt.window(args.window), spec.experiment)
    return spec


def _check_window(window, experiment) -> None:
    """--window must show some of the run (known before it starts)."""
    if window is None:
        return
    t0, t1 = window
    if t0 > experiment.stop + 1e-12 or (t1 is not None and t1 < experiment.start - 1e-12):
        raise UserError(f"--window {t0:g}:{'' if t1 is None else f'{t1:g}'}: outside the run "
                        f"({experiment.start:g} s to {experiment.stop:g} s); give --stop or another window")


def cmd_run(args) -> int:
    from .labels import fill_units
    from .compiled import SimulationError
    from .interrupts import deferred
    from .master import SimulationInterrupted
    from . import result_stream

    times = {"stop": opt.quantity(args.stop, "s", "--stop"), "step": opt.quantity(args.step, "s", "--step"),
             "output_interval": opt.quantity(args.output_interval, "s", "--output-interval")}
    window = opt.window(args.window)
    spec = load(args, {**times, "master": args.master, "engine": args.engine})
    spec = _run_options(args, spec)
    if args.plot and not (args.signals or spec.record):
        raise UserError(f"--plot {args.plot}: nothing to plot (the diagram records no signals)")
    other = _compared(args, times, spec)
    status, message = 0, None
    with result_stream.streaming(_stream(args, spec)) as stream:  # --out written as the run goes
        try:
            result = _simulate(args, spec)
        except SimulationInterrupted as exc:  # SIGINT/SIGTERM: the rows so far, then 130/143
            result, status = exc.result, exc.interrupt.exit_code
            message = f"crawlerfeed: {exc}" + (f", written to {args.out}" if args.out else "")
        except SimulationError as exc:
            result, status = exc.result, 1
            print(f"crawlerfeed: {exc}", file=sys.stderr)
        fill_units(result, spec)
        if result.meta.get("status") == "stopped":  # a normal end asked for by a block (an FMU)
            print(f"crawlerfeed: {result.meta['reason']}", file=sys.stderr)
        with deferred():  # a signal now must not cut the files in half
            if args.out:
                result_stream.write_result(result, args.out, stream)
    with deferred():
        if args.plot and len(result.time):
            from .api import plot

            names = opt.signal_list(args.signals) or result.names
            if other is None:
                plot(result, names, args.plot, window=window, spec=spec, title=args.title or "",
                     overrides=dict(args.sets))
            else:
                _plot_pair(args, (spec, result), other, names, window)
    _summary(args, spec, result, quiet=message is not None)
    if message is not None:
        print(message, file=sys.stderr)
    return status


def _stream(args, spec):
    """The --out file written while the run computes it (crawlerfeed.result_stream), or None."""
    if not args.out or args.reference:
        return None
    from .labels import signal_units
    from .result_stream import ResultStream

    return ResultStream(args.out, signal_units(spec))


def _compared(args, times, spec):
    """(spec, result) of the --compare diagram, checked before the main run and run after
    it; None without --compare."""
    if not getattr(args, "compare", None):
        return None
    if not args.plot:
        raise UserError("--compare draws a second run beside the first: add --plot FILE.png")
    from .diagram import load_spec

    other = load_spec(args.compare, {k: opt.value(v) for k, v in args.sets},
                      {**times, "master": args.master, "engine": args.engine})
    wanted = opt.signal_list(args.signals) or list(spec.record)
    other = other.with_record(list(dict.fromkeys([*other.record, *wanted])))  # the nearest names if wrong
    return other


def _plot_pair(args, first, other_spec, names, window) -> None:
    """Run the --compare diagram and draw both side by side (shared axes)."""
    from .api import plot, run_title
    from .labels import fill_units

    spec, result = first
    other = _simulate(args, other_spec)
    fill_units(other, other_spec)
    overrides = dict(args.sets)
    plot([(run_title(spec), result), (run_title(other_spec), other)], names, args.plot, window=window, spec=spec,
         # the columns carry each run's title; above them only what both share (a blank: no title)
         title=args.title or ("--set " + ", ".join(f"{k}={v}" for k, v in overrides.items()) if overrides else " "),
         side_by_side=True)


def _simulate(args, spec):
    if args.reference:
        from .reference import simulate_reference

        return simulate_reference(spec, rtol=args.rtol, atol=args.atol, progress=not args.quiet,
                                  max_wall=opt.quantity(args.max_wall, "s", "--max-wall"))
    from .compiled import simulate
    from .diagram import plan

    diagram = plan(spec)   # once: the stability warning and the run share its blocks
    return simulate(diagram, progress=not args.quiet, coupling=coupling_cli.run_coupling(args, spec, diagram))


def _summary(args, spec, result, quiet: bool = False) -> None:
    summary = {"diagram": str(spec.path), "steps": result.meta["steps"], "stop": result.meta["stop"],
               "step": None if args.reference else spec.experiment.step,
               "master": "reference" if args.reference else result.meta["master"],
               "engine": "reference" if args.reference else result.meta["engine"],
               "wall_s": round(result.meta["wall_s"], 6), "status": result.meta["status"],
               "out": args.out, "plot": args.plot, "final": result.final()}
    if result.meta.get("coupling"):
        summary.update(coupling=result.meta["coupling"], extrapolation=result.meta["extrapolation"],
                       iterations=result.meta["iterations"], bonds=result.meta["bonds"])
    if result.meta.get("adaptive"):
        summary["adaptive"] = result.meta["adaptive"]
    if args.json:
        print(json.dumps(_finite_or_null(summary), allow_nan=False))
    elif not quiet:
        print(f"{summary['steps']} steps to t = {summary['stop']:g} s in {summary['wall_s']:.3f} s wall"
              + (f"; results in {args.out}" if args.out else "") + (f"; plot in {args.plot}" if args.plot else ""))


def _finite_or_null(value):
    """JSON has no NaN or Infinity: non-finite numbers become null."""
    import math

    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(v) for v in value]
    return value


def cmd_check(args) -> int:
    """The spec's checks, then every block built once (its own parameter checks)."""
    from .diagram import plan

    try:
        spec = load(args)
        plan(spec)
    except DiagramError as exc:
        for line in exc.lines():
            print(line, file=sys.stderr)
        return 2
    print(f"{spec.path}: ok ({len(spec.components)} nodes, {len(spec.connections)} connections)")
    if args.stability:
        from .coupling.report import lines

        for line in lines(coupling_cli.stability(args, spec, seconds)):
            print(line)
    return 0


def cmd_info(args) -> int:
    """The spec as text or JSON: nothing is built."""
    from .cli_describe import describe_spec, print_spec
    from .coupling.report import lines

    spec = load(args)
    info = describe_spec(spec)
    info["coupling"] = coupling_cli.describe(spec)
    if args.stability:
        info["stability"] = coupling_cli.stability(args, spec, seconds)

    def printer(d):
        print_spec(d)
        for line in coupling_cli.describe_lines(d["coupling"]) + (lines(d["stability"]) if "stability" in d else []):
            print(line)

    return _emit(info, args.json, printer)


def _emit(info: dict, as_json: bool, printer) -> int:
    """Print `info` as JSON or through its text printer."""
    if as_json:
        print(json.dumps(info, indent=1))
    else:
        printer(info)
    return 0


def cmd_blocks(args) -> int:
    from .cli_describe import describe_types, print_types
    from .registry import block_types

    types = block_types()
    if args.name and args.name not in types:
        from .diagram import nearest

        raise UserError(f"no block type {args.name!r}" + nearest(args.name, types))
    return _emit(describe_types([args.name] if args.name else sorted(types)), args.json, print_types)


def cmd_draw(args) -> int:
    from .draw import draw_diagram

    opt.check_plot_path(args.output, "-o")
    spec = load(args)
    path = draw_diagram(spec, args.output)
    print(f"drawing of {len(spec.components)} nodes and {len(spec.connections)} connections in {path}")
    return 0
