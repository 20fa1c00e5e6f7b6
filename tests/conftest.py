"""Test-wide settings: a non-interactive matplotlib backend (the library
never chooses one; the CLI sets Agg for its own runs)."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

# The persistent cache (rotorloss_drake.cache) of the test session lives in a
# fresh temporary folder, never in the user's own cache; it is removed at exit.
if "ROTORLOSS_CACHE_DIR" not in os.environ or os.environ.get("CI"):
    import atexit
    import shutil
    import tempfile

    _cache_dir = tempfile.mkdtemp(prefix="rotorloss-test-cache-")
    os.environ["ROTORLOSS_CACHE_DIR"] = _cache_dir
    atexit.register(shutil.rmtree, _cache_dir, True)
