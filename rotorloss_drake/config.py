"""The whole tool's configuration: one dataclass per concern, loaded from YAML.

A YAML file overrides any subset of fields, e.g.::

    vehicle:
      mass: 0.55
      max_rotor_speed: 1100.0

Unknown keys are an error (naming the key), so a typo never goes unnoticed.
"""

import dataclasses as dc
import os

import yaml
from pydrake.common.yaml import yaml_load_typed

from .control.params import ControllerParams
from .params import VehicleParams
from .planning.params import PlannerParams
from .yamlio import check_types, one_line, read_yaml_text


class ConfigError(ValueError):
    """A configuration file or value that cannot be used."""


@dc.dataclass
class Config:
    """Every tunable of the tool, grouped by concern."""

    vehicle: VehicleParams = dc.field(default_factory=VehicleParams)
    controller: ControllerParams = dc.field(default_factory=ControllerParams)
    planner: PlannerParams = dc.field(default_factory=PlannerParams)

    def validate(self) -> None:
        self.vehicle.validate()
        self.controller.validate()
        self.planner.validate()


def _check_keys(data, schema, path="", where="config file"):
    """Raise ConfigError for the first key of ``data`` that ``schema`` lacks
    or whose value has the wrong type (a mapping for a group, a number, an
    integer, a list of numbers, ...)."""
    check_types(data, schema, where, ConfigError, path)


def load_config(filename=None) -> Config:
    """Defaults, overridden by ``filename`` (YAML) when given; validated.

    The file is read once, by the strict reader (size cap, UTF-8, no
    aliases or duplicate keys), its keys and types checked against the
    schema, and its text handed to Drake's ``yaml_load_typed``.  An empty
    file (or one of comments only) means the defaults.
    """
    cfg = Config()
    where = None
    if filename is not None:
        where = f"config file {one_line(os.fspath(filename), 160)}"
        text, raw = read_yaml_text(filename, "config file", ConfigError)
        if raw is None:
            raw = {}
        _check_keys(raw, Config, where=where)
        if raw:
            try:
                cfg = yaml_load_typed(schema=Config, data=text, defaults=cfg)
            except RuntimeError as e:
                raise ConfigError(f"{where}: {one_line(str(e).splitlines()[0], 200)}")
            except (ValueError, TypeError, AssertionError, OverflowError) as e:
                raise ConfigError(f"{where}: bad value ({one_line(e, 200)})")
    try:
        cfg.validate()
    except ValueError as e:
        raise ConfigError(f"{where}: {e}" if where else str(e))
    return cfg


def dataclass_key(obj) -> str:
    """A hashable text of a parameter dataclass (for caches of designs)."""
    return yaml.safe_dump(dc.asdict(obj), sort_keys=True)


def dataclass_from_key(cls, key: str):
    """The dataclass ``cls`` back from :func:`dataclass_key`."""
    return yaml_load_typed(schema=cls, data=key, defaults=cls())


def config_key(cfg: Config) -> str:
    return dataclass_key(cfg)


def config_from_key(key: str) -> Config:
    return dataclass_from_key(Config, key)
