"""Test-wide settings: a non-interactive matplotlib backend (the library
never chooses one; the CLI sets Agg for its own runs)."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
