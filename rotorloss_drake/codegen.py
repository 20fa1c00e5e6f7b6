"""Compiled plant derivatives generated from the one source (issue 23).

:func:`rotorloss_drake.dynamics.plant_derivatives` is scalar-generic, so it
runs on ``pydrake.symbolic`` variables: the state, the commands, the
healths *and every vehicle parameter* a variable.  That symbolic form is
turned into SymPy (``pydrake.symbolic.to_sympy``), its common
subexpressions are eliminated (``sympy.cse``) and it is printed as Python
source of two functions compiled by numba (``numba.njit``):

- ``derivatives(a, out)``: ``a`` (:data:`WIDTH`,) = state (17), rotor speed
  commands (4) [rad/s], healths (4), :func:`parameters` (27); ``out`` (17,);
- ``batch_derivatives(a, out)``: the same per column, ``a`` (WIDTH, N),
  ``out`` (17, N) (a batch of vehicles, :mod:`rotorloss_drake.batch.plant`).

Nothing of the dynamics is written here: the equations are those of
``dynamics.py``, traced.  The vehicle's numbers are inputs, so one kernel
serves every vehicle (campaign mass, inertia and thrust scales included).
The kernel agrees with the Python float path to round-off (the symbolic
form reorders the arithmetic; ``tests/unit/test_codegen.py``).

The generated module is written once per source into the persistent
cache's folder (``codegen/``, beside the entries; ``rotorloss cache clear``
empties it), named by a SHA-256 of ``dynamics.py``, this file and the
versions of numba, SymPy and Drake, so an edit of the dynamics makes a new
one; numba keeps its machine code beside it (``cache=True``).  With the
cache off (``--no-cache``) it is generated and compiled in a temporary
folder for this process.  The plants use it when
``simulation.compiled_plant`` is true (default false: numba's import and
the load of its machine code cost about a second per process, more than a
short flight gains; docs/control.md §8 "Session 24").
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import importlib.util
import os
import shutil
import sys
import tempfile
import uuid
from pathlib import Path

import numpy as np

from . import cache, dynamics

# The vehicle parameters the kernel reads, in the order of a[25:].
PARAMS = ("mass", "Jxx", "Jyy", "Jzz", "Jr", "k_thrust", "d_drag", "gamma_yaw", "gravity",
          "b_drag_x", "b_drag_y", "b_drag_z", "motor_time_constant", "max_rotor_speed",
          "quaternion_stabilization",
          "rotor_x_1", "rotor_x_2", "rotor_x_3", "rotor_x_4",
          "rotor_y_1", "rotor_y_2", "rotor_y_3", "rotor_y_4",
          "rotor_spin_1", "rotor_spin_2", "rotor_spin_3", "rotor_spin_4")
INPUTS = 17 + 4 + 4  # state, commands, healths
WIDTH = INPUTS + len(PARAMS)

_loaded: dict = {}  # source key -> (derivatives, batch_derivatives)


def parameters(vp) -> np.ndarray:
    """``a[25:]`` for the vehicle ``vp``: (27,), or (27, N) when a field
    is an (N,) array (a stacked batch vehicle, :func:`batch.plant.stacked_vehicle`)."""
    xy = [(float(x), float(y)) for x, y in vp.rotor_positions()]
    vals = [vp.mass, vp.Jxx, vp.Jyy, vp.Jzz, vp.Jr, vp.k_thrust, vp.d_drag, vp.gamma_yaw,
            vp.gravity, *[float(b) for b in vp.b_drag], vp.motor_time_constant,
            vp.max_rotor_speed, vp.quaternion_stabilization,
            *[x for x, _ in xy], *[y for _, y in xy], *[float(s) for s in vp.rotor_spin]]
    n = max((np.size(v) for v in vals), default=1)
    if n == 1:
        return np.array([float(v) for v in vals])
    return np.vstack([np.broadcast_to(np.asarray(v, float), (n,)) for v in vals])


class _SymbolicVehicle:
    """The fields of VehicleParams that the dynamics read, as variables."""

    def __init__(self, p):
        (self.mass, self.Jxx, self.Jyy, self.Jzz, self.Jr, self.k_thrust, self.d_drag,
         self.gamma_yaw, self.gravity, bx, by, bz, self.motor_time_constant,
         self.max_rotor_speed, self.quaternion_stabilization) = p[:15]
        self.b_drag = [bx, by, bz]


class _SymbolicGeometry:
    """dynamics.RotorGeometry's per-rotor coefficients, of variables."""

    def __init__(self, p):
        xs, ys, spins = p[15:19], p[19:23], p[23:27]
        k, d = p[5], p[6]
        self.coef = [(k, y * k, -x * k, -s * d, s) for x, y, s in zip(xs, ys, spins)]


def source() -> str:
    """The generated module's Python source (imports SymPy)."""
    import sympy
    from pydrake.symbolic import Variable, to_sympy
    from sympy.printing.pycode import PythonCodePrinter

    names = ([f"x{i}" for i in range(17)] + [f"u{i}" for i in range(4)]
             + [f"h{i}" for i in range(4)] + list(PARAMS))
    var = [Variable(n) for n in names]
    x, u, h, p = var[:17], var[17:21], var[21:25], var[25:]
    f = dynamics.plant_derivatives(x, u, h, _SymbolicVehicle(p), _SymbolicGeometry(p))
    syms = [sympy.Symbol(f"a{i}") for i in range(WIDTH)]
    to = {to_sympy(v): s for v, s in zip(var, syms)}
    exprs = [sympy.Float(e) if isinstance(e, float) else to_sympy(e).xreplace(to) for e in f]
    subs, reduced = sympy.cse(exprs, symbols=sympy.numbered_symbols("c"))

    class Printer(PythonCodePrinter):
        def _print_Float(self, e):  # every bit of a double (repr round-trips)
            return repr(float(e))

        def _print_Integer(self, e):
            return repr(float(e))

    pr = Printer({"standard": "python3"})

    def body(index, indent):
        lines = [f"{indent}{s} = a[{index(i)}]" for i, s in enumerate(syms)]
        lines += [f"{indent}{s} = {pr.doprint(e)}" for s, e in subs]
        lines += [f"{indent}out[{index(i)}] = {pr.doprint(e)}" for i, e in enumerate(reduced)]
        return lines

    head = ['"""Generated by rotorloss_drake.codegen from dynamics.plant_derivatives:',
            'do not edit (it is rewritten when the dynamics change)."""',
            "import math", "import numba", "",
            "", "@numba.njit(cache=True, error_model='numpy')", "def derivatives(a, out):"]
    batch = ["", "", "@numba.njit(cache=True, error_model='numpy')",
             "def batch_derivatives(a, out):", "    for j in range(a.shape[1]):"]
    return "\n".join(head + body(str, "    ") + batch
                     + body(lambda i: f"{i}, j", "        ")) + "\n"


@functools.lru_cache(maxsize=1)
def source_key() -> str:
    """SHA-256 of what the generated source depends on (versions read from
    the installed metadata: SymPy is imported only to generate); read once
    per process, not at every plant built."""
    import importlib.metadata as md
    here = Path(__file__).resolve().parent
    hsh = hashlib.sha256()
    for name in ("dynamics.py", "codegen.py"):
        hsh.update((here / name).read_bytes())
    for dist in ("numba", "sympy", "drake"):
        hsh.update(f"{dist}={md.version(dist)}\n".encode())
    return hsh.hexdigest()[:24]


def folder() -> Path:
    """Where generated modules live (in the persistent cache's folder)."""
    return cache.root_dir() / cache.CODEGEN


def load_generated(stem: str, key: str, make_source):
    """The generated module ``<stem>_<key>.py``, imported: from the
    persistent cache's folder (written there from ``make_source()`` first if
    missing, atomically), or with the cache off from a folder of this
    process's own, removed at exit.  numba keeps its machine code beside it."""
    if cache.enabled():
        d = folder()
    else:  # nothing read from disk: this process's own folder, removed at exit
        d = Path(tempfile.mkdtemp(prefix=f"rotorloss_{stem}_"))
        atexit.register(shutil.rmtree, d, ignore_errors=True)
    path = d / f"{stem}_{key}.py"
    if not path.is_file():
        d.mkdir(parents=True, exist_ok=True)
        tmp = d / f".{path.name}.{uuid.uuid4().hex}.tmp"
        tmp.write_text(make_source())
        os.replace(tmp, path)  # readers see the whole module or none
    name = f"rotorloss_drake._generated_{stem}_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def kernels():
    """(derivatives, batch_derivatives), compiled.  Raises ImportError,
    naming the setting, if numba or SymPy is not installed."""
    import importlib.metadata as md
    try:
        key = source_key()
        import numba  # noqa: F401
    except (ImportError, md.PackageNotFoundError) as e:
        raise ImportError(f"simulation.compiled_plant = true needs numba and sympy "
                          f"(pip install numba sympy): {e}") from None
    if key in _loaded:
        return _loaded[key]
    mod = load_generated("plant", key, source)
    _loaded[key] = (mod.derivatives, mod.batch_derivatives)
    return _loaded[key]
