"""The inchworm_mj command line: SMA inchworm crawler simulations, fits, videos and the board bridge.

The entry point loads the module of the command asked for (all of them only for the overall ``--help``), parses,
calls (each command runs the Python API, :mod:`inchworm_mj.api`, and adds its files and printout), and turns the
project's errors into one line and an exit status.

Shared options and their parsers: :mod:`inchworm_mj.options`. Bad input ends with one line naming the field and
what is allowed, exit status 2; an incomplete installation (a shipped model file missing) with one line saying
so, exit status 1; a simulation that became non-physical, exit status 3; Ctrl-C 130, SIGTERM 143; anything else
one line naming the command and the error, exit status 1. A command's files appear together or not at all
(:func:`inchworm_mj.outputs.staged`).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import sys
import traceback
from typing import Sequence

from inchworm_mj import api, outputs
from inchworm_mj.core.assets import InstallationError
from inchworm_mj.core.errors import ConfigError, SimulationError, Terminated, UsageError
from inchworm_mj.options import Parser, close_progress_bars

# every subcommand and the module that registers it (``register(subparsers)``), in the order of the help
COMMANDS = {
    "simulate": "inchworm_mj.experiments.surfaces", "compare-surfaces": "inchworm_mj.experiments.surfaces",
    "render": "inchworm_mj.render", "filmstrip": "inchworm_mj.render",
    "tribometer": "inchworm_mj.fit.commands", "tune-friction": "inchworm_mj.fit.commands",
    "sweep-friction": "inchworm_mj.fit.commands", "bridge": "inchworm_mj.bridge.cli",
    "tune-pid": "inchworm_mj.experiments.response", "response": "inchworm_mj.experiments.response",
    "optimize-gait": "inchworm_mj.experiments.gait", "uncertainty": "inchworm_mj.uncertainty.commands",
    "track": "inchworm_mj.tracking.commands",
    "bench-test": "inchworm_mj.experiments.bench",
    "compare-assembly": "inchworm_mj.experiments.assembly", "compare-models": "inchworm_mj.experiments.models",
    "fit-sma": "inchworm_mj.fit.sma", "export-model": "inchworm_mj.export", "plugin-path": "inchworm_mj.export",
    "view": "inchworm_mj.viewer",
}


def build_parser(command: str | None = None) -> Parser:
    """The parser of ``command`` alone (its module imported on use), or of every command."""
    parser = Parser(prog="inchworm-mj", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="on an error, show the traceback too (anywhere in "
                                                              "the command line)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")
    modules = [COMMANDS[command]] if command in COMMANDS else list(dict.fromkeys(COMMANDS.values()))
    for name in modules:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default: the process's), run the command, and return its exit status; every error becomes
    one line on stderr (``--debug`` anywhere: the traceback too)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    command = argv[0] if argv else "inchworm-mj"
    try:
        args = build_parser(argv[0] if argv else None).parse_args(argv)
        files = getattr(args, "out_files", None)
        with api.command_line(), outputs.staged(args.out, files, args.clean) if files else contextlib.nullcontext():
            return int(args.func(args) or 0)
    except (UsageError, ConfigError) as exc:
        return _fail(f"error: {exc}", 2, debug)
    except InstallationError as exc:
        return _fail(str(exc), 1, debug)
    except SimulationError as exc:
        return _fail(f"simulation error: {exc}", 3, debug)
    except Terminated:
        return _fail("terminated", 143, debug)
    except KeyboardInterrupt:
        return _fail("interrupted", 130, debug)
    except OSError as exc:  # a file that could not be written or read after the checks (a full disk, ...)
        where = f" {exc.filename!r}" if exc.filename else ""
        return _fail(f"{command}: cannot use{where} ({exc.strerror or exc})", 1, debug)
    except Exception as exc:  # noqa: BLE001 - the last guard: one line, never a bare traceback
        return _fail(f"{command}: internal error: {type(exc).__name__}: {exc} (run with --debug for the "
                     f"traceback, and please report it)", 1, debug)


def _fail(message: str, status: int, debug: bool) -> int:
    """Print the one line of an error (after ending any progress bar's line, and the terminal's ^C) and return
    ``status``."""
    close_progress_bars()
    if debug:
        traceback.print_exc()
    fresh_line = "\n" if status in (130, 143) and sys.stderr.isatty() else ""
    print(f"{fresh_line}inchworm-mj: {message}", file=sys.stderr)
    return status


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def run() -> None:
    """The console script: :func:`main` (SIGTERM taken like Ctrl-C), then the process ends at once. The
    interpreter's own teardown of matplotlib's and the other libraries' objects takes time
    (benchmarks/bench_startup.py); by the time ``main`` returns every file is closed and renamed into place and
    every worker stopped, so nothing is lost by skipping it."""
    signal.signal(signal.SIGTERM, _terminate)
    code = main()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, ValueError):  # a reader that went away (``| head``), or a closed stream
            pass
    os._exit(code)


if __name__ == "__main__":
    run()
