"""Test-wide settings: a non-interactive matplotlib backend (the library
never chooses one; the CLI sets Agg for its own runs), and a persistent
cache (rotorloss_drake.cache) of the session's own: a fresh temporary
folder, never the user's cache, removed at exit (subprocesses inherit it).
Under pytest-xdist (the default run, ``-n auto``) the workers share the
controller's folder, so each design and calibration is computed once per run
(the cache writes are atomic, ``os.replace``)."""

import atexit
import os
import shutil
import tempfile

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

if os.environ.get("PYTEST_XDIST_WORKER") and os.environ.get("_ROTORLOSS_TEST_CACHE_DIR"):
    # An xdist worker: the controller made the folder and removes it.
    os.environ["ROTORLOSS_CACHE_DIR"] = os.environ["_ROTORLOSS_TEST_CACHE_DIR"]
else:
    _cache_dir = tempfile.mkdtemp(prefix="rotorloss-test-cache-")
    os.environ["ROTORLOSS_CACHE_DIR"] = os.environ["_ROTORLOSS_TEST_CACHE_DIR"] = _cache_dir
    atexit.register(shutil.rmtree, _cache_dir, True)
os.environ.pop("ROTORLOSS_NO_CACHE", None)


@pytest.fixture
def chromium():
    """The system's Chromium (.ci/run installs Debian's; nothing is
    downloaded), or the test skips, saying so."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("Chromium not installed (.ci/run installs Debian's chromium)")
