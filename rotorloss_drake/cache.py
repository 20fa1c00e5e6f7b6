"""A persistent cache, on disk, of what depends only on the configuration.

The LQR designs (:func:`rotorloss_drake.control.design.design_case`), the
FLY calibrations and library flights
(:class:`rotorloss_drake.planning.steer.FlyLibrary`), the mission's prepared
healthy route (:func:`rotorloss_drake.mission.route.prepare_route`: its
planning, and its flight without failures, read only the configuration,
the world's static field and the seed) and the swing library
(:func:`rotorloss_drake.envelope.swing_library`) are each the result of
closed-loop simulations or equilibrium solves that read nothing but the
configuration (and, for a route, its world and seed).  Each is kept here,
between runs, as one ``.npz`` file.

- **Where**: ``$ROTORLOSS_CACHE_DIR`` if set, else the user cache directory
  (``platformdirs.user_cache_dir("rotorloss_drake")``, e.g.
  ``~/.cache/rotorloss_drake`` on Linux), in a folder per format version.
- **Key**: a SHA-256 over the cache format, the entry's kind, the
  configuration fields it reads (:func:`rotorloss_drake.config.dataclass_key`,
  written out with ``repr``: deterministic), the versions of this package,
  Drake and numpy, and a fingerprint of this package's source files (any
  edit of the code makes every entry stale: an entry is never older than the
  code that reads it).  The full key text is stored in the entry too and
  compared on reading, so a hash collision cannot return the wrong entry.
- **Storage**: ``numpy.savez`` of the result's arrays and one JSON document
  of its structure (dataclasses by name from a list the caller gives,
  tuples, lists, dicts, numbers, strings); read with
  ``allow_pickle=False``, so reading an entry never runs code.  Written to
  a temporary file in the same folder and moved into place with
  ``os.replace``: a reader (another process, a campaign worker) sees the old
  entry, the new one, or none, never half of one; concurrent writers of the
  same entry write the same bytes, and the last one wins.
- **Trust**: an entry that cannot be read (truncated, corrupt: the zip CRC
  is checked), whose stored key differs, or whose structure does not decode
  is recomputed and overwritten, never used.
- **Off**: ``--no-cache`` on the command line, or ``ROTORLOSS_NO_CACHE=1``
  (inherited by campaign worker processes), or :func:`disabled`.  The
  per-process caches (``KeyedCache``) work either way.

``rotorloss cache info`` and ``rotorloss cache clear`` show and empty it.
"""

import contextlib
import dataclasses as dc
import functools
import hashlib
import io
import json
import os
import shutil
import uuid
import zipfile
from pathlib import Path

import numpy as np

# Bump when the layout of an entry or the meaning of a kind changes.
FORMAT = 1
ENV_DIR = "ROTORLOSS_CACHE_DIR"
ENV_OFF = "ROTORLOSS_NO_CACHE"
_META = "__meta__"
_SUFFIX = ".npz"
CODEGEN = "codegen"  # the generated plant modules (rotorloss_drake.codegen)

# Counters of this process (tests and `cache info` read them).
stats = {"hits": 0, "misses": 0, "rejected": 0, "writes": 0, "write_errors": 0}


class CacheEntryError(ValueError):
    """An entry that is unreadable, stale or of the wrong shape (recomputed)."""


def root_dir() -> Path:
    """The cache's folder (all format versions)."""
    env = os.environ.get(ENV_DIR)
    if env:
        return Path(env).expanduser()
    try:
        import platformdirs
        return Path(platformdirs.user_cache_dir("rotorloss_drake", appauthor=False))
    except ImportError:  # a dependency; this only keeps an old environment working
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                ".cache")
        return Path(base) / "rotorloss_drake"


def entries_dir() -> Path:
    """The folder of this format version's entries."""
    return root_dir() / f"v{FORMAT}"


def enabled() -> bool:
    """False under ``--no-cache`` / ``ROTORLOSS_NO_CACHE`` (any value but '', '0')."""
    return os.environ.get(ENV_OFF, "") in ("", "0")


@contextlib.contextmanager
def disabled():
    """No reading or writing of the persistent cache inside (this process
    and the worker processes it starts)."""
    before = os.environ.get(ENV_OFF)
    os.environ[ENV_OFF] = "1"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(ENV_OFF, None)
        else:
            os.environ[ENV_OFF] = before


@functools.lru_cache(maxsize=1)
def fingerprint() -> str:
    """Versions of this package, Drake and numpy, and a hash of this
    package's ``.py`` files (name and content)."""
    import importlib.metadata as md
    h = hashlib.sha256()
    for name in ("rotorloss_drake", "drake", "numpy"):
        try:
            v = md.version(name)
        except md.PackageNotFoundError:
            v = "unknown"
        h.update(f"{name}={v}\n".encode())
    pkg = Path(__file__).resolve().parent
    for p in sorted(pkg.rglob("*.py")):
        h.update(p.relative_to(pkg).as_posix().encode() + b"\0")
        h.update(p.read_bytes() + b"\0")
    return h.hexdigest()


def key_text(kind: str, material) -> str:
    """The full key of an entry: format, kind, code fingerprint and the
    fields read (``material``: plain nested tuples of numbers and strings)."""
    return repr((FORMAT, kind, fingerprint(), material))


def entry_path(kind: str, material) -> Path:
    digest = hashlib.sha256(key_text(kind, material).encode()).hexdigest()[:32]
    return entries_dir() / kind / f"{digest}{_SUFFIX}"


# --- the codec: a result as (JSON tree, arrays) and back ----------------------------------

def _encode(o, arrays: dict, types: dict):
    if o is None or isinstance(o, (bool, str)):
        return o
    if isinstance(o, (int, float)) and not isinstance(o, np.generic):
        return o  # JSON keeps int vs float; repr round-trips every float (NaN/inf too)
    if isinstance(o, np.ndarray) or isinstance(o, np.generic):
        a = np.asarray(o)
        if a.dtype.hasobject:
            raise TypeError("object arrays are not cached")
        name = f"a{len(arrays)}"
        arrays[name] = a
        return {"@s" if isinstance(o, np.generic) else "@a": name}
    if isinstance(o, tuple):
        return {"@t": [_encode(v, arrays, types) for v in o]}
    if isinstance(o, list):
        return [_encode(v, arrays, types) for v in o]
    if isinstance(o, dict):
        return {"@d": [[_encode(k, arrays, types), _encode(v, arrays, types)]
                       for k, v in o.items()]}
    if dc.is_dataclass(o) and not isinstance(o, type):
        name = type(o).__name__
        if types.get(name) is not type(o):
            raise TypeError(f"{name} is not among the cached types")
        return {"@c": name, "f": {f.name: _encode(getattr(o, f.name), arrays, types)
                                  for f in dc.fields(o) if f.init}}
    raise TypeError(f"cannot cache a {type(o).__name__}")


def _decode(t, arrays, types: dict):
    if t is None or isinstance(t, (bool, str, int, float)):
        return t
    if isinstance(t, list):
        return [_decode(v, arrays, types) for v in t]
    if not isinstance(t, dict) or len(t) not in (1, 2):
        raise CacheEntryError("bad node")
    if "@a" in t:
        return np.array(arrays[t["@a"]])
    if "@s" in t:
        return arrays[t["@s"]][()]
    if "@t" in t:
        return tuple(_decode(v, arrays, types) for v in t["@t"])
    if "@d" in t:
        return {_decode(k, arrays, types): _decode(v, arrays, types) for k, v in t["@d"]}
    if "@c" in t:
        cls = types.get(t["@c"])
        if cls is None:
            raise CacheEntryError(f"unexpected type {t['@c']!r}")
        fields = {k: _decode(v, arrays, types) for k, v in t["f"].items()}
        if set(fields) != {f.name for f in dc.fields(cls) if f.init}:
            raise CacheEntryError(f"fields of {t['@c']} differ")
        return cls(**fields)
    raise CacheEntryError("bad node")


def _read(path: Path, key: str, kind: str, types: dict):
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {n: z[n] for n in z.files}  # reads every member: the CRCs are checked
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as e:
        raise CacheEntryError(f"unreadable: {e}") from None
    try:
        meta = json.loads(arrays.pop(_META).tobytes().decode("utf-8"))
    except (KeyError, ValueError, UnicodeDecodeError) as e:
        raise CacheEntryError(f"no metadata: {e}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("kind") != kind \
            or meta.get("key") != key:
        raise CacheEntryError("stale or foreign entry")
    try:
        return _decode(meta["value"], arrays, types)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise CacheEntryError(f"does not decode: {e}") from None


def _write(path: Path, key: str, kind: str, value, types: dict) -> None:
    arrays = {}
    tree = _encode(value, arrays, types)
    meta = json.dumps({"format": FORMAT, "kind": kind, "key": key, "value": tree})
    arrays[_META] = np.frombuffer(meta.encode("utf-8"), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.stem}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp"
    try:
        with open(tmp, "wb") as f:
            f.write(buf.getvalue())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def fetch(kind: str, material, compute, types=()):
    """``compute()``, or its value stored under (``kind``, ``material``).

    ``types``: the dataclasses the value may hold (only these are rebuilt
    from an entry).  An entry that fails to read, is stale or does not
    decode is recomputed and overwritten.  With the cache off this is
    ``compute()``.  A failure to write (a read-only or full disk) only
    loses the entry."""
    if not enabled():
        return compute()
    types = {t.__name__: t for t in types}
    key = key_text(kind, material)
    path = entry_path(kind, material)
    if path.exists():
        try:
            value = _read(path, key, kind, types)
            stats["hits"] += 1
            return value
        except CacheEntryError:
            stats["rejected"] += 1
    stats["misses"] += 1
    value = compute()
    try:
        _write(path, key, kind, value, types)
        stats["writes"] += 1
    except OSError:
        stats["write_errors"] += 1
    return value


def info() -> dict:
    """What is stored: the folder, and entries and bytes per kind."""
    root = root_dir()
    kinds = {}
    if entries_dir().is_dir():
        for d in sorted(p for p in entries_dir().iterdir() if p.is_dir()):
            files = [p for p in d.iterdir() if p.suffix == _SUFFIX and not p.name.startswith(".")]
            kinds[d.name] = {"entries": len(files),
                             "bytes": int(sum(p.stat().st_size for p in files))}
    others = [p.name for p in root.iterdir()
              if p.name not in (entries_dir().name, CODEGEN)] if root.is_dir() else []
    gen = root / CODEGEN
    compiled = sorted(p.name for p in gen.glob("plant_*.py")) if gen.is_dir() else []
    return {"directory": str(root), "format": FORMAT, "enabled": enabled(),
            "kinds": kinds, "entries": sum(k["entries"] for k in kinds.values()),
            "bytes": sum(k["bytes"] for k in kinds.values()),
            "other_formats": sorted(others), "compiled_plant_modules": compiled}


def clear() -> dict:
    """Remove every entry (all format versions); returns what was there."""
    before = info()
    root = root_dir()
    if root.is_dir():
        for p in root.iterdir():
            if p.is_dir() and (p.name == CODEGEN
                               or (p.name.startswith("v") and p.name[1:].isdigit())):
                shutil.rmtree(p, ignore_errors=True)
    return before
