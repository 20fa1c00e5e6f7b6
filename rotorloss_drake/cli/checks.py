"""Typed command-line options: numbers checked for finiteness and range as
they are parsed, so that a bad value is an argparse error naming its option
(one line, exit status 2) before anything is computed."""

import argparse
import math
import types

from ..failure_cases import FailureCase
from ..yamlio import range_text, short

# Upper limits of the work one command may ask for (docs/input_contract.md).
MAX_DURATION = 600.0  # simulated time of `simulate` [s]
MAX_FAILURE_TIME = 600.0  # time of a failure in `simulate` and `mission` [s]
MAX_LAMBDA = 100.0  # speed ratio of --lambda [-]: no relaxed hover exists beyond ~10
MAX_COORDINATE = 1000.0  # |x|, |y|, z of a --start/--goal of `simulate` [m]
MAX_SEED = 2**32 - 1
MAX_RATE = 100.0  # Meshcat playback rate [-]
MAX_WAIT = 3600.0  # wait for a browser [s]


class Resolved(types.SimpleNamespace):
    """What a subcommand's ``check`` resolved from its arguments - a loaded
    world, a failure schedule, output targets, a started Meshcat server - for
    its ``run`` to use.  The parsed arguments stay as the user gave them."""


class Number:
    """An argparse ``type`` for a number (or integer) that must be finite and
    in an interval.  Parsing only converts (text that is no number is a usage
    error); :func:`check_numbers` checks the range after parsing, so a value
    out of range is an error naming the option (exit status 2, one line)."""

    def __init__(self, lo=None, hi=None, *, lo_open=False, hi_open=False, integer=False,
                 unit=""):
        self.lo, self.hi, self.lo_open, self.hi_open = lo, hi, lo_open, hi_open
        self.integer, self.unit = integer, unit
        self.__name__ = "integer" if integer else "number"  # argparse's error names it

    def __call__(self, text):
        try:
            return int(text) if self.integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{short(text)} is not {'an integer' if self.integer else 'a number'}")

    def ok(self, v) -> bool:
        lo, hi = self.lo, self.hi
        return ((self.integer or math.isfinite(v))
                and (lo is None or (v > lo if self.lo_open else v >= lo))
                and (hi is None or (v < hi if self.hi_open else v <= hi)))

    def allowed(self) -> str:
        return range_text(self.lo, self.hi, self.lo_open, self.hi_open, self.integer, False,
                          self.unit)


def number(lo=None, hi=None, **kw) -> Number:
    return Number(lo, hi, **kw)


def check_numbers(parser, args) -> None:
    """Raise ValueError naming the option for the first number argument of
    ``parser`` whose value is not finite or out of its range."""
    for action in parser._actions:  # argparse keeps no public list of them
        if not isinstance(action.type, Number):
            continue
        value = getattr(args, action.dest, None)
        if value is None or value is action.default:
            continue
        values = value if isinstance(value, (list, tuple)) else [value]
        for v in values:
            if not action.type.ok(v):
                option = max(action.option_strings, key=len)
                text = f"{v:g}" if isinstance(v, float) else short(v)
                raise ValueError(f"{option} {text}: must be {action.type.allowed()}")


def seed_type():
    return number(0, MAX_SEED, integer=True)


def rotor_case(option: str, text: str, allow_none: bool = True) -> FailureCase:
    """The FailureCase of a --failed LIST, errors naming the option."""
    try:
        case = FailureCase.of(text)
    except ValueError as e:
        raise ValueError(f"{option} {short(text)}: {e}")
    if not case.failed and not allow_none:
        raise ValueError(f"{option} {short(text)}: name the rotors that fail (1-4), e.g. 4 "
                         "or 2,4")
    return case


def apply_noise(args, config) -> None:
    """``--noise none|default|FILE`` and ``--noise-seed N`` into
    ``config.sensors`` (ValueError, one line, for a bad value or file)."""
    import dataclasses as dc

    from ..config import ConfigError
    from ..sensors.params import SensorParams
    from ..yamlio import check_types, one_line, read_yaml_text
    noise, seed = getattr(args, "noise", None), getattr(args, "noise_seed", None)
    if noise == "none":
        config.sensors = dc.replace(config.sensors, enabled=False)
    elif noise == "default":
        config.sensors = SensorParams(enabled=True, seed=config.sensors.seed)
    elif noise is not None:
        from pydrake.common.yaml import yaml_load_typed
        where = f"--noise file {one_line(noise, 160)}"
        text, raw = read_yaml_text(noise, "--noise file", ConfigError)
        raw = raw or {}
        check_types(raw, SensorParams, where, ConfigError)
        try:
            sp = yaml_load_typed(schema=SensorParams, data=text,
                                 defaults=SensorParams()) if raw else SensorParams()
        except (RuntimeError, ValueError, TypeError) as e:
            raise ConfigError(f"{where}: {one_line(str(e).splitlines()[0], 200)}")
        sp.enabled = True
        config.sensors = sp
    if seed is not None:
        if not config.sensors.enabled:
            raise ValueError(f"--noise-seed {seed} without noise: give --noise default or "
                             "--noise FILE (or sensors.enabled in the config)")
        config.sensors = dc.replace(config.sensors, seed=seed)
    try:
        config.sensors.validate()
    except ValueError as e:
        raise ValueError(f"--noise: {e}")
