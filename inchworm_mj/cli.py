"""The inchworm_mj command line: SMA inchworm crawler simulations, fits, videos and the board bridge.

The entry point loads the module of the command asked for (all of them only for the overall ``--help``), parses,
calls, and turns the project's errors into one line and an exit status.

Shared options and their parsers: :mod:`inchworm_mj.options`. Bad input ends with one line naming the field and
what is allowed, exit status 2; an incomplete installation (a shipped model file missing) with one line saying
so, exit status 1; a simulation that became non-physical, exit status 3.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Sequence

from inchworm_mj.assets import InstallationError
from inchworm_mj.errors import ConfigError, SimulationError, UsageError
from inchworm_mj.options import Parser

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
    "fit-sma": "inchworm_mj.fit.sma", "export-model": "inchworm_mj.export", "view": "inchworm_mj.viewer",
}


def build_parser(command: str | None = None) -> Parser:
    """The parser of ``command`` alone (its module imported on use), or of every command."""
    parser = Parser(prog="inchworm-mj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")
    modules = [COMMANDS[command]] if command in COMMANDS else list(dict.fromkeys(COMMANDS.values()))
    for name in modules:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser(argv[0] if argv else None).parse_args(argv)
        return int(args.func(args) or 0)
    except (UsageError, ConfigError) as exc:
        print(f"inchworm-mj: error: {exc}", file=sys.stderr)
        return 2
    except InstallationError as exc:
        print(f"inchworm-mj: {exc}", file=sys.stderr)
        return 1
    except SimulationError as exc:
        print(f"inchworm-mj: simulation error: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("\ninchworm-mj: interrupted", file=sys.stderr)
        return 130


def run() -> None:
    """The console script: :func:`main`, then the process ends at once. The interpreter's own teardown of numba's
    and matplotlib's objects would take 0.4 s more (benchmarks/bench_startup.py); by the time ``main`` returns
    every file is closed and renamed into place and every worker stopped, so nothing is lost by skipping it."""
    code = main()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (BrokenPipeError, ValueError):  # a reader that went away (``| head``), or a closed stream
            pass
    os._exit(code)


if __name__ == "__main__":
    run()
