"""The ``rotorloss`` command line: one module per subcommand.

Each subcommand module defines ``NAME``, ``HELP``, ``EXAMPLE``,
``add_arguments(parser)``, ``check(args, config, outputs) -> Resolved``
(every argument checked and every output path declared, before any work;
what it resolves - a world, a failure schedule, output targets - it returns,
leaving ``args`` as parsed), ``run(args, config, outputs, resolved) -> dict``
(the JSON result; files written into the outputs' staging area) and
``format_human(result) -> str``.

The contract (docs/input_contract.md): a bad input is one line on stderr
and exit status 2, found before any simulation or planning starts; Ctrl-C
is one line and exit status 130; outputs are written all or none; ``--json``
prints strict JSON (no NaN or Infinity: null, listed under ``non_finite``).
"""

import argparse
import contextlib
import importlib
import json
import math
import signal
import sys
import warnings

SUBCOMMANDS = ["equilibrium", "openloop", "simulate", "plan", "mission", "figures",
               "diagrams", "campaign", "live", "cache", "roa"]


# Subcommands that fly on the sensors' measurements when asked (--noise).
NOISE_COMMANDS = ("simulate", "mission", "campaign")
# Subcommands that read and fill the persistent cache (rotorloss_drake.cache)
# unless asked not to (--no-cache).
CACHE_COMMANDS = ("simulate", "plan", "mission", "figures", "campaign", "live")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def build_parser():
    parser = _Parser(
        prog="rotorloss",
        description="Fly, plan and replan for a quadrotor that has lost one, two or three rotors.",
        epilog="Example: rotorloss mission --failed 4 --failure-time 15 --json.  Inputs, limits "
               "and errors: docs/input_contract.md",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in SUBCOMMANDS:
        mod = importlib.import_module(f"{__name__}.{name}")
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP,
                           epilog=f"Example: {mod.EXAMPLE}",
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        p.add_argument("--config", metavar="FILE.yaml",
                       help="YAML file overriding any parameter (vehicle, controller, planner, "
                            "simulation, openloop, sensors; at most 1 MB, no anchors/aliases or "
                            "duplicate keys)")
        p.add_argument("--json", action="store_true",
                       help="print one strict JSON object on stdout instead of the human table "
                            "(NaN/infinity as null, listed under non_finite)")
        p.add_argument("--quiet", action="store_true",
                       help="no progress bar (it is shown only when stderr is a terminal)")
        if name in NOISE_COMMANDS:
            p.add_argument("--noise", metavar="none|default|FILE.yaml", default=None,
                           help="fly on noisy measurements (motion capture, gyro, accelerometer, "
                                "rotor-speed telemetry; docs/control.md section 10): 'default' "
                                "noise, a YAML file of sensors settings, or 'none' (the true "
                                "state)")
            p.add_argument("--noise-seed", metavar="N", type=int, default=None,
                           help="seed of the sensor noise (sensors.seed), 0 to 2^32-1")
            p.add_argument("--detector", choices=("oracle", "residual"), default=None,
                           help="failure detection (controller.detector): 'oracle' reports the "
                                "true health controller.detection_delay later (the paper's "
                                "assumption); 'residual' decides from the measured gyro, "
                                "accelerometer and rotor-speed telemetry (docs/control.md "
                                "section 11)")
        if name in CACHE_COMMANDS:
            p.add_argument("--no-cache", action="store_true",
                           help="neither read nor fill the persistent cache of LQR designs, FLY "
                                "calibrations and swing libraries (recompute them; `rotorloss "
                                "cache clear` empties it)")
        mod.add_arguments(p)
        p.set_defaults(_module=mod, _parser=p)
    return parser


def _plain(o, path: str, nulls: dict):
    """``o`` as JSON-able Python: numpy to lists and scalars, non-finite floats
    to None (their paths and values recorded in ``nulls``)."""
    import numpy as np
    if isinstance(o, dict):
        return {str(k): _plain(v, f"{path}.{k}" if path else str(k), nulls) for k, v in o.items()}
    if isinstance(o, np.ndarray):
        o = o.tolist()
    if isinstance(o, (list, tuple)):
        return [_plain(v, f"{path}[{i}]", nulls) for i, v in enumerate(o)]
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        nulls[path] = "nan" if math.isnan(o) else ("inf" if o > 0 else "-inf")
        return None
    return o


def to_json(result: dict) -> str:
    """Strict JSON of a result: no NaN/Infinity token; each value that was
    not finite is null and named in ``non_finite`` (path -> "inf"/"nan")."""
    nulls = {}
    plain = _plain(result, "", nulls)
    if nulls:
        keys = sorted(nulls)
        plain["non_finite"] = {k: nulls[k] for k in keys[:50]}
        if len(keys) > 50:
            plain["non_finite_count"] = len(keys)
    return json.dumps(plain, allow_nan=False, default=_json_default)


def _json_default(o):
    import os
    if isinstance(o, os.PathLike):
        return os.fspath(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


@contextlib.contextmanager
def _sigint_deferred():
    """Hold Ctrl-C while the outputs are moved into place and the result is
    printed, so that they are all written or none (a Ctrl-C arriving then
    comes too late to stop anything and is dropped)."""
    try:
        previous = signal.signal(signal.SIGINT, lambda *a: None)
    except ValueError:  # not the main thread: nothing to defer
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _os_message(e: OSError) -> str:
    from ..yamlio import one_line
    name = f" {one_line(e.filename, 160)}" if getattr(e, "filename", None) else ""
    return f"cannot write or read{name}: {e.strerror or one_line(e, 120)}"


def main(argv=None) -> int:
    import os

    from ..yamlio import one_line
    os.environ.setdefault("MPLBACKEND", "Agg")  # figures are files: no GUI backend
    try:
        parser = build_parser()
        args = parser.parse_args(argv)  # a usage error is SystemExit(2), one line
    except KeyboardInterrupt:
        print("rotorloss: interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    mod = args._module
    prefix = f"rotorloss {mod.NAME}"
    from ..config import load_config
    from .checks import check_numbers
    from .outputs import Outputs
    caught = []
    resolved = None
    try:
        with Outputs() as outputs, warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            check_numbers(args._parser, args)  # finite and in range, naming the option
            config = load_config(args.config)
            if mod.NAME in NOISE_COMMANDS:
                from .checks import apply_noise
                apply_noise(args, config)
                if getattr(args, "detector", None):
                    config.controller.detector = args.detector
            resolved = mod.check(args, config, outputs)  # every input, before any work
            from .. import cache
            with cache.disabled() if getattr(args, "no_cache", False) else \
                    contextlib.nullcontext():
                result = mod.run(args, config, outputs, resolved)
            text = to_json(result) if args.json else mod.format_human(result)
            with _sigint_deferred():
                outputs.commit()
                print(text, flush=True)
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted (Ctrl-C); no output written", file=sys.stderr)
        return 130
    except ValueError as e:  # ConfigError, WorldError, OutputError, bad values
        print(f"{prefix}: error: {one_line(e, 600)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (`| head`): the outputs are written
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as e:
        print(f"{prefix}: error: {_os_message(e)}", file=sys.stderr)
        return 2
    for w in {str(w.message): w for w in caught}.values():  # after success only
        print(f"{prefix}: warning: {one_line(w.message, 300)}", file=sys.stderr)
    from .viz import hold_server
    hold_server(resolved)
    return 0


if __name__ == "__main__":
    sys.exit(main())
