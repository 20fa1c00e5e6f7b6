"""RRT_FLY for a live flight, in a separate process so that the flight stays
in real time while the planner works.

A plan needs the failure case's FLY calibration (about 5 s, once per case)
and then a fraction of a second of planning.  In the live process that
would stop the flight, and a thread would slow it (every Python system of
the closed loop and of the planner's own simulations needs the GIL).  So
:class:`PlanWorker` starts ``python -m rotorloss_drake.visualization.live_plan``
once, on the first request, and talks to it over two pipes with
``multiprocessing.connection`` (pickles between our own two processes).
The worker keeps its calibrated steering functions, so a second plan for the
same case takes well under a second.

A request holds only plain data: the lost rotors, the start and goal (x, y)
[m], the closed-loop state to plan from (plant 17, filter 6), the hover
centre for library flights, and a seed.  The reply is a dict: ``success``,
``message``, ``targets`` (the set-points to fly, (K, 2) [m]), ``waypoints``
(the path, (M, 2)), ``edges`` (the tree's flown edges, (N, 3) points each),
``delta`` [m], ``nodes``, ``calibration_time_s`` and ``planning_time_s``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from multiprocessing.connection import Connection

import numpy as np

from ..config import Config
from ..planning.planner import plan_case, steer_for, waypoint_targets
from ..planning.symmetry import NodeState
from ..yamlio import one_line

EDGE_POINTS = 20  # points kept per tree edge for drawing (draw_tree keeps as many)


class PlanWorker:
    """The planning process of a live flight (see the module docstring).

    ``config``: the Config (sent to the worker as Drake YAML), ``world``:
    the World.  Use :meth:`submit` and :meth:`poll`; :meth:`close` ends the
    process (also on garbage collection of the worker's pipes: the process
    exits when its request pipe closes).
    """

    def __init__(self, config, world):
        from pydrake.common.yaml import yaml_dump_typed
        self._config_yaml = yaml_dump_typed(config)
        self._world = world
        self._proc = None
        self._send = self._recv = None
        self._next_id = 0
        self.pending = None  # id of the request being planned, or None

    @property
    def busy(self) -> bool:
        return self.pending is not None

    def _start(self):
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        # A session of its own: a Ctrl-C in the terminal reaches the live
        # process only, which then ends this one (close()).
        self._proc = subprocess.Popen(
            [sys.executable, "-m", __name__, str(req_r), str(rep_w)],
            pass_fds=(req_r, rep_w), stdin=subprocess.DEVNULL, start_new_session=True)
        os.close(req_r)
        os.close(rep_w)
        self._send = Connection(req_w, readable=False)
        self._recv = Connection(rep_r, writable=False)
        self._send.send((self._config_yaml, self._world))

    def submit(self, failed, start_xy, goal_xy, x, filt, center_xy, seed: int) -> int:
        """Ask for a plan; returns its id (the reply carries it)."""
        if self.busy:
            raise RuntimeError("a plan is already being computed")
        if self._proc is None or self._proc.poll() is not None:
            self.close()
            self._start()
        self._next_id += 1
        self._send.send({"id": self._next_id, "failed": tuple(failed),
                         "start_xy": [float(v) for v in start_xy],
                         "goal_xy": [float(v) for v in goal_xy],
                         "x": np.asarray(x, dtype=float), "filt": np.asarray(filt, dtype=float),
                         "center_xy": [float(v) for v in center_xy], "seed": int(seed)})
        self.pending = self._next_id
        return self._next_id

    def poll(self, timeout: float = 0.0):
        """The reply to the pending request if it has come (a dict), else None.
        A worker that died replies with a failure."""
        if not self.busy:
            return None
        try:
            if not self._recv.poll(timeout):
                if self._proc.poll() is None:
                    return None
                raise EOFError
            reply = self._recv.recv()
        except (EOFError, OSError):
            reply = {"id": self.pending, "success": False,
                     "message": "the planning process ended unexpectedly"}
            self.close()
        self.pending = None
        return reply

    def close(self) -> None:
        """End the planning process (if running) and close the pipes."""
        for c in (self._send, self._recv):
            if c is not None:
                c.close()
        self._send = self._recv = None
        if self._proc is not None:
            if self._proc.poll() is None:
                self._proc.terminate()
                try:
                    self._proc.wait(5.0)
                except subprocess.TimeoutExpired:
                    self._proc.kill()
                    self._proc.wait()
            self._proc = None
        self.pending = None


# -- the worker process ---------------------------------------------------------------
def plan_request(config, world, req) -> dict:
    """Plan one request (see the module docstring); errors become a reply
    with ``success`` False and the error as ``message``."""
    out = {"id": req["id"], "failed": list(req["failed"]), "goal_xy": list(req["goal_xy"])}
    try:
        t0 = time.perf_counter()
        steer = steer_for(config, req["failed"], world.altitude)
        t1 = time.perf_counter()
        root = steer.as_library_node(NodeState(np.array(req["x"]), np.array(req["filt"])),
                                     req["center_xy"])
        case_plan = plan_case(config, world, req["failed"], start=req["start_xy"],
                              goal=req["goal_xy"], seed=req["seed"], root=root)
        t2 = time.perf_counter()
    except ValueError as e:
        out.update(success=False, message=one_line(e, 300))
        return out
    r = case_plan.result
    edges = []
    for e in r.tree.edges[:r.tree.n]:
        if e is None or len(e) < 2:
            continue
        pts = np.asarray(e, dtype=float)[:, 1:4]
        if len(pts) > EDGE_POINTS:
            pts = pts[np.unique(np.linspace(0, len(pts) - 1, EDGE_POINTS).round().astype(int))]
        edges.append(pts)
    out.update(success=bool(r.success), message=r.message, nodes=int(r.tree.n),
               targets=waypoint_targets(case_plan) if r.success else np.zeros((0, 2)),
               waypoints=np.asarray(r.waypoints, dtype=float).reshape(-1, 2),
               edges=edges, delta=float(case_plan.steer.delta),
               calibration_time_s=t1 - t0, planning_time_s=t2 - t1)
    return out


def _serve(req_fd: int, rep_fd: int) -> None:
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the live process ends us
    from pydrake.common.yaml import yaml_load_typed

    requests = Connection(req_fd, writable=False)
    replies = Connection(rep_fd, readable=False)
    try:
        config_yaml, world = requests.recv()
        config = yaml_load_typed(schema=Config, data=config_yaml)
        while True:
            req = requests.recv()
            replies.send(plan_request(config, world, req))
    except (EOFError, BrokenPipeError):  # the live process has gone
        return


if __name__ == "__main__":
    _serve(int(sys.argv[1]), int(sys.argv[2]))
