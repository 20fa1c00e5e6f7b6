"""The whole tool's configuration: one dataclass per concern, loaded from YAML.

A YAML file overrides any subset of fields, e.g.::

    vehicle:
      mass: 0.55
      max_rotor_speed: 1100.0

Unknown keys are an error (naming the key), so a typo never goes unnoticed.
"""

import dataclasses as dc

from pydrake.common.yaml import yaml_load_typed

from .params import VehicleParams


class ConfigError(ValueError):
    """A configuration file or value that cannot be used."""


@dc.dataclass
class Config:
    """Every tunable of the tool, grouped by concern."""

    vehicle: VehicleParams = dc.field(default_factory=VehicleParams)

    def validate(self) -> None:
        self.vehicle.validate()


def load_config(filename=None) -> Config:
    """Defaults, overridden by ``filename`` (YAML) when given; validated."""
    cfg = Config()
    if filename is not None:
        try:
            cfg = yaml_load_typed(schema=Config, filename=str(filename), defaults=cfg)
        except FileNotFoundError:
            raise ConfigError(f"config file {filename!s} does not exist")
        except RuntimeError as e:
            msg = str(e).splitlines()[0]
            if "unknown to the schema" in msg:
                raise ConfigError(f"{filename!s}: {msg}; allowed top-level keys: "
                                  f"{[f.name for f in dc.fields(Config)]} and their fields")
            raise ConfigError(f"{filename!s}: {msg}")
        except (ValueError, TypeError, AssertionError) as e:
            raise ConfigError(f"{filename!s}: bad value ({e})")
    try:
        cfg.validate()
    except ValueError as e:
        raise ConfigError(str(e))
    return cfg
