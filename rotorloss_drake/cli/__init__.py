"""The ``rotorloss`` command line: one module per subcommand.

Each subcommand module defines ``NAME``, ``HELP``, ``EXAMPLE``,
``add_arguments(parser)``, ``run(args, config) -> dict`` (the JSON result) and
``format_human(result) -> str``.  Errors raised as ``ValueError`` become one
line on stderr and exit status 2.
"""

import argparse
import importlib
import json
import sys

from ..config import load_config

SUBCOMMANDS = ["equilibrium", "openloop", "simulate", "plan", "mission", "figures",
               "diagrams"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser():
    parser = _Parser(
        prog="rotorloss",
        description="Fly, plan and replan for a quadrotor that has lost one, two or three rotors.",
        epilog="Example: rotorloss mission --failed 4 --failure-time 15 --json",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in SUBCOMMANDS:
        mod = importlib.import_module(f"{__name__}.{name}")
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP,
                           epilog=f"Example: {mod.EXAMPLE}",
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("--config", metavar="FILE.yaml",
                       help="YAML file overriding any parameter (vehicle, controller, planner)")
        p.add_argument("--json", action="store_true",
                       help="print one JSON object on stdout instead of the human table")
        p.add_argument("--quiet", action="store_true",
                       help="no progress bar (it is shown only when stderr is a terminal)")
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def _json_default(o):
    import numpy as np
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    mod = args._module
    try:
        config = load_config(args.config)
        result = mod.run(args, config)
    except ValueError as e:
        print(f"rotorloss {mod.NAME}: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result, default=_json_default))
    else:
        print(mod.format_human(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
