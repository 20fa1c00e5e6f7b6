"""A progress bar on stderr for long work; quiet when stderr is not a terminal."""

import contextlib
import sys


@contextlib.contextmanager
def progress_bar(desc: str, total: int, quiet: bool = False):
    """Yields ``update(i, total)``; a tqdm bar only on an interactive stderr."""
    if quiet or not sys.stderr.isatty():
        yield None
        return
    try:
        from tqdm import tqdm
    except ImportError:  # the bar is a nicety, never a requirement
        yield None
        return
    bar = tqdm(total=total, desc=desc, file=sys.stderr, leave=False)
    last = [0]

    def update(i, n):
        bar.update(i - last[0])
        last[0] = i

    try:
        yield update
    finally:
        bar.close()
