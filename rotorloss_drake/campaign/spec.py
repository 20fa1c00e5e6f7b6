"""The campaign spec: a YAML file read into dataclasses, checked to one-line errors.

A spec says how many cases to fly and what to vary::

    cases: 2000
    seed: 1
    duration: 10.0          # simulated seconds after the failure
    sampler: random         # or grid
    factors:
      failed: [[1], [2], [3], [4], [1, 3], [2, 4]]
      failure_time: [0.0, 0.3]
      speed: [0.0, 3.0]
      heading_deg: [0.0, 360.0]
      detection_delay: [0.05, 0.2]
      mass_scale: [0.9, 1.1]

Every range is ``[lo, hi]`` (or ``[value]`` for a fixed value); a factor left
out keeps its default (a fixed value: the nominal vehicle, hover, the
configuration's detection delay).  The file is read by the project's strict
YAML reader (:mod:`rotorloss_drake.yamlio`: size cap, no aliases or
duplicate keys), its keys and types checked against :class:`CampaignSpec`
(an unknown key is an error naming it), and its text loaded with Drake's
``yaml_load_typed``.  :func:`~rotorloss_drake.campaign.load.load_campaign`
then checks every value and resolves the configuration and worlds the
spec names; every problem is a :class:`SpecError` of one line.
"""

import dataclasses as dc
import hashlib
import json
import os
from typing import Dict, List

from ..failure_cases import FailureCase, adjacent_refusal
from ..planning.world import WORLDS_DIR, packaged_worlds
from ..yamlio import is_finite, is_integer, one_line, short

SAMPLERS = ("random", "grid")

MAX_CASES = 1_000_000
MAX_DURATION = 600.0  # [s] simulated after the failure
MAX_SEED = 2**63 - 1


class SpecError(ValueError):
    """A campaign spec that cannot be used (one line, naming the key)."""


def _f(*v):
    return dc.field(default_factory=lambda: list(v))


@dc.dataclass
class Factors:
    """What varies from case to case.  Ranges are ``[lo, hi]`` (uniform for
    the random sampler, ``grid_levels`` even steps for the grid) or
    ``[value]``; ``failed`` and ``world`` are lists of choices (uniform)."""

    # Rotor sets that fail, e.g. [[4], [2, 4]] (one, two opposing or three rotors);
    # single flights may list [] (no loss: a healthy flight, for false alarms).
    failed: list[list[int]] = dc.field(default_factory=lambda: [[4]])
    # Time from the start of the case's flight to the failure [s].  The flight
    # starts in trimmed cruise at ``speed``; keep this short (the four-rotor
    # controller brakes toward its own cruise limit meanwhile).
    failure_time: List[float] = _f(0.1)
    # Cruise speed at the start of the flight [m/s] (the state the failure hits).
    speed: List[float] = _f(0.0)
    # Direction of travel in W, from +x toward +y [deg] (the body keeps the
    # controller's yaw, so this is also the direction relative to rotor 1's arm).
    heading_deg: List[float] = _f(0.0)
    # How the flight cruises before the loss: "brake" (the four-rotor loop
    # holds the point the cruise reaches at the failure time, so it brakes
    # from the trimmed cruise at once) or "steady" (it flies on at ``speed``
    # along ``heading_deg`` - its cruise limit raised to the case's speed -
    # and the set-point freezes where the loss is detected).  Choices, uniform.
    cruise: List[str] = _f("brake")
    # Failure detection delay [s]; left out: controller.detection_delay.
    detection_delay: List[float] = dc.field(default_factory=list)
    # Vehicle uncertainty the controllers do not know about (their design
    # keeps the nominal vehicle): scale of mass, of Jxx/Jyy/Jzz, of k_thrust [-].
    mass_scale: List[float] = _f(1.0)
    inertia_scale: List[float] = _f(1.0)
    thrust_coefficient_scale: List[float] = _f(1.0)
    # Magnitude of an initial body-rate perturbation [rad/s], about an axis
    # drawn uniformly on the sphere (per case), added to the cruise state.
    body_rate: List[float] = _f(0.0)
    # Altitude of the flight [m].
    altitude: List[float] = _f(3.0)
    # Missions only: the worlds (built-in names or YAML paths; empty: ``world``),
    # the planner seed of the route, and where along the route the rotors fail
    # (0: 2 s after take-off, 1: at the route's end).
    world: List[str] = dc.field(default_factory=list)
    route_seed: List[int] = _f(0, 999)
    route_fraction: List[float] = _f(0.0, 1.0)
    # Missions only: how many moving obstacles (random shuttles crossing the
    # start-goal line, rotorloss_drake.planning.movers.random_movers) are added
    # to the world, [lo, hi] or [n]; empty: none.  Each one's speed is uniform
    # in mover_speed [m/s].
    movers: List[int] = dc.field(default_factory=list)
    # Missions only: what a damaged vehicle does (mission.on_loss.ON_LOSS:
    # station, goal, continue, land), choices, uniform; empty: the world's
    # default (its station if it has one, else the goal).
    on_loss: List[str] = dc.field(default_factory=list)
    mover_speed: List[float] = _f(0.3, 1.0)
    # Single flights: the effectiveness the ``failed`` rotors keep after the
    # failure [-] (0: the propeller lost; 0 < h < 1: a weak rotor, declared
    # lost below the detector's h*, else flown on four rotors).
    health: List[float] = _f(0.0)
    # Staged losses (choices, uniform): with true, one more rotor fails
    # ``stage_delay`` after the first set, chosen per case among the rotors
    # whose loss the controllers fly - the opposite rotor after a single one
    # (two opposing lost), either remaining rotor after an opposing pair
    # (three lost).  Single flights then fly ``duration`` after the second loss.
    staged: List[bool] = _f(False)
    # Time from the first loss to the second [s] (staged cases only).
    stage_delay: List[float] = _f(10.0, 30.0)


@dc.dataclass
class Recovery:
    """What counts as recovered (see :mod:`rotorloss_drake.campaign.outcome`)."""

    # The position error must stay within simulate.ERROR_BAND_M (0.3 m) of the
    # hold point over at least this final part of the flight [s].
    settle_window: float = 1.0
    # Cases without position control (three rotors lost): recovered when the
    # vehicle has not touched the ground, has lost less than this altitude
    # since the failure [m], and descends no faster than
    # planner.safe_touchdown_speed at the end.
    max_altitude_loss: float = 1.0


@dc.dataclass
class CampaignSpec:
    """A fault campaign: ``cases`` sampled cases of ``factors``."""

    # Number of cases [-] (ids 0 .. cases-1).  Not part of the spec's hash:
    # raising it extends a finished campaign in the same directory.
    cases: int = 0
    # Seed of the campaign; case i's parameters derive from (seed, i) alone.
    seed: int = 0
    # Simulated time after the failure [s] (single flights).
    duration: float = 10.0
    # "random" (uniform draws) or "grid" (every combination of the choices
    # and of grid_levels even steps over each range; case i is grid point i).
    sampler: str = "random"
    grid_levels: int = 3
    # Fly whole missions (route, failure, replan, goal) instead of single flights.
    mission: bool = False
    # Mission world: a built-in name (default, field_a, field_b) or a YAML path
    # (relative to the spec file).
    world: str = "default"
    # Configuration file (relative to the spec file); empty: the defaults.
    config: str = ""
    recovery: Recovery = dc.field(default_factory=Recovery)
    factors: Factors = dc.field(default_factory=Factors)


# -- factor kinds ----------------------------------------------------------------
# (lo, hi, unit) of each range factor; heading may wrap.
RANGES = {
    "failure_time": (0.0, 600.0, "s"),
    "speed": (0.0, 20.0, "m/s"),
    "heading_deg": (-720.0, 720.0, "deg"),
    "detection_delay": (0.0, 10.0, "s"),
    "mass_scale": (0.1, 10.0, ""),
    "inertia_scale": (0.1, 10.0, ""),
    "thrust_coefficient_scale": (0.1, 10.0, ""),
    "body_rate": (0.0, 50.0, "rad/s"),
    "altitude": (0.5, 1000.0, "m"),
    "route_fraction": (0.0, 1.0, ""),
    "route_seed": (0, 2**32 - 1, ""),
    "movers": (0, 10, ""),
    "mover_speed": (0.0, 10.0, "m/s"),
    "stage_delay": (0.0, 600.0, "s"),
    "health": (0.0, 0.99, ""),
}
INTEGER_RANGES = ("route_seed", "movers")
# Factors of single flights only, and of missions only.
FLIGHT_ONLY = ("failure_time", "speed", "heading_deg", "mass_scale", "inertia_scale",
               "thrust_coefficient_scale", "body_rate", "altitude", "cruise", "health")
CRUISE_MODES = ("brake", "steady")
# Factors added after campaigns were recorded: left out of the spec's hash
# while they keep their default, so the recorded campaigns still resume.
LATER_FACTORS = {"cruise": ["brake"], "on_loss": [], "staged": [False],
                 "stage_delay": [10.0, 30.0], "health": [0.0]}
# Configuration fields added after campaigns were recorded, with the YAML of
# the value that flies as the code before them did: their line is left out
# of the configuration's hash while it holds that value (the default, or for
# a lever on by default such as flown_candidate_sectors, its off value: the
# default then hashes anew, as it flies anew).
LATER_CONFIG = {("planner", "mover_reversal"): "false",
                ("planner", "flown_candidates_blocked"): "0",
                ("planner", "flown_candidate_sectors"): "1",
                ("planner", "delta"): "simulated",
                ("planner", "certified_calibration_time"): "40.0",
                ("planner", "replan_unsettled_after"): "3.0",
                ("planner", "mover_reversal_horizon"): "10.0",
                ("planner", "replan_waits"): "[]",
                ("planner", "mover_turns"): "false",
                ("planner", "transition_flown_evasion"): "false",
                ("planner", "hold_out_of_lanes"): "false",
                ("planner", "flown_exposure"): "false",
                # Batched FLY-library flights agree with the flights one by
                # one to round-off: the default flies as the code before did.
                ("simulation", "batch_size"): "16",
                ("planner", "extensions_per_round"): "1",
                ("planner", "count_unsettled_failures"): "true",
                ("planner", "settle_prediction_time"): "0.0",
                ("planner", "emergency_cruise_speed"): "0.0",
                ("planner", "emergency_damaged"): "true",
                ("planner", "brake_swings"): "false",
                # The compiled plant agrees with the Python one to round-off.
                ("simulation", "compiled_plant"): "false",
                # The fused controller flies the separate systems' flight (bit for
                # bit); compiled, to round-off.
                ("simulation", "fused_controller"): "false",
                ("simulation", "compiled_controller"): "false",
                # Set per mission case by the worker, never in a spec's config.
                ("sensors", "flight_seed"): "-1",
                ("planner", "hold_reversal_horizon"): "0.0"}
MISSION_ONLY = ("world", "route_seed", "route_fraction", "movers", "mover_speed", "on_loss")
ON_LOSS_CHOICES = ("station", "goal", "continue", "land")  # = mission.on_loss.ON_LOSS


@dc.dataclass
class Campaign:
    """A checked spec with everything it names resolved: what the runner,
    the workers and the results directory need."""

    spec: CampaignSpec
    path: str  # the spec file
    config: object  # rotorloss_drake.config.Config
    config_text: str  # the configuration as YAML (Drake's yaml_dump_typed), shipped to workers
    worlds: Dict[str, str] = dc.field(default_factory=dict)  # world label -> YAML text
    world_labels: List[str] = dc.field(default_factory=list)  # the choices, in order

    @property
    def spec_hash(self) -> str:
        """sha256 of the spec and of the worlds' texts; not of ``cases`` (raising it
        extends a campaign) nor of the ``config`` file's name (its content is
        :attr:`config_hash`)."""
        d = dc.asdict(self.spec)
        for k, v in LATER_FACTORS.items():
            if d["factors"].get(k) == v:
                d["factors"].pop(k)
        d.pop("cases")
        d.pop("config")
        d["world_texts"] = {k: hashlib.sha256(v.encode()).hexdigest()
                            for k, v in sorted(self.worlds.items())}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()

    @property
    def config_hash(self) -> str:
        """sha256 of the configuration's YAML, without the lines of
        :data:`LATER_CONFIG` fields at their defaults."""
        return hashlib.sha256(hashed_config_text(self.config_text).encode()).hexdigest()


def hashed_config_text(text: str) -> str:
    """``text`` (the YAML of a Config) without the lines of the
    :data:`LATER_CONFIG` fields that hold their defaults."""
    out, section = [], None
    for line in text.splitlines(keepends=True):
        if line[:1] not in ("", " ", "\n"):
            section = line.split(":", 1)[0]
        body = line.rstrip("\n")
        if any(section == sec and body == f"  {key}: {value}"
               for (sec, key), value in LATER_CONFIG.items()):
            continue
        out.append(line)
    return "".join(out)


def spec_location(path) -> str:
    return f"campaign spec {one_line(os.fspath(path), 160)}"


def _check_range(name: str, v: list, where: str) -> None:
    lo_ok, hi_ok, unit = RANGES[name]
    u = f" {unit}" if unit else ""
    key = f"factors.{name}"
    if len(v) == 0:
        raise SpecError(f"{where}: {key} = []: empty range; give [lo, hi] or [value]")
    if len(v) > 2:
        raise SpecError(f"{where}: {key} = {short(v)}: give a range [lo, hi] (or [value]), "
                        f"not {len(v)} values")
    for x in v:
        ok = is_integer(x) if name in INTEGER_RANGES else is_finite(x)
        if not ok or not lo_ok <= x <= hi_ok:
            kind = "integers" if name in INTEGER_RANGES else "finite numbers"
            raise SpecError(f"{where}: {key} = {short(v)}: values must be {kind} in "
                            f"[{lo_ok:g}, {hi_ok:g}]{u}")
    if len(v) == 2 and v[0] > v[1]:
        raise SpecError(f"{where}: {key} = {short(v)}: inverted range (lo > hi); give "
                        f"[lo, hi] with lo <= hi")


def _check_rotor_sets(sets: list, where: str, mission: bool = False) -> None:
    if not sets:
        raise SpecError(f"{where}: factors.failed = []: empty; list the rotor sets that fail, "
                        "e.g. [[4], [2, 4]]")
    seen = set()
    for i, s in enumerate(sets):
        here = f"factors.failed[{i}] = {short(s)}"
        if not s:
            if mission:
                raise SpecError(f"{where}: {here}: empty rotor set; name the rotors that fail "
                                "(1-4): a mission campaign loses rotors")
            if () in seen:
                raise SpecError(f"{where}: {here}: the healthy flight [] is listed twice")
            seen.add(())
            continue
        try:
            case = FailureCase.of(s)
        except ValueError as e:
            raise SpecError(f"{where}: {here}: {e}")
        if case.kind == "two_adjacent":
            raise SpecError(f"{where}: {here}: {adjacent_refusal(case, 'a campaign')}")
        if case.failed in seen:
            raise SpecError(f"{where}: {here}: rotor set {case.label()} is listed twice "
                            "(choices are uniform; list each set once)")
        seen.add(case.failed)


def stage_options(failed: tuple) -> list:
    """The rotor sets a staged case may lose after ``failed`` (sorted tuple):
    the opposite rotor after a single one, either remaining rotor after an
    opposing pair, none otherwise."""
    if len(failed) == 1:
        return [((failed[0] + 1) % 4 + 1,)]
    if failed in ((1, 3), (2, 4)):
        return [(r,) for r in (1, 2, 3, 4) if r not in failed]
    return []


def world_path(label: str, base_dir: str) -> str:
    """The YAML file of a world label: a built-in name or a path (relative
    to ``base_dir``)."""
    if label in packaged_worlds():  # rotorloss_drake/worlds/NAME.yaml
        return os.path.join(WORLDS_DIR, f"{label}.yaml")
    return label if os.path.isabs(label) else os.path.join(base_dir, label)


def validate_spec(spec: CampaignSpec, raw: dict, where: str) -> None:
    """Raise SpecError for the first bad value.  ``raw`` is the parsed YAML
    (to tell a factor the user gave from a default)."""
    given = set((raw.get("factors") or {}).keys())
    if not is_integer(spec.cases) or not 1 <= spec.cases <= MAX_CASES:
        raise SpecError(f"{where}: cases = {short(spec.cases)}: must be an integer >= 1 and "
                        f"<= {MAX_CASES} (the number of cases)")
    if not 0 <= spec.seed <= MAX_SEED:
        raise SpecError(f"{where}: seed = {short(spec.seed)}: must be an integer >= 0")
    if not (is_finite(spec.duration) and 0 < spec.duration <= MAX_DURATION):
        raise SpecError(f"{where}: duration = {short(spec.duration)}: must be a finite number "
                        f"> 0 and <= {MAX_DURATION:g} s (simulated after the failure)")
    if spec.sampler not in SAMPLERS:
        raise SpecError(f"{where}: sampler = {short(spec.sampler)}: allowed "
                        f"{', '.join(SAMPLERS)}")
    if not 1 <= spec.grid_levels <= 100:
        raise SpecError(f"{where}: grid_levels = {short(spec.grid_levels)}: must be an "
                        "integer >= 1 and <= 100")
    r = spec.recovery
    if not (is_finite(r.settle_window) and 0 <= r.settle_window <= MAX_DURATION):
        raise SpecError(f"{where}: recovery.settle_window = {short(r.settle_window)}: must be "
                        f"a finite number >= 0 and <= {MAX_DURATION:g} s")
    if not (is_finite(r.max_altitude_loss) and r.max_altitude_loss > 0):
        raise SpecError(f"{where}: recovery.max_altitude_loss = {short(r.max_altitude_loss)}: "
                        "must be a finite number > 0 m")
    f = spec.factors
    _check_rotor_sets(f.failed, where, spec.mission)
    for name in RANGES:
        v = getattr(f, name)
        if name in ("detection_delay", "movers") and not v and name not in given:
            continue  # the configuration's delay; no movers
        _check_range(name, v, where)
    if "world" in given and not f.world:
        raise SpecError(f"{where}: factors.world = []: empty; list world names or files "
                        "(or leave it out to use 'world')")
    if not f.cruise or any(c not in CRUISE_MODES for c in f.cruise) \
            or len(set(f.cruise)) != len(f.cruise):
        raise SpecError(f"{where}: factors.cruise = {short(f.cruise)}: list each of "
                        f"{', '.join(CRUISE_MODES)} at most once (choices, uniform)")
    if any(c not in ON_LOSS_CHOICES for c in f.on_loss) or len(set(f.on_loss)) != len(f.on_loss):
        raise SpecError(f"{where}: factors.on_loss = {short(f.on_loss)}: list each of "
                        f"{', '.join(ON_LOSS_CHOICES)} at most once (choices, uniform)")
    if not f.staged or any(not isinstance(c, bool) for c in f.staged) \
            or len(set(f.staged)) != len(f.staged):
        raise SpecError(f"{where}: factors.staged = {short(f.staged)}: list each of true, "
                        "false at most once (choices, uniform)")
    if True in f.staged:
        for i, s in enumerate(f.failed):
            if s and not stage_options(tuple(sorted(s))):
                raise SpecError(f"{where}: factors.failed[{i}] = {short(s)}: cannot be staged "
                                "(no further rotor's loss is flown after it: a staged case "
                                "loses the opposite rotor after one, or a third after an "
                                "opposing pair); leave it out or set factors.staged: [false]")
    elif "stage_delay" in given:
        raise SpecError(f"{where}: factors.stage_delay applies only to staged cases "
                        "(factors.staged: [true] or [true, false])")
    if len(set(f.world)) != len(f.world):
        raise SpecError(f"{where}: factors.world = {short(f.world)}: lists a world twice")
    if spec.mission:
        bad = sorted(given & set(FLIGHT_ONLY))
        if bad:
            raise SpecError(f"{where}: factors.{bad[0]} does not apply to a mission campaign "
                            "(mission: true): the route sets the flight state and the "
                            "missions fly the nominal vehicle; mission factors are failed, "
                            "detection_delay, world, route_seed, route_fraction, movers, "
                            "mover_speed")
    else:
        bad = sorted(given & set(MISSION_ONLY))
        if bad:
            raise SpecError(f"{where}: factors.{bad[0]} applies only to a mission campaign "
                            "(mission: true)")
        if "world" in raw:
            raise SpecError(f"{where}: world applies only to a mission campaign (mission: true)")


def spec_dict(spec: CampaignSpec) -> dict:
    """The spec as plain data (campaign.json)."""
    return dc.asdict(spec)

