"""The fused controller's sample compiled by numba from its one source
(issue 23; ``simulation.compiled_controller``).

Nothing of a law is written here.  numba compiles
:func:`~.fused_controller.chain_sample` as it stands, and with it the law
functions it calls (``position_controller.demand`` and its helpers,
``attitude_controller.point_command`` and its helpers,
``mixer.full_thrusts`` / ``rotor_speeds`` / ``saturation``,
``dynamics.rotation_matrix``), registered with numba's
``register_jitable``; each :mod:`.columns` primitive is compiled as its
float branch (:data:`.columns.FLOAT`, the function the primitive itself calls
on floats).  The gains, the vehicle and the design point reach the kernel as
named tuples of their fields (attribute access as on the dataclasses).

The kernel agrees with the Python path to round-off (numba may fuse or
reorder a few operations; ``tests/unit/test_fused_controller.py``).  It is
compiled once per process and argument types (about a few seconds, printed
by ``benchmarks/bench_cli_simulate.py --fused``); numba is imported only
when it is asked for.
"""

from __future__ import annotations

import collections
import dataclasses as dc
import functools
import hashlib
from pathlib import Path

import numpy as np

from .params import PositionGains

# What the kernel reads by attribute, as named tuples of module level (numba's
# cache pickles their types by name).
GainsFields = collections.namedtuple("GainsFields", [f.name for f in dc.fields(PositionGains)])
VehicleFields = collections.namedtuple("VehicleFields", ["mass", "gravity"])
PointFields = collections.namedtuple("PointFields", ["u_rel", "K", "K_i", "n_z"])

# The files whose functions the kernel compiles: its cache is keyed on them.
SOURCES = ("control/fused_controller.py", "control/position_controller.py",
           "control/attitude_controller.py", "control/mixer.py", "control/columns.py",
           "control/compiled_chain.py", "dynamics.py")


@functools.lru_cache(maxsize=1)
def kernel():
    """``chain_sample`` compiled (numba dispatcher; same arguments, arrays
    and named tuples where the Python path has lists and dataclasses).
    With the persistent cache on, numba keeps the machine code in its
    folder (``codegen/chain_<key>``, the key a SHA-256 of :data:`SOURCES`
    and the versions of numba and numpy), so a later process loads it."""
    import numba
    from numba.extending import overload, register_jitable

    from .. import cache
    from . import columns as C
    from .fused_controller import chain_sample

    for primitive, branch in C.FLOAT.items():
        overload(primitive)(_typer(branch))
    for f in jitable_functions():
        register_jitable(f)
    if not cache.enabled():
        return numba.njit(chain_sample)
    _install_locator(chain_sample, cache.root_dir() / cache.CODEGEN / f"chain_{source_key()}")
    return numba.njit(chain_sample, cache=True)


def jitable_functions():
    """The law functions ``chain_sample`` calls, compiled with it."""
    from .. import dynamics
    from . import attitude_controller as att
    from . import mixer as mix
    from . import position_controller as pos
    return (dynamics.rotation_matrix,
            pos.horizontal_raw, pos.demand, pos.clamped_rate, pos.jerk_limited,
            pos.sent_demand, pos.force_of, pos.gated_rate, pos.integral_step,
            att.reduced_error, att.reduced_inputs, att.spinup_map, att.point_command,
            mix.full_thrusts, mix.rotor_speeds, mix.saturation)


@functools.lru_cache(maxsize=1)
def source_key() -> str:
    import importlib.metadata as md
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for name in SOURCES:
        h.update((root / name).read_bytes())
    for dist in ("numba", "numpy"):
        h.update(f"{dist}={md.version(dist)}\n".encode())
    return h.hexdigest()[:24]


def _install_locator(func, path: Path):
    """Make numba cache ``func`` in ``path``, stamped with :func:`source_key`
    (numba's own locators stamp a function by its file alone, not by the
    files of the functions it calls)."""
    from numba.core import caching

    class ChainLocator(caching._CacheLocator):
        def __init__(self):
            self._path = str(path)

        def get_cache_path(self):
            return self._path

        def get_source_stamp(self):
            return source_key()

        def get_disambiguator(self):
            return "chain"

        @classmethod
        def from_function(cls, py_func, py_file):
            if py_func is not func:
                return None
            self = cls()
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    if not any(c.__name__ == "ChainLocator" for c in caching.CacheImpl._locator_classes):
        caching.CacheImpl._locator_classes.insert(0, ChainLocator)


def _typer(branch):
    """A numba typing function for a primitive whose implementation is its
    float branch (``__wrapped__`` gives numba the branch's signature)."""
    def typer(*args):
        return branch
    typer.__wrapped__ = branch
    return typer


def _array(v):
    return np.ascontiguousarray(v, dtype=float)


def gains_fields(g: PositionGains) -> GainsFields:
    return GainsFields(*[float(getattr(g, f)) for f in GainsFields._fields])


def vehicle_fields(vp) -> VehicleFields:
    return VehicleFields(float(vp.mass), float(vp.gravity))


def point_fields(pt) -> PointFields:
    return PointFields(_array(pt.u_rel), _array(pt.K), _array(pt.K_i), float(pt.n_z))
