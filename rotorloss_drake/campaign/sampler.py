"""The parameters of case ``i``, from (spec seed, i) alone.

Each case has its own generator, ``SeedSequence(seed, spawn_key=(i,))`` -
the ``i``-th child that ``SeedSequence(seed).spawn`` would make - so a case
does not depend on how many cases there are, on which worker flies it, or
on the order the cases run in; the global RNG is never used.  Every case
draws the same vector of uniforms in the order of :data:`DRAWS` whether a
factor varies or not: narrowing or widening one factor's range leaves every
other factor's values unchanged, and new factors are appended at the end.

``grid`` replaces the uniforms of the factors by the digits of ``i`` in the
mixed radix of the grid (``failed`` varies fastest); the body-rate axis
stays random (per case).
"""

import math

import numpy as np

from .spec import INTEGER_RANGES, CampaignSpec, stage_options

# The order of the uniform draws of every case (append new factors at the end).
DRAWS = ("failed", "failure_time", "speed", "heading_deg", "detection_delay", "mass_scale",
         "inertia_scale", "thrust_coefficient_scale", "body_rate", "body_rate_axis_z",
         "body_rate_axis_phi", "altitude", "world", "route_seed", "route_fraction", "movers",
         "cruise", "on_loss", "staged", "stage_delay", "stage_rotor", "health")
# Factors varied by a grid, in the order of its digits (fastest first).
GRID_FACTORS = ("failed", "failure_time", "speed", "heading_deg", "detection_delay",
                "mass_scale", "inertia_scale", "thrust_coefficient_scale", "body_rate",
                "altitude", "world", "route_seed", "route_fraction", "movers", "cruise", "on_loss",
                "staged", "stage_delay", "health")
FLIGHT_FACTORS = ("failure_time", "speed", "heading_deg", "mass_scale", "inertia_scale",
                  "thrust_coefficient_scale", "body_rate", "altitude", "cruise", "health")
CHOICE_FACTORS = ("failed", "world", "cruise", "on_loss", "staged")
MISSION_FACTORS = ("world", "route_seed", "route_fraction", "movers", "on_loss")


def case_rng(seed: int, case_id: int) -> np.random.Generator:
    """The generator of one case: child ``case_id`` of ``SeedSequence(seed)``."""
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence(int(seed), spawn_key=(int(case_id),))))


def _choices(spec: CampaignSpec, name: str) -> list:
    f = spec.factors
    if name == "failed":
        return [tuple(sorted(s)) for s in f.failed]
    if name == "world":
        return list(f.world) or [spec.world]
    return list(getattr(f, name))


def _applies(spec: CampaignSpec, name: str) -> bool:
    if name == "stage_delay":
        return True in spec.factors.staged
    if name in MISSION_FACTORS:
        return spec.mission
    if name in FLIGHT_FACTORS:
        return not spec.mission
    return True


def _from_uniform(spec: CampaignSpec, name: str, u: float):
    v = _choices(spec, name)
    if not v:  # movers left out: none
        return 0 if name == "movers" else None
    if name in CHOICE_FACTORS:
        return v[min(int(u * len(v)), len(v) - 1)]
    lo, hi = (v[0], v[0]) if len(v) == 1 else (v[0], v[1])
    if name in INTEGER_RANGES:
        return int(min(lo + int(u * (hi - lo + 1)), hi))
    return float(lo + u * (hi - lo))


def grid_levels(spec: CampaignSpec, name: str) -> list:
    """The values a grid takes for one factor (one value if it does not apply)."""
    v = _choices(spec, name)
    if not _applies(spec, name):
        return [None]
    if not v:  # movers left out: none; on_loss left out: the world's default
        return [None] if name == "on_loss" else [0]
    if name in CHOICE_FACTORS:
        return v
    if len(v) == 1 or v[0] == v[1] or spec.grid_levels == 1:
        return [int(v[0]) if name in INTEGER_RANGES else float(v[0])]
    lo, hi, n = v[0], v[1], spec.grid_levels
    if name in INTEGER_RANGES:
        return sorted({int(round(x)) for x in np.linspace(lo, hi, n)})
    if name == "heading_deg" and hi - lo >= 360.0:  # a full turn: no duplicate end
        return [float(x) for x in np.linspace(lo, lo + 360.0, n, endpoint=False)]
    return [float(x) for x in np.linspace(lo, hi, n)]


def grid_size(spec: CampaignSpec) -> int:
    return int(np.prod([len(grid_levels(spec, n)) for n in GRID_FACTORS]))


def case_parameters(spec: CampaignSpec, case_id: int) -> dict:
    """The factor values of case ``case_id`` (plain Python values; a factor
    that does not apply to this kind of campaign is None)."""
    if not 0 <= case_id < 2**62:
        raise ValueError(f"case id {case_id!r}: must be >= 0")
    u = dict(zip(DRAWS, case_rng(spec.seed, case_id).random(len(DRAWS)).tolist()))
    p = {}
    if spec.sampler == "grid":
        rest = case_id
        for name in GRID_FACTORS:
            levels = grid_levels(spec, name)
            rest, k = divmod(rest, len(levels))
            p[name] = levels[k]
    else:
        for name in GRID_FACTORS:
            p[name] = _from_uniform(spec, name, u[name]) if _applies(spec, name) else None
    p["failed"] = tuple(int(r) for r in p["failed"])
    p["staged"] = bool(p["staged"])
    p["stage_rotors"] = None
    if p["staged"] and p["failed"]:  # the second set: uniform among the flown ones, per case
        options = stage_options(p["failed"])
        p["stage_rotors"] = options[min(int(u["stage_rotor"] * len(options)),
                                        len(options) - 1)]
    else:
        p["staged"], p["stage_delay"] = False, None
    if spec.mission:
        p["movers"] = int(p["movers"] or 0)
        p["mover_speed_range"] = [float(x) for x in spec.factors.mover_speed]
    if not spec.mission:
        z = 2.0 * u["body_rate_axis_z"] - 1.0
        phi = 2.0 * math.pi * u["body_rate_axis_phi"]
        s = math.sqrt(max(0.0, 1.0 - z * z))
        p["body_rate_axis"] = [s * math.cos(phi), s * math.sin(phi), z]
    else:
        p["body_rate_axis"] = None
    return p
