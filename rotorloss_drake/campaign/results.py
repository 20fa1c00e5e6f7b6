"""The results directory of a campaign: Parquet part files and ``campaign.json``.

Layout of ``DIR``::

    campaign.json          spec, its hash, the configuration's hash, versions, runs
    results/part-000001-1a2b3c4d.parquet   one file per batch of finished cases
    figures/               (--plot) the recovery map, histograms, failing cases
    .lock                  held while a run writes (one writer per directory)

Each part is written whole to a hidden temporary name in ``results/``
(``pq.write_table``) and then renamed into place with ``os.replace``, which
is atomic on one file system: a run killed at any moment leaves only whole
parts (and at worst a stray ``.tmp-part-*`` file, which every reader
ignores and the next run removes).  Reading takes every ``part-*.parquet``;
a case id that appears in more than one part (a retried error, a merge
interrupted by a kill) keeps the row of the newest part.
"""

import datetime
import fcntl
import functools
import json
import os
import re
import subprocess
import uuid

from ..yamlio import one_line
from .spec import spec_dict

# Every column of a results table, with its type: inputs, then outcome.
COLUMNS = (
    ("case_id", "int"), ("failed", "str"), ("failure_time", "float"), ("speed", "float"),
    ("heading_deg", "float"), ("detection_delay", "float"), ("mass_scale", "float"),
    ("inertia_scale", "float"), ("thrust_coefficient_scale", "float"), ("body_rate", "float"),
    ("body_rate_x", "float"), ("body_rate_y", "float"), ("body_rate_z", "float"),
    ("altitude", "float"), ("world", "str"), ("route_seed", "int"),
    ("route_fraction", "float"),
    ("outcome", "str"), ("crashed", "bool"), ("altitude_lost_m", "float"),
    ("min_altitude_m", "float"),
    ("max_excursion_m", "float"), ("settle_time_s", "float"), ("final_error_m", "float"),
    ("saturation_fraction", "float"), ("speed_at_failure_m_s", "float"),
    ("position_control", "bool"),
    ("mission_outcome", "str"), ("goal_reached", "bool"), ("strike", "bool"),
    ("strike_with", "str"), ("strike_time_s", "float"), ("failure_in_exposure", "bool"),
    ("route_time_s", "float"),
    ("wall_s", "float"), ("error", "str"),
    # Missions with moving obstacles (issue 13): the movers' count, fastest
    # speed and definitions (JSON), the closest approach to one [m], the
    # obstacle replans, and the number of strikes by kind.
    ("movers", "int"), ("mover_speed_max", "float"), ("moving_obstacles", "str"),
    ("min_clearance_moving_m", "float"), ("obstacle_replans", "int"),
    # Failure detection (issue 10; single flights): the detector, the lost
    # set it decided, every rotor it declared faulty, the delay from the
    # failure to the decision [s], rotors declared that did not fail, and
    # whether the decided lost set is the true one.
    ("detector", "str"), ("detected_rotors", "str"), ("detected_faulty", "str"),
    ("detection_delay_s", "float"), ("false_alarms", "int"), ("isolation_correct", "bool"),
    # Single flights: "brake" or "steady" (how the flight cruised before the loss).
    ("cruise", "str"),
    # Missions: what the damaged vehicle did (station, goal, continue, land)
    # and how many inspection points it visited in all.
    ("on_loss", "str"),
    ("inspection_visited", "int"),
    # Missions: was the state really flown at the loss exposed (the swing
    # library's prediction from it; mission.on_loss.loss_state_exposure)?
    ("loss_state_exposed", "bool"),
    # Staged losses: was the case staged, the second set lost and when [s].
    ("staged", "bool"), ("stage_rotors", "str"), ("stage_time_s", "float"),
    # Missions: the swing library's predicted clearance of the first loss's
    # transition and the least clearance flown in it [m] (the predictor's error).
    ("predicted_clearance_m", "float"), ("transition_min_clearance_m", "float"),
    # Single flights: the effectiveness the failed rotors kept (0: lost).
    ("health", "float"),
    # Missions among movers: the candidate flights flown ahead, and the
    # mission time [s] planner.flown_budget was used up (None: never), after
    # which the straight-move model alone decides.
    ("flown_candidates", "int"), ("flown_budget_spent_s", "float"),
    # Missions struck by a mover: the time from the struck mover's last turn
    # to the strike [s] (None: it had not turned) and the turn's angle [deg]
    # (180: a shuttle reversing; mission.strikes.struck_mover).
    ("strike_mover_turned_s", "float"), ("strike_mover_turn_deg", "float"),
)
COLUMN_NAMES = tuple(n for n, _ in COLUMNS)
# Columns that measure time spent, not the case: left out of reproducibility checks.
TIMING_COLUMNS = ("wall_s",)
# Columns added after campaigns were recorded: a part written before them
# reads them as None, which a rerun's value is not compared with.
LATER_COLUMNS = ("loss_state_exposed", "staged", "stage_rotors", "stage_time_s",
                 "predicted_clearance_m", "transition_min_clearance_m", "health",
                 "flown_candidates", "flown_budget_spent_s", "strike_mover_turned_s",
                 "strike_mover_turn_deg")
MANIFEST = "campaign.json"
RESULTS = "results"
PART_RE = re.compile(r"^part-(\d{6,})-[0-9a-f]{8}\.parquet$")
TMP_PREFIX = ".tmp-part-"
FORMAT = 1  # of campaign.json and the parts


class ResultsError(ValueError):
    """A results directory that cannot be used (one line)."""


def schema():
    import pyarrow as pa
    kinds = {"int": pa.int64(), "float": pa.float64(), "str": pa.string(), "bool": pa.bool_()}
    return pa.schema([(n, kinds[k]) for n, k in COLUMNS])


def empty_row() -> dict:
    return {n: None for n in COLUMN_NAMES}


@functools.lru_cache(maxsize=1)
def _versions() -> tuple:
    import importlib.metadata as md
    out = {}
    for name in ("rotorloss_drake", "drake"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "unknown"
    return tuple(sorted(out.items()))


def versions() -> dict:
    """The project's and Drake's versions (recorded; compared with the workers')."""
    return dict(_versions())


@functools.lru_cache(maxsize=1)
def source_commit():
    """The git commit of the package's source tree ("+modified" when its
    tracked files differ from it), or None when the package is not run
    from a git checkout (an installed wheel) or git is not at hand.
    Recorded with each run, so that rows resumed across commits can be
    told apart (docs/planning.md, "Session 30")."""
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    root = os.path.dirname(package)
    try:
        head = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain",
                                "--untracked-files=no", "--", package],
                               capture_output=True, text=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    if len(head) != 40:
        return None
    return head + ("+modified" if dirty.strip() else "")


def _name(p) -> str:
    return one_line(os.fspath(p), 160)


def _write_json(path: str, data: dict) -> None:
    tmp = os.path.join(os.path.dirname(path), f".tmp-{uuid.uuid4().hex[:8]}.json")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1, sort_keys=True, allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)


def read_manifest(out) -> dict:
    """``DIR/campaign.json``, or ResultsError if DIR holds no campaign."""
    path = os.path.join(out, MANIFEST)
    if not os.path.isdir(out):
        raise ResultsError(f"{_name(out)} is not a directory with campaign results")
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except FileNotFoundError:
        raise ResultsError(f"{_name(out)} holds no campaign ({MANIFEST} is missing)")
    except (OSError, ValueError) as e:
        raise ResultsError(f"{_name(path)} cannot be read: {one_line(e, 120)}")
    if not isinstance(data, dict) or "spec_hash" not in data:
        raise ResultsError(f"{_name(path)} is not a campaign manifest")
    return data


def check_compatible(out, campaign):
    """The manifest of ``out`` if it holds this campaign, None if ``out`` holds
    no campaign yet (missing or empty); ResultsError for another spec or
    configuration, or a non-empty directory that is no campaign's."""
    out = os.fspath(out)
    if os.path.lexists(out) and not os.path.isdir(out):
        raise ResultsError(f"--out {_name(out)}: exists and is not a directory")
    if not os.path.exists(os.path.join(out, MANIFEST)):
        if os.path.isdir(out) and [n for n in os.listdir(out) if n not in (".lock", RESULTS)]:
            raise ResultsError(f"--out {_name(out)}: exists, is not empty and holds no "
                               f"campaign ({MANIFEST}); give a new or empty directory")
        return None
    m = read_manifest(out)
    if m["spec_hash"] != campaign.spec_hash:
        raise ResultsError(
            f"--out {_name(out)} holds a campaign of another spec (spec hash "
            f"{m['spec_hash'][:12]}, this spec {campaign.spec_hash[:12]}): a changed spec "
            "would mix results; give a new --out (only 'cases' may change, to extend it)")
    if m.get("config_hash") != campaign.config_hash:
        raise ResultsError(
            f"--out {_name(out)} was run with another configuration (config hash "
            f"{str(m.get('config_hash'))[:12]}, now {campaign.config_hash[:12]}: --config, the "
            "spec's config file or the defaults changed); give a new --out")
    return m


class ResultStore:
    """The results of one campaign in ``out`` (see the module docstring).

    :meth:`open` creates or reopens the directory for writing (holding its
    lock); :meth:`reader` opens it for reading only.
    """

    def __init__(self, out, manifest: dict):
        self.out = os.fspath(out)
        self.dir = os.path.join(self.out, RESULTS)
        self.manifest = manifest
        self._lock = None

    # -- opening -------------------------------------------------------------
    @classmethod
    def reader(cls, out) -> "ResultStore":
        return cls(out, read_manifest(out))

    @classmethod
    def open(cls, out, campaign) -> "ResultStore":
        """Create ``out`` or reopen it for the same campaign.  Raises
        ResultsError for a directory of another spec or configuration, one
        that is not a campaign directory, or one another run is writing."""
        out = os.fspath(out)
        check_compatible(out, campaign)  # before creating anything
        os.makedirs(os.path.join(out, RESULTS), exist_ok=True)
        store = cls(out, {})
        store._acquire()
        try:
            m = check_compatible(out, campaign)
            if m is None:
                m = {"format": FORMAT, "spec_hash": campaign.spec_hash,
                     "config_hash": campaign.config_hash, "config": campaign.config_text,
                     "created": _now(), "runs": []}
            m.update({"spec": spec_dict(campaign.spec), "spec_file": os.path.abspath(
                campaign.path), "versions": versions(),
                "worlds": {k: v for k, v in campaign.worlds.items()}})
            store.manifest = m
            _write_json(os.path.join(out, MANIFEST), m)
            for n in os.listdir(store.dir):  # leftovers of a killed run (we hold the lock)
                if n.startswith(TMP_PREFIX):
                    os.unlink(os.path.join(store.dir, n))
        except BaseException:
            store.close()
            raise
        return store

    def _acquire(self):
        path = os.path.join(self.out, ".lock")
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ResultsError(f"--out {_name(self.out)}: another campaign run is writing it "
                               "(its .lock is held); wait for it or give another --out")
        self._lock = fd

    def close(self):
        if self._lock is not None:
            os.close(self._lock)  # releases the flock
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def record_run(self, info: dict) -> None:
        """Append a run's summary (executor, cases run, wall time) to
        campaign.json, with the source's git commit (:func:`source_commit`)."""
        self.manifest.setdefault("runs", []).append(dict(info, source_commit=source_commit()))
        _write_json(os.path.join(self.out, MANIFEST), self.manifest)

    # -- parts -------------------------------------------------------------------
    def parts(self) -> list:
        """(sequence number, path) of every whole part file, oldest first."""
        if not os.path.isdir(self.dir):
            return []
        out = []
        for n in os.listdir(self.dir):
            m = PART_RE.match(n)
            if m:
                out.append((int(m.group(1)), os.path.join(self.dir, n)))
        return sorted(out)

    def write_part(self, rows) -> str:
        """Write ``rows`` (dicts of COLUMNS) as one new part, atomically."""
        import pyarrow as pa
        import pyarrow.parquet as pq
        seq = max((s for s, _ in self.parts()), default=0) + 1
        table = pa.Table.from_pylist([{k: r.get(k) for k in COLUMN_NAMES} for r in rows],
                                     schema=schema())
        table = table.replace_schema_metadata({"rotorloss_spec_hash":
                                               self.manifest["spec_hash"]})
        token = uuid.uuid4().hex[:8]
        tmp = os.path.join(self.dir, f"{TMP_PREFIX}{token}.parquet")
        final = os.path.join(self.dir, f"part-{seq:06d}-{token}.parquet")
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, final)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return final

    def read_rows(self) -> list:
        """Every case's row (dicts), one per case id (the newest part wins), by id."""
        import pyarrow.parquet as pq
        rows = {}
        want = self.manifest["spec_hash"]
        for _, path in self.parts():
            t = pq.read_table(path, schema=schema())
            meta = pq.read_schema(path).metadata or {}
            got = meta.get(b"rotorloss_spec_hash", b"").decode()
            if got != want:
                raise ResultsError(f"{_name(path)}: a part of another campaign (spec hash "
                                   f"{got[:12] or 'none'}, this campaign {want[:12]}); "
                                   "remove it")
            for r in t.to_pylist():
                rows[r["case_id"]] = r
        return [rows[k] for k in sorted(rows)]

    def table(self):
        """The results as one pyarrow Table (deduplicated, by case id)."""
        import pyarrow as pa
        return pa.Table.from_pylist(self.read_rows(), schema=schema())

    def compact(self) -> None:
        """Merge every part into one (written first, then the old ones removed:
        a kill in between leaves duplicates, which reading resolves)."""
        parts = self.parts()
        if len(parts) < 2:
            return
        self.write_part(self.read_rows())
        for _, path in parts:
            os.unlink(path)


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def union_rows(dirs):
    """The rows of several results directories of one spec (equal spec
    hashes; configurations may differ, e.g. a campaign resumed at a later
    commit into a new directory), as one list; a case id in two of them is
    an error.  Returns (rows, first store, one line naming the sources)."""
    stores = [ResultStore.reader(d) for d in dirs]
    hashes = {s.manifest.get("spec_hash") for s in stores}
    if len(hashes) != 1:
        raise ValueError(f"the directories hold different specs ({len(hashes)} "
                         f"spec hashes); only parts of one campaign can be joined")
    rows, seen = [], {}
    for d, store in zip(dirs, stores):
        for r in store.read_rows():
            if r["case_id"] in seen:
                raise ValueError(f"case {r['case_id']} is in both {seen[r['case_id']]} "
                                 f"and {d}")
            seen[r["case_id"]] = d
            rows.append(r)
    rows.sort(key=lambda r: r["case_id"])
    configs = sorted({s.manifest.get("config_hash", "?")[:12] for s in stores})
    line = (f"<!-- rotorloss_drake.campaign.tables --union {' '.join(dirs)}: {len(rows)} rows, "
            f"configuration hashes {', '.join(configs)} -->")
    return rows, stores[0], line
