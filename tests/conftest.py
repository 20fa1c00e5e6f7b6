"""Test-wide settings: a non-interactive matplotlib backend (the library
never chooses one; the CLI sets Agg for its own runs), and a persistent
cache (rotorloss_drake.cache) of the session's own: a fresh temporary
folder, never the user's cache, removed at exit (subprocesses inherit it)."""

import atexit
import os
import shutil
import tempfile

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

_cache_dir = tempfile.mkdtemp(prefix="rotorloss-test-cache-")
os.environ["ROTORLOSS_CACHE_DIR"] = _cache_dir
os.environ.pop("ROTORLOSS_NO_CACHE", None)
atexit.register(shutil.rmtree, _cache_dir, True)


@pytest.fixture
def chromium():
    """The system's Chromium (.ci/run installs Debian's; nothing is
    downloaded), or the test skips, saying so."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("Chromium not installed (.ci/run installs Debian's chromium)")
