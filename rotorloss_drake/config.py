"""The whole tool's configuration: one dataclass per concern, loaded from YAML.

A YAML file overrides any subset of fields, e.g.::

    vehicle:
      mass: 0.55
      max_rotor_speed: 1100.0

Unknown keys are an error (naming the key), so a typo never goes unnoticed.
"""

import dataclasses as dc
import typing

import yaml
from pydrake.common.yaml import yaml_load_typed

from .control.params import ControllerParams
from .params import VehicleParams
from .planning.params import PlannerParams
from .yamlio import read_yaml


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


def _check_keys(data, schema, path=""):
    """Raise ConfigError for the first key of ``data`` that ``schema`` lacks."""
    if not isinstance(data, dict):
        raise ConfigError(f"config {path or 'file'} must be a mapping of keys, got {data!r}")
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dc.fields(schema)]
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in names:
            raise ConfigError(f"unknown config key {where!r}: allowed keys"
                              f"{' under ' + repr(path) if path else ''} are {', '.join(names)}")
        sub = hints[key]
        if dc.is_dataclass(sub) and value is not None:
            _check_keys(value, sub, where)


def load_config(filename=None) -> Config:
    """Defaults, overridden by ``filename`` (YAML) when given; validated."""
    cfg = Config()
    if filename is not None:
        raw = read_yaml(filename, "config file", ConfigError)
        if raw is None:
            raw = {}
        _check_keys(raw, Config)
        try:
            cfg = yaml_load_typed(schema=Config, filename=str(filename), defaults=cfg)
        except RuntimeError as e:
            raise ConfigError(f"{filename!s}: {str(e).splitlines()[0]}")
        except (ValueError, TypeError, AssertionError) as e:
            raise ConfigError(f"{filename!s}: bad value ({e})")
    try:
        cfg.validate()
    except ValueError as e:
        raise ConfigError(str(e))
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
