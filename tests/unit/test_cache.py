"""The persistent cache (rotorloss_drake.cache): entries round-trip exactly,
a corrupt, stale or foreign entry is recomputed (never used), concurrent
writers leave whole entries, and a warm run gives the cold run's results
(designs, FLY calibration and library flights, swing library, a mission's
JSON) bit for bit.

Each test points ROTORLOSS_CACHE_DIR at its own empty folder and empties
the per-process caches, so "cold" means computed and "warm" means read
from disk."""

import contextlib
import dataclasses as dc
import json
import math
import multiprocessing
import os

import numpy as np
import pytest

from rotorloss_drake import cache


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv(cache.ENV_DIR, str(d))
    monkeypatch.delenv(cache.ENV_OFF, raising=False)
    _forget_in_process()
    yield d
    _forget_in_process()


def _forget_in_process():
    from rotorloss_drake import envelope, equilibrium
    from rotorloss_drake.control import design
    from rotorloss_drake.planning import planner
    for c in (design._DESIGNS, planner._STEERS, envelope._LIBRARIES, equilibrium._EQUILIBRIA):
        c.clear()


@dc.dataclass
class _Leaf:
    a: np.ndarray
    s: float
    n: object = None


@dc.dataclass(frozen=True)
class _Node:
    key: tuple
    leaves: list


def _sample():
    return {"node": _Node((1, "x"), [_Leaf(np.arange(6.0).reshape(2, 3), 0.1 + 0.2),
                                     _Leaf(np.array([np.nan, np.inf, -0.0]), math.inf,
                                           np.float64(1e-300))]),
            (3, 1.5): [np.int64(7), True, None, "text", 2, 2.0],
            "empty": np.zeros((0, 4))}


def _calls(value):
    n = {"calls": 0}

    def compute():
        n["calls"] += 1
        return value
    return n, compute


def _same(a, b):
    """Equal values of equal types, arrays bit for bit (NaN too)."""
    assert type(a) is type(b), (type(a), type(b))
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert a.tobytes() == b.tobytes()
    elif isinstance(a, np.generic):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    elif isinstance(a, dict):
        assert list(a) == list(b)
        for k in a:
            _same(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _same(x, y)
    elif dc.is_dataclass(a):
        for f in dc.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name))
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b)
    else:
        assert a == b


def test_an_entry_round_trips_exactly_and_is_read_not_recomputed(cache_dir):
    n, compute = _calls(_sample())
    v1 = cache.fetch("test", ("k", 1.0), compute, types=(_Leaf, _Node))
    v2 = cache.fetch("test", ("k", 1.0), compute, types=(_Leaf, _Node))
    assert n["calls"] == 1  # the second came from disk
    _same(v1, v2)
    files = list((cache_dir / f"v{cache.FORMAT}" / "test").iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"  # no temporary file left
    # Another key is another entry.
    cache.fetch("test", ("k", 2.0), compute, types=(_Leaf, _Node))
    assert n["calls"] == 2


def _corrupt_truncate(p):
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _corrupt_flip(p):
    b = bytearray(p.read_bytes())
    i = b.find(np.arange(6.0).tobytes())  # inside the first array's stored bytes
    assert i > 0
    b[i + 3] ^= 0xFF
    p.write_bytes(bytes(b))


def _corrupt_garbage(p):
    p.write_bytes(b"not a zip file at all")


def _corrupt_foreign_key(p):
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays["__meta__"].tobytes())
    meta["key"] = meta["key"].replace("'k'", "'other'")
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(p, **arrays)


def _corrupt_unknown_type(p):
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    text = arrays["__meta__"].tobytes().decode().replace('"_Leaf"', '"Popen"')
    arrays["__meta__"] = np.frombuffer(text.encode(), np.uint8)
    np.savez(p, **arrays)


@pytest.mark.parametrize("corrupt", [_corrupt_truncate, _corrupt_flip, _corrupt_garbage,
                                     _corrupt_foreign_key, _corrupt_unknown_type])
def test_a_corrupt_or_stale_entry_is_recomputed_and_replaced(cache_dir, corrupt):
    n, compute = _calls(_sample())
    cache.fetch("test", ("k", 1.0), compute, types=(_Leaf, _Node))
    (path,) = (cache_dir / f"v{cache.FORMAT}" / "test").iterdir()
    corrupt(path)
    rejected = cache.stats["rejected"]
    v = cache.fetch("test", ("k", 1.0), compute, types=(_Leaf, _Node))
    assert n["calls"] == 2 and cache.stats["rejected"] == rejected + 1
    _same(v, _sample())
    # The entry was rewritten whole: the next read uses it.
    _same(cache.fetch("test", ("k", 1.0), compute, types=(_Leaf, _Node)), _sample())
    assert n["calls"] == 2


def test_a_code_change_makes_entries_stale(cache_dir, monkeypatch):
    n, compute = _calls([1.0])
    cache.fetch("test", "k", compute)
    monkeypatch.setattr(cache, "fingerprint", lambda: "another version of the code")
    cache.fetch("test", "k", compute)
    assert n["calls"] == 2


def test_off_means_computed_and_nothing_written(cache_dir):
    n, compute = _calls([1.0])
    with cache.disabled():
        assert not cache.enabled()
        cache.fetch("test", "k", compute)
        cache.fetch("test", "k", compute)
    assert n["calls"] == 2 and not cache_dir.exists()
    assert cache.enabled()  # restored


def test_a_value_that_cannot_be_stored_is_refused_at_the_write():
    with pytest.raises(TypeError):
        cache._encode(object(), {}, {})
    with pytest.raises(TypeError):  # a dataclass not among the types given
        cache._encode(_Leaf(np.zeros(1), 0.0), {}, {})


def _writer(d, go, stop):
    os.environ[cache.ENV_DIR] = d
    go.wait(60)
    for _ in range(100000):  # until the reader has seen enough (or 60 s)
        v = cache.fetch("race", "k", _sample, types=(_Leaf, _Node))
        _same(v, _sample())
        cache._write(cache.entry_path("race", "k"), cache.key_text("race", "k"), "race",
                     _sample(), {"_Leaf": _Leaf, "_Node": _Node})
        if stop.is_set():
            return


def test_concurrent_writers_leave_whole_entries(cache_dir):
    """Campaign workers (spawned processes) writing one entry at once: every
    read, in them and here, is a whole entry.  The writers start together and
    write until this reader has read the entry 30 times while they write (no
    timing assumption: on a loaded machine they write for longer)."""
    import time
    ctx = multiprocessing.get_context("spawn")
    go, stop = ctx.Event(), ctx.Event()
    procs = [ctx.Process(target=_writer, args=(str(cache_dir), go, stop)) for _ in range(3)]
    for p in procs:
        p.start()
    rejected = cache.stats["rejected"]
    seen = 0
    go.set()
    deadline = time.monotonic() + 60.0
    try:
        while seen < 30 and time.monotonic() < deadline and any(p.is_alive() for p in procs):
            if cache.entry_path("race", "k").exists():
                _same(cache.fetch("race", "k", lambda: pytest.fail("recomputed"),
                                  types=(_Leaf, _Node)), _sample())
                seen += 1
    finally:
        stop.set()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    assert seen == 30 and cache.stats["rejected"] == rejected
    assert [f.name for f in (cache_dir / f"v{cache.FORMAT}" / "race").iterdir()] == \
        [cache.entry_path("race", "k").name]  # no temporary file left


def test_cli_cache_info_and_clear(cache_dir, capsys):
    from rotorloss_drake.cli import main
    cache.fetch("test", "k", lambda: [1.0])
    assert main(["cache", "info", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["directory"] == str(cache_dir) and r["kinds"]["test"]["entries"] == 1
    assert main(["cache", "clear"]) == 0
    assert "removed 1 cache entries" in capsys.readouterr().out
    assert main(["cache", "info", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["entries"] == 0


def test_an_equilibrium_from_disk_equals_the_one_solved(cache_dir):
    """The one-rotor minimum-rate equilibrium (a lambda sweep, ~0.7 s) is
    solved once and written (with the sweep's points), then read in another
    process's place without a solve: every field equal, complex eigenvalues
    included."""
    from rotorloss_drake import equilibrium
    cache.stats.update(dict.fromkeys(cache.stats, 0))
    solved = equilibrium.solve_equilibrium([4])
    n = cache.stats["writes"]  # the minimum-rate point and the sweep's points
    assert n >= 1 and cache.stats["misses"] == n
    _forget_in_process()
    read = equilibrium.solve_equilibrium([4])
    assert cache.stats["hits"] == 1 and cache.stats["misses"] == n  # one read, no solve
    assert read.case == solved.case and read.lam == solved.lam
    assert read.stability == solved.stability and read.residual == solved.residual
    for f in ("n", "omega_body", "rotor_speeds", "eigenvalues"):
        np.testing.assert_array_equal(getattr(read, f), getattr(solved, f))
    assert np.iscomplexobj(read.eigenvalues)


def test_a_design_from_disk_equals_the_one_computed(cache_dir):
    from rotorloss_drake.config import Config
    from rotorloss_drake.control.design import design_case
    cfg = Config()
    cold = {c: design_case(c, cfg.vehicle, cfg.controller) for c in [(), (4,), (2, 4), (2, 3, 4)]}
    _forget_in_process()
    hits = cache.stats["hits"]
    warm = {c: design_case(c, cfg.vehicle, cfg.controller) for c in cold}
    assert cache.stats["hits"] >= hits + len(cold)
    for c in cold:
        _same(cold[c], warm[c])


# A smaller world than the README's (its own short route and replan): the same
# code paths, cold and warm, at a fraction of the planning.
_WORLD = """name: small
bounds: [0.0, 8.0, 0.0, 8.0, 0.0, 6.0]
altitude: 3.0
start: [1.0, 1.0]
goal: [6.0, 6.0]
pillars:
  - [4.5, 2.0, 0.6]
"""

# Wall-clock times in a mission's JSON (everything else is simulated time or state).
_WALL_TIME = {"replan_time_s", "calibration_time_s", "planning_time_s"}


def _timing_free(d):
    if isinstance(d, dict):
        return {k: _timing_free(v) for k, v in d.items() if k not in _WALL_TIME}
    if isinstance(d, list):
        return [_timing_free(v) for v in d]
    return d


@pytest.fixture(scope="module")
def mission_runs(tmp_path_factory):
    """``rotorloss mission`` (rotor 4 lost) run cold on an empty cache, then
    warm with the per-process caches emptied: the JSON of each, the cache's
    counters of each run, and the steers and swing libraries each made."""
    from rotorloss_drake import envelope
    from rotorloss_drake.cli import main
    from rotorloss_drake.planning import planner
    tmp = tmp_path_factory.mktemp("mission_cache")
    (tmp / "small.yaml").write_text(_WORLD)
    argv = ["mission", "--failed", "4", "--failure-time", "4", "--world",
            str(tmp / "small.yaml"), "--json", "--quiet"]
    runs = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(cache.ENV_DIR, str(tmp / "cache"))
        mp.delenv(cache.ENV_OFF, raising=False)
        for name in ("cold", "warm"):
            _forget_in_process()
            before = dict(cache.stats)
            out = tmp / f"{name}.json"
            with open(out, "w") as f, contextlib.redirect_stdout(f):
                assert main(argv) == 0
            runs[name] = {"json": json.loads(out.read_text()),
                          "stats": {k: cache.stats[k] - before[k] for k in before},
                          "steers": dict(planner._STEERS._d),
                          "swing": dict(envelope._LIBRARIES._d),
                          "info": cache.info()}
        _forget_in_process()
    return runs


def test_a_warm_mission_reads_every_entry_and_flies_the_cold_one(mission_runs):
    """One test over the two runs (each ~2 min): side by side, the default
    run's workers would otherwise each fly both."""
    _warm_gives_the_cold_missions_json(mission_runs)
    _fly_library_and_calibration_from_disk_equal_the_flown_ones(mission_runs)
    _swing_library_from_disk_equals_the_flown_one(mission_runs)


def _warm_gives_the_cold_missions_json(mission_runs):
    cold, warm = mission_runs["cold"], mission_runs["warm"]
    assert {"design", "fly_library", "swing_library", "route_plan"} <= \
        set(cold["info"]["kinds"])
    assert cold["stats"]["misses"] > 0 and cold["stats"]["hits"] == 0
    # Every design and library of the warm run was read from disk.
    assert warm["stats"]["misses"] == 0 and warm["stats"]["hits"] >= 4
    assert warm["stats"]["rejected"] == 0
    assert _timing_free(warm["json"]) == _timing_free(cold["json"])
    assert warm["json"]["outcome"] == cold["json"]["outcome"]


def _fly_library_and_calibration_from_disk_equal_the_flown_ones(mission_runs):
    """The FLY calibration (delta, T) and library flights of each case of
    the mission (four rotors; rotor 4 lost), flown (cold) and read (warm);
    and a simulated FLY on each is the same flight (reading the library
    leaves the flyer's Simulator as flying it does)."""
    from rotorloss_drake.planning.symmetry import NodeState
    cold, warm = mission_runs["cold"]["steers"], mission_runs["warm"]["steers"]
    # One steer per (configuration, case): the route's tiers may add one
    # for four rotors (a tier is its own configuration).  The warm run reads
    # its route from disk (kind route_plan) and so plans only the damaged
    # case: its steers are the cold run's for rotor 4 lost.
    assert {k[1] for k in cold} == {(), (4,)}
    assert {k[1] for k in warm} == {(4,)} and set(warm) <= set(cold)
    for key in warm:
        a, b = cold[key], warm[key]
        assert b is not a
        assert (b.delta, b.horizon) == (a.delta, a.horizon)
        for k in type(a.library)._STATE:
            _same(getattr(a.library, k), getattr(b.library, k))
        x = a.library.canonical.x.copy()
        x[3:5] += (0.3, -0.2)  # off the library: simulated
        node = NodeState(x, a.library.canonical.filt.copy())
        fa, fb = a(node, (1.0, 0.5)), b(node, (1.0, 0.5))
        assert fa.status == fb.status
        _same(fa.trajectory, fb.trajectory)


def _swing_library_from_disk_equals_the_flown_one(mission_runs):
    from rotorloss_drake.envelope import SwingLibrary
    cold, warm = mission_runs["cold"]["swing"], mission_runs["warm"]["swing"]
    assert len(cold) == 1 and set(cold) == set(warm)
    for key in cold:
        for k in SwingLibrary._STATE:
            _same(getattr(cold[key], k), getattr(warm[key], k))
        assert len(warm[key].flights) == 12


def test_no_cache_reads_and_writes_nothing(cache_dir, capsys):
    from rotorloss_drake.cli import main
    argv = ["simulate", "--failed", "4", "--duration", "0.2", "--json", "--quiet"]
    assert main(argv + ["--no-cache"]) == 0
    assert not cache_dir.exists() and cache.enabled()  # and the switch is restored
    off = json.loads(capsys.readouterr().out)
    _forget_in_process()
    assert main(argv) == 0
    assert cache.info()["kinds"]["design"]["entries"] >= 2  # the nominal and the lost-4 designs
    assert json.loads(capsys.readouterr().out) == off
