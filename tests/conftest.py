"""Test-wide settings: a non-interactive matplotlib backend (the library
never chooses one; the CLI sets Agg for its own runs)."""

import os
import shutil

os.environ.setdefault("MPLBACKEND", "Agg")


def chromium_path():
    """The system Chromium (Debian's chromium, which .ci/run installs), or None."""
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    return None
