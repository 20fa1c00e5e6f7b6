"""Output files of a command: checked before any work, written all or none.

Every output path (``--plot``, ``--html``, ``--out``) is declared with
:meth:`Outputs.file` or :meth:`Outputs.directory` while the arguments are
checked; that checks the path (not a directory where a file is wanted, not
a file where a directory is wanted, not a device, in a writable directory -
probed by creating and removing a temporary file there) and raises
:class:`OutputError` naming the option and the path.  The work then writes
into a hidden staging directory next to each target (:meth:`Outputs.stage`),
and :meth:`Outputs.commit` moves every staged file into place with
``os.replace`` once everything has succeeded.  An error or Ctrl-C before
that removes the staging directories: no new file is left behind.
Missing parent directories are created at commit.
"""

import os
import shutil
import stat
import tempfile

from ..yamlio import one_line

# Image types the figures may be written as (matplotlib infers the format
# from the suffix); a --plot FILE without a suffix gets .png.
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
STAGE_PREFIX = ".rotorloss-partial-"


class OutputError(ValueError):
    """An output path that cannot be written."""


def _name(path) -> str:
    return one_line(os.fspath(path), 160) or "''"


def _existing_ancestor(path: str) -> str:
    """The nearest existing path at or above ``path`` (absolute)."""
    p = os.path.abspath(path)
    while not os.path.lexists(p):
        parent = os.path.dirname(p)
        if parent == p:
            break
        p = parent
    return p


class Target:
    """One declared output: ``kind`` "file" or "dir", ``final`` as the user wrote it."""

    def __init__(self, option: str, final: str, kind: str, anchor: str):
        self.option, self.final, self.kind, self.anchor = option, final, kind, anchor
        self.stage_dir = None

    def final_of(self, staged) -> str:
        """The final path of a file written at ``staged`` (inside the stage)."""
        if self.kind == "file":
            return self.final
        rel = os.path.relpath(os.fspath(staged), self.stage_dir)
        return os.path.join(self.final, rel)


class Outputs:
    """The outputs of one command (see the module docstring)."""

    def __init__(self):
        self.targets = []
        self._committed = False

    # -- declaring -------------------------------------------------------------
    def file(self, option: str, path, image: bool = False) -> Target:
        """Declare an output file; with ``image``, a missing suffix becomes .png
        and the suffix must be one of IMAGE_SUFFIXES."""
        path = os.fspath(path)
        if not path.strip():
            raise OutputError(f"{option} {_name(path)}: give a file name")
        self._regular_or_new(option, path)
        if image:
            suffix = os.path.splitext(path)[1].lower()
            if suffix == "":
                path = path + ".png"
                self._regular_or_new(option, path)
            elif suffix not in IMAGE_SUFFIXES:
                raise OutputError(f"{option} {_name(path)}: unknown image type "
                                  f"{one_line(suffix, 20)!r}; use .png (or "
                                  f"{', '.join(IMAGE_SUFFIXES[1:])})")
        anchor = _existing_ancestor(os.path.dirname(os.path.abspath(path)))
        return self._add(Target(option, path, "file", anchor))

    @staticmethod
    def _regular_or_new(option, path):
        if path.endswith(("/", os.sep)) or os.path.isdir(path):
            raise OutputError(f"{option} {_name(path)}: is a directory; give a file name")
        if os.path.lexists(path):
            st = os.stat(path) if os.path.exists(path) else os.lstat(path)
            if not stat.S_ISREG(st.st_mode):
                raise OutputError(f"{option} {_name(path)}: exists and is not a regular file; "
                                  "give a new file name")

    def directory(self, option: str, path) -> Target:
        """Declare an output directory (created at commit if missing)."""
        path = os.fspath(path)
        if not path.strip():
            raise OutputError(f"{option} {_name(path)}: give a directory")
        if os.path.lexists(path) and not os.path.isdir(path):
            raise OutputError(f"{option} {_name(path)}: exists and is not a directory")
        anchor = _existing_ancestor(path)
        return self._add(Target(option, path, "dir", anchor))

    def _add(self, t: Target) -> Target:
        if not os.path.isdir(t.anchor):
            raise OutputError(f"{t.option} {_name(t.final)}: {_name(t.anchor)} is not a "
                              "directory")
        try:  # the only sure test of writability (root, read-only mounts, /proc)
            fd, probe = tempfile.mkstemp(prefix=STAGE_PREFIX, dir=t.anchor)
            os.close(fd)
            os.unlink(probe)
        except OSError as e:
            raise OutputError(f"{t.option} {_name(t.final)}: cannot write in "
                              f"{_name(t.anchor)} ({e.strerror or one_line(e, 80)})")
        real = os.path.realpath(t.final)
        for other in self.targets:
            if os.path.realpath(other.final) == real:
                raise OutputError(f"{t.option} {_name(t.final)}: the same path as "
                                  f"{other.option}; give each output its own path")
        self.targets.append(t)
        return t

    # -- writing ---------------------------------------------------------------
    def stage(self, t: Target) -> str:
        """Where to write ``t`` now: a file path, or a directory (for "dir")."""
        if t.stage_dir is None:
            t.stage_dir = tempfile.mkdtemp(prefix=STAGE_PREFIX, dir=t.anchor)
        if t.kind == "file":
            return os.path.join(t.stage_dir, os.path.basename(t.final))
        return t.stage_dir

    def commit(self) -> None:
        """Move every staged file to its final path (``os.replace``)."""
        for t in self.targets:
            if t.stage_dir is None:
                continue
            if t.kind == "file":
                moves = [(self.stage(t), t.final)]
            else:
                moves = [(os.path.join(t.stage_dir, n), os.path.join(t.final, n))
                         for n in sorted(os.listdir(t.stage_dir))]
            for src, dst in moves:
                if not os.path.exists(src):
                    continue
                parent = os.path.dirname(os.path.abspath(dst))
                os.makedirs(parent, exist_ok=True)
                if os.path.isdir(src):
                    shutil.copytree(src, dst, dirs_exist_ok=True)
                    continue
                try:
                    os.replace(src, dst)
                except OSError as e:
                    if e.errno != 18:  # EXDEV: another file system, copy then rename
                        raise
                    tmp = dst + ".rotorloss-tmp"
                    shutil.copy2(src, tmp)
                    os.replace(tmp, dst)
        self._committed = True
        self.discard()

    def discard(self) -> None:
        """Remove every staging directory (and what was written there)."""
        for t in self.targets:
            if t.stage_dir is not None:
                shutil.rmtree(t.stage_dir, ignore_errors=True)
                t.stage_dir = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.discard()
        return False


def format_value(v, unit: str = "") -> str:
    """A measure for a human table: None as "never", a list as a 3-decimal
    tuple, a bool as yes/no, a number to 3 decimals, then ``unit``."""
    if v is None:
        return "never"
    if isinstance(v, list):
        return "(" + ", ".join(f"{x:.3f}" for x in v) + ")" + unit
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{v:.3f}{unit}"
