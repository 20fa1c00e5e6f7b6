"""Reading a YAML file with one-line errors, and typed checks of what it holds.

Pure Python (no pydrake).  The reader is strict on purpose (see
``docs/input_contract.md``): a file is at most :data:`MAX_YAML_BYTES`, must be
UTF-8 text, and may not use anchors, aliases, merge keys or duplicate keys -
none of the schemas needs them, and aliases let a few hundred bytes expand
into gigabytes.  Every value quoted in an error is shortened by :func:`short`.
"""

import dataclasses as dc
import difflib
import math
import os
import re
import stat
import typing
from numbers import Integral, Real

import yaml

# Largest YAML file read [bytes]: a configuration or a world is a few kB.
MAX_YAML_BYTES = 1_000_000
# Longest quotation of a user's value in an error message [characters].
MAX_QUOTE = 80


def short(value, limit: int = MAX_QUOTE) -> str:
    """``repr(value)`` cut to ``limit`` characters (a bad value is quoted, not dumped)."""
    if value is None:
        return "null"
    if isinstance(value, float) and not math.isfinite(value):
        text = {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan")
    else:
        text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_line(text, limit: int = 300) -> str:
    """``text`` on one line (whitespace runs collapsed), at most ``limit`` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


# -- the strict loader --------------------------------------------------------
class _StrictLoader(yaml.SafeLoader):
    """SafeLoader without anchors, aliases, merge keys or duplicate keys, and
    with YAML 1.2 floats (``1e8``, ``1.0e-3``: PyYAML's 1.1 rules read them as
    text; Drake's typed loader reads them as numbers)."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            raise yaml.composer.ComposerError(
                None, None, "YAML anchors and aliases (& and *) are not allowed: write each "
                "value out", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise yaml.constructor.ConstructorError(
                        None, None, "YAML merge keys (<<) are not allowed", key_node.start_mark)
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:  # an unhashable key: SafeLoader says so below
                    continue
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {short(key)}: give each key once",
                        key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def _yaml_problem(e: yaml.YAMLError) -> str:
    """One line from a PyYAML error: what is wrong and where."""
    if isinstance(e, yaml.reader.ReaderError):
        return f"contains a control character (code {e.character:#x}) at character " \
               f"{e.position}: not a text file"
    problem = getattr(e, "problem", None) or getattr(e, "context", None) or str(e)
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
    return one_line(problem, 160) + where


def _read_text(path, what: str, error) -> str:
    """The text of ``path``: a regular file (or a pipe) of UTF-8, at most
    MAX_YAML_BYTES; every failure is ``error`` naming the file."""
    name = one_line(os.fspath(path), 160)
    try:
        with open(path, "rb") as f:
            st = os.fstat(f.fileno())
            if stat.S_ISDIR(st.st_mode):
                raise error(f"{what} {name} is a directory: give a YAML file")
            if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
                raise error(f"{what} {name} is not a regular file")
            if st.st_size > MAX_YAML_BYTES:
                raise error(f"{what} {name} is {st.st_size} bytes: larger than the "
                            f"{MAX_YAML_BYTES // 1000} kB limit (a {what} is a few kB)")
            data = f.read(MAX_YAML_BYTES + 1)
    except FileNotFoundError:
        raise error(f"{what} {name} does not exist")
    except IsADirectoryError:
        raise error(f"{what} {name} is a directory: give a YAML file")
    except PermissionError:
        raise error(f"{what} {name} cannot be read: permission denied")
    except OSError as e:
        raise error(f"{what} {name} cannot be read: {e.strerror or one_line(e, 80)}")
    if len(data) > MAX_YAML_BYTES:
        raise error(f"{what} {name} is larger than the {MAX_YAML_BYTES // 1000} kB limit "
                    f"(a {what} is a few kB)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{what} {name} is not UTF-8 text (byte {data[e.start]:#04x} at offset "
                    f"{e.start}): give a YAML text file")
    if "\x00" in text:
        raise error(f"{what} {name} contains NUL bytes: not a text file")
    return text


def read_yaml_text(path, what: str, error=ValueError):
    """``(text, data)``: the text of ``path`` and its parsed YAML (``None`` for
    an empty file); ``error(...)`` naming ``what`` (e.g. "world file") and the
    file for every problem - missing, a directory, unreadable, too large, not
    UTF-8, not valid YAML, anchors/aliases, duplicate keys."""
    text = _read_text(path, what, error)
    name = one_line(os.fspath(path), 160)
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as e:
        raise error(f"{what} {name} is not valid YAML: {_yaml_problem(e)}")
    except RecursionError:
        raise error(f"{what} {name} is nested too deeply to be read")
    return text, data


def read_yaml(path, what: str, error=ValueError):
    """The parsed YAML of ``path`` (see :func:`read_yaml_text`)."""
    return read_yaml_text(path, what, error)[1]


# -- typed checks ---------------------------------------------------------------
def is_number(v) -> bool:
    """A real number that is not a bool."""
    return isinstance(v, Real) and not isinstance(v, bool)


def is_finite(v) -> bool:
    """A finite real number (an integer too large for a float is not)."""
    try:
        return is_number(v) and math.isfinite(v)
    except OverflowError:
        return False


def is_integer(v) -> bool:
    return isinstance(v, Integral) and not isinstance(v, bool)


def _type_text(t) -> str:
    if t is float:
        return "a number"
    if t is int:
        return "an integer"
    if t is bool:
        return "true or false"
    if t is str:
        return "a text"
    if typing.get_origin(t) in (list, typing.List):
        (inner,) = typing.get_args(t) or (typing.Any,)
        if typing.get_origin(inner) in (list, typing.List):
            return "a list of lists of numbers"
        return "a list of numbers" if inner in (float, int) else "a list"
    return getattr(t, "__name__", str(t))


def _mismatch(v, t, here: str):
    """None if ``v`` has type ``t``, else ``(path, value, t)`` of the first
    element that does not (``bounds[5]``, ``pillars[0][2]``)."""
    if typing.get_origin(t) in (list, typing.List):
        if not isinstance(v, list):
            return here, v, t
        (inner,) = typing.get_args(t) or (typing.Any,)
        for i, e in enumerate(v):
            bad = None if inner is typing.Any else _mismatch(e, inner, f"{here}[{i}]")
            if bad:
                return bad
        return None
    ok = {float: lambda x: is_number(x) and (isinstance(x, float) or is_finite(x)),
          int: is_integer, bool: lambda x: isinstance(x, bool),
          str: lambda x: isinstance(x, str)}.get(t, lambda x: True)(v)
    return None if ok else (here, v, t)


def _is_group(t) -> bool:
    """A dataclass or a pydrake struct: a group of keys, not a value."""
    return dc.is_dataclass(t) or hasattr(t, "__fields__")


def _schema_fields(schema):
    """``(names, hints)`` of a dataclass or a pydrake struct (e.g. SimulatorConfig)."""
    if hasattr(schema, "__fields__") and not dc.is_dataclass(schema):
        hints = {f.name: f.type for f in schema.__fields__}
        return list(hints), hints
    hints = typing.get_type_hints(schema)
    return [f.name for f in dc.fields(schema)], hints


def _key_paths(schema, path: str = "", depth: int = 0):
    """Every key of ``schema`` and of its groups, as (dotted path, leaf name)."""
    names, hints = _schema_fields(schema)
    out = []
    for n in names:
        here = f"{path}.{n}" if path else n
        out.append((here, n))
        if _is_group(hints[n]) and depth < 8:
            out += _key_paths(hints[n], here, depth + 1)
    return out


def suggest_key(key, schema, path: str = "", root=None, root_path: str = ""):
    """The keys an unknown ``key`` under ``path`` (keys of ``schema``) most
    likely meant, as dotted paths (empty if none is close): the same name in
    a group below ``path`` (``planner.seed`` -> ``planner.rrt.seed``), else a
    close spelling at ``path`` or below (``difflib.get_close_matches``),
    else the same name anywhere in ``root`` (the whole schema, whose keys
    start at ``root_path``)."""
    if not isinstance(key, str) or not key:
        return []
    k = key.strip().lower().replace("-", "_")
    local = [(p, n) for p, n in _key_paths(schema, path) if p != f"{path}.{key}"]
    same = [p for p, n in local if n.lower() == k]
    if same:
        return same[:3]
    names, _ = _schema_fields(schema)
    close = difflib.get_close_matches(k, names, n=3, cutoff=0.6)
    if close:
        return [f"{path}.{c}" if path else c for c in close]
    leaves = {}
    for p, n in local:
        leaves.setdefault(n, []).append(p)
    close = difflib.get_close_matches(k, list(leaves), n=2, cutoff=0.75)
    if close:
        return [p for c in close for p in leaves[c]][:3]
    if root is not None and root is not schema:
        same = [p for p, n in _key_paths(root, root_path) if n.lower() == k]
        return same[:3]
    return []


def unknown_key_text(here: str, suggestions, allowed, path: str = "") -> str:
    """``unknown key 'x.y': did you mean x.z?`` (or the allowed keys, with no
    suggestion)."""
    if suggestions:
        return f"unknown key {short(here)}: did you mean {' or '.join(suggestions)}?"
    return (f"unknown key {short(here)}: allowed keys"
            f"{' under ' + repr(path) if path else ''} are {', '.join(map(str, allowed))}")


def check_types(data, schema, where: str, error=ValueError, path: str = "", root=None) -> None:
    """Raise ``error`` for the first key of ``data`` (parsed YAML) that the
    dataclass ``schema`` lacks, or whose value has the wrong type.  ``where``
    names the file in the message; an unknown key close to a real one
    (:func:`suggest_key`) says "did you mean ...?"."""
    if not isinstance(data, dict):
        raise error(f"{where}: {path or 'the file'} must be a mapping of keys"
                    f"{' (or left out)' if path else ''}, got {short(data)}")
    root = (schema, path) if root is None else root  # the whole schema and its path
    names, hints = _schema_fields(schema)
    for key, value in data.items():
        here = f"{path}.{key}" if path else str(key)
        if key not in names:
            hint = suggest_key(key, schema, path, *root)
            raise error(f"{where}: {unknown_key_text(here, hint, names, path)}")
        t = hints[key]
        if _is_group(t):
            check_types(value, t, where, error, here, root)
        else:
            bad = _mismatch(value, t, here)
            if bad:
                at, v, want = bad
                raise error(f"{where}: {at} = {short(v)}: must be {_type_text(want)}"
                            + (f" ({here} is {_type_text(t)})" if at != here else ""))


def check_number(name: str, v, lo=None, hi=None, *, lo_open: bool = False,
                 hi_open: bool = False, integer: bool = False, allow_inf: bool = False,
                 unit: str = "", error=ValueError):
    """Raise ``error`` unless ``v`` is a finite number (an integer with
    ``integer``) in the given interval.  Written so that NaN fails."""
    ok = is_integer(v) if integer else (is_finite(v) or (allow_inf and v == math.inf))
    if ok:
        f = v if integer else float(v)
        ok = ((lo is None or (f > lo if lo_open else f >= lo))
              and (hi is None or (f < hi if hi_open else f <= hi)))
    if not ok:
        allowed = range_text(lo, hi, lo_open, hi_open, integer, allow_inf, unit)
        raise error(f"{name} = {short(v)}: must be {allowed}")
    return v


def range_text(lo=None, hi=None, lo_open=False, hi_open=False, integer=False,
               allow_inf=False, unit="") -> str:
    """E.g. "a finite number > 0 and <= 600 s", "an integer >= 1"."""
    kind = "an integer" if integer else ("a number" if allow_inf else "a finite number")
    g = (lambda x: f"{x:d}") if integer else (lambda x: f"{x:g}")
    u = f" {unit}" if unit else ""
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {g(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {g(hi)}")
    text = f"{kind} {' and '.join(parts)}{u}" if parts else kind
    return text + (" (or .inf)" if allow_inf else "")


def check_numbers(name: str, v, n=None, lo=None, hi=None, *, lo_open=False, unit="",
                  error=ValueError):
    """Raise ``error`` unless ``v`` is a list of ``n`` (any count if None)
    finite numbers, each in the interval."""
    if not (isinstance(v, (list, tuple)) and (n is None or len(v) == n)):
        raise error(f"{name} = {short(v)}: must be a list of "
                    f"{'' if n is None else f'{n} '}numbers")
    for i, x in enumerate(v):
        check_number(f"{name}[{i}]", x, lo, hi, lo_open=lo_open, unit=unit, error=error)
    return v
