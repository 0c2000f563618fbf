"""The command line: `crawlerfeed SUBCOMMAND ...`. Each subcommand lives in a module exposing
`register(subparsers)`: the engine's own (run, check, info, blocks) and those registered
under the entry point group crawlerfeed.commands (the paper's analyses, FMU export); a user
mistake is printed without a traceback (exit 2)."""

from __future__ import annotations

import argparse
import os
import sys

from . import __version__, cli_engine, cli_options, plugins
from .errors import UserError


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command; with `command` one of the engine's own (run, check, ...),
    of the engine's commands only: registering the plug-ins' commands imports their modules
    (the paper's analyses, the FMU tools: 0.05-0.1 s of a command's start) for nothing."""
    parser = argparse.ArgumentParser(
        prog="crawlerfeed",
        description="Co-simulation of the crawler guide rail dual drive micro feed servo system.",
        epilog=cli_options.NUMBER_RULE,
    )
    parser.add_argument("--version", action="version", version=f"crawlerfeed {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    cli_engine.register(sub)
    if command is not None and command in sub.choices:
        return parser
    for name in plugins.names(plugins.COMMANDS):
        plugins.get(plugins.COMMANDS, name)(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from .interrupts import as_interrupted, install

    words = sys.argv[1:] if argv is None else argv
    # the command first (`crawlerfeed -h run` shows the top-level help: every command)
    parser = build_parser(words[0] if words and not words[0].startswith("-") else None)
    args = parser.parse_args(argv)
    if argv is None:  # the console script: SIGTERM stops a run like Ctrl-C does
        install()
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"crawlerfeed: {exc}" if "\n" not in str(exc) else str(exc), file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head and closed early
        sys.stderr.close()
        return 0
    except KeyboardInterrupt as exc:
        stop = as_interrupted(exc)
        print(f"crawlerfeed: {'interrupted' if stop.name == 'SIGINT' else 'terminated'} ({stop.name})",
              file=sys.stderr)
        return stop.exit_code
    except Exception as exc:  # noqa: BLE001 - the last line of defence: one line, never a traceback
        if os.environ.get("CRAWLERFEED_DEBUG"):
            raise
        return _unexpected(exc, sys.argv[1:] if argv is None else argv)


def _unexpected(exc: BaseException, argv: list[str]) -> int:
    """An error the code did not foresee: one line naming the command and its input files,
    and how to report it (CRAWLERFEED_DEBUG=1 shows the traceback)."""
    inputs = [a for a in argv if os.path.exists(a)]
    text = str(exc).splitlines()[0][:300] if str(exc) else ""
    print(f"crawlerfeed: internal error ({type(exc).__name__}{': ' + text if text else ''}) on "
          f"{' '.join(inputs) or 'crawlerfeed ' + ' '.join(argv)[:200]}; this is a bug in crawlerfeed, not in "
          "your input: please report it with that input (CRAWLERFEED_DEBUG=1 shows the traceback)",
          file=sys.stderr)
    return 1


def entry_point() -> None:
    """The console script: main(), then exit past binaries that are unsafe at a normal exit
    (a node kind's unsafe_at_exit(), e.g. PythonFMU's FMUs), once all output is flushed."""
    rc = main()
    kinds = list(plugins.loaded(plugins.NODE_KINDS).values())
    for kind in kinds:
        getattr(kind, "before_exit", lambda: None)()
    if any(getattr(kind, "unsafe_at_exit", lambda: [])() for kind in kinds):
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(rc)
    sys.exit(rc)


if __name__ == "__main__":
    entry_point()
