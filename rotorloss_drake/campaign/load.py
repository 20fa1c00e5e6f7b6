"""Load a campaign: read and check a spec file, then resolve what it names
(the configuration, the grid's size, the worlds' texts) into a
:class:`~rotorloss_drake.campaign.spec.Campaign`.  Kept apart from
``spec.py`` (the schema and its checks) so that the sampler, which the
grid check needs, imports the schema without a cycle."""

import os

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from ..config import ConfigError, load_config
from ..planning.world import WorldError, load_world
from ..yamlio import check_types, one_line, read_yaml_text, short
from .sampler import grid_size
from .spec import Campaign, CampaignSpec, SpecError, spec_location, validate_spec, world_path


def load_campaign(path, config_file=None) -> Campaign:
    """Read, check and resolve the spec at ``path``.  ``config_file`` (the
    command line's --config) may be given instead of the spec's ``config``."""
    where = spec_location(path)
    text, raw = read_yaml_text(path, "campaign spec", SpecError)
    if raw is None:
        raise SpecError(f"{where} is empty: give at least 'cases' and 'factors'")
    check_types(raw, CampaignSpec, where, SpecError)
    try:
        spec = yaml_load_typed(schema=CampaignSpec, data=text, defaults=CampaignSpec())
    except RuntimeError as e:
        raise SpecError(f"{where}: {one_line(str(e).splitlines()[0], 200)}")
    except (ValueError, TypeError, AssertionError, OverflowError) as e:
        raise SpecError(f"{where}: bad value ({one_line(e, 200)})")
    validate_spec(spec, raw, where)
    base = os.path.dirname(os.path.abspath(os.fspath(path)))
    if spec.config and config_file:
        raise SpecError(f"{where}: names config {short(spec.config)} and --config is given "
                        "too: give the configuration in one place")
    cfile = config_file or (os.path.join(base, spec.config) if spec.config else None)
    try:
        config = load_config(cfile)
    except ConfigError as e:
        raise SpecError(f"{where}: {e}" if spec.config else str(e))
    if not spec.factors.detection_delay:
        spec.factors.detection_delay = [float(config.controller.detection_delay)]
    if spec.sampler == "grid":
        n = grid_size(spec)
        if spec.cases > n:
            raise SpecError(f"{where}: cases = {spec.cases}: the grid has only {n} points "
                            "(choices x grid_levels per range); lower cases or raise "
                            "grid_levels")
    camp = Campaign(spec, os.fspath(path), config, yaml_dump_typed(config))
    if spec.mission:
        labels = spec.factors.world or [spec.world]
        for label in labels:
            wpath = world_path(label, base)
            try:
                load_world(wpath, config.vehicle.radius)
            except WorldError as e:
                raise SpecError(f"{where}: world {short(label)}: {e}")
            with open(wpath, encoding="utf-8") as fh:
                camp.worlds[label] = fh.read()
        camp.world_labels = list(labels)
    return camp


def parse_ids(text: str, n: int) -> list:
    """Case ids from ``text`` ("2,20,25-30"), each in 0 .. n-1; a bad entry
    is a ValueError naming it."""
    out = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            a, _, b = part.partition("-")
            lo, hi = int(a), int(b) if b else int(a)
        except ValueError:
            raise ValueError(f"--cases entry {part!r}: need an id or a range a-b of ids")
        if not 0 <= lo <= hi < n:
            raise ValueError(f"--cases entry {part!r}: the spec has cases 0-{n - 1}")
        out.extend(range(lo, hi + 1))
    return sorted(set(out))
