"""The whole tool's configuration: one dataclass per concern, loaded from YAML.

A YAML file overrides any subset of fields, e.g.::

    vehicle:
      mass: 0.55
      max_rotor_speed: 1100.0

Unknown keys are an error (naming the key), so a typo never goes unnoticed.
"""

import copy
import dataclasses as dc
import os

from pydrake.common.yaml import yaml_load_typed

from .control.params import ControllerParams
from .params import OpenLoopSettings, SimulationParams, VehicleParams
from .planning.params import PlannerParams
from .sensors.params import SensorParams
from .yamlio import check_types, one_line, read_yaml_text


class ConfigError(ValueError):
    """A configuration file or value that cannot be used."""


@dc.dataclass
class Config:
    """Every tunable of the tool, grouped by concern."""

    vehicle: VehicleParams = dc.field(default_factory=VehicleParams)
    controller: ControllerParams = dc.field(default_factory=ControllerParams)
    planner: PlannerParams = dc.field(default_factory=PlannerParams)
    simulation: SimulationParams = dc.field(default_factory=SimulationParams)
    openloop: OpenLoopSettings = dc.field(default_factory=OpenLoopSettings)
    sensors: SensorParams = dc.field(default_factory=SensorParams)

    def validate(self) -> None:
        self.vehicle.validate()
        self.controller.validate()
        self.planner.validate()
        self.simulation.validate()
        self.openloop.validate()
        self.sensors.validate()
        if self.simulation.fused_controller and not self.controller.rate_hz > 0:
            raise ValueError(f"simulation.fused_controller = true with controller.rate_hz = "
                             f"{self.controller.rate_hz!r}: the fused controller is the "
                             "sampled one (rate_hz > 0)")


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


def continuous_form(config: "Config | None" = None) -> Config:
    """A copy of ``config`` (default: the defaults) with the continuous-time
    flight controller (``controller.rate_hz`` = 0: the chain evaluated at
    every integrator stage) integrated as the paper reproductions were
    before sampling: Drake's error-controlled RK3 at accuracy 1e-4."""
    from pydrake.systems.analysis import SimulatorConfig
    cfg = copy.deepcopy(config) if config is not None else Config()
    cfg.controller.rate_hz = 0.0
    cfg.simulation.fused_controller = False  # (sampled only)
    cfg.simulation.compiled_controller = False
    cfg.simulation.simulator = SimulatorConfig(integration_scheme="runge_kutta3",
                                               max_step_size=0.1, accuracy=1e-4,
                                               use_error_control=True)
    return cfg


def dataclass_key(obj):
    """A hashable plain key of a parameter dataclass (nested tuples of its
    field values; lists become tuples), for caches of designs and steers.
    A dataclass's fields named in its ``KEY_EXCLUDED`` are left out (what
    no cached computation reads, e.g. ``sensors.flight_seed``)."""
    def plain(v):
        if dc.is_dataclass(v):
            skip = getattr(type(v), "KEY_EXCLUDED", ())
            return (type(v).__name__,) + tuple((f.name, plain(getattr(v, f.name)))
                                                for f in dc.fields(v) if f.name not in skip)
        if hasattr(type(v), "__fields__"):  # a pydrake struct (SimulatorConfig)
            return (type(v).__name__,) + tuple((f.name, plain(getattr(v, f.name)))
                                                for f in type(v).__fields__)
        if isinstance(v, (list, tuple)):
            return tuple(plain(x) for x in v)
        if isinstance(v, dict):
            return tuple(sorted((k, plain(x)) for k, x in v.items()))
        return v
    return plain(obj)


def flown_config(config):
    """The configuration a mission's own flights fly: ``config`` itself, or,
    with ``sensors.flight_seed`` set (>= 0), a copy whose ``sensors.seed``
    is it (and ``flight_seed`` -1, so whatever is cached from the copy is
    keyed on its own noise).  The planner's flights take ``config``."""
    s = config.sensors
    if s.flight_seed < 0:
        return config
    return dc.replace(config, sensors=dc.replace(s, seed=int(s.flight_seed), flight_seed=-1))


class KeyedCache:
    """A small cache keyed by parameter dataclasses: ``get(key, make)``
    returns the value made once for ``key`` (the oldest entry is dropped
    beyond ``size``)."""

    def __init__(self, size: int):
        self.size = size
        self._d = {}

    def get(self, key, make):
        if key not in self._d:
            if len(self._d) >= self.size:
                self._d.pop(next(iter(self._d)))
            self._d[key] = make()
        return self._d[key]

    def clear(self):
        self._d.clear()
