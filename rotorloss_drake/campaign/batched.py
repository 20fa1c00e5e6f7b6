"""Single-flight cases flown in batches: the cases of one lost-rotor set in
one diagram (:mod:`rotorloss_drake.batch.losses`), each case's row made by
the same code as a case flown alone (:func:`.cases.single_flight`).

A case that a batch cannot fly (a mission, a staged or partial loss, a
healthy flight, a steady cruise, or a configuration a batch does not fly:
:func:`batch_problem`) is flown alone, as before.  A batch agrees with the
cases flown one by one to the integrator's local error (step boundaries,
:mod:`rotorloss_drake.batch.losses`); ``rotorloss campaign --batch N``
chooses it (tests/unit/test_batch_losses.py compares the rows).
"""

import time
from typing import List, Optional

from ..batch import losses
from ..control.design import design_case
from ..simulate import decision_metrics, flight_measures
from .cases import _config, check_versions, execute_case, single_flight, single_setup


def batch_problem(task, base) -> Optional[str]:
    """Why case ``task`` cannot be flown in a batch (None: it can)."""
    return case_problem(task["params"], task["mission"]) or losses.unsupported(base)


def case_problem(p, mission: bool) -> Optional[str]:
    """Why a case of parameters ``p`` cannot be flown in a batch, whatever
    the configuration (None: it can)."""
    if mission:
        return "a mission"
    if not p["failed"]:
        return "a healthy flight"
    if p.get("staged"):
        return "a staged loss"
    if p.get("health") not in (None, 0, 0.0):
        return "a partial loss (health > 0)"
    if p.get("cruise") == "steady":
        return "a steady cruise (a waypoint follower)"
    return None


def fly_batch(tasks) -> list:
    """The CaseFlights of ``tasks`` (single-flight cases of one campaign
    that :func:`batch_problem` accepts, one lost-rotor set), flown in one
    batch; each has ``sim_s`` its share of the batch's time."""
    base = _config(tasks[0])
    setups = [single_setup(t, base) for t in tasks]
    failed = losses.group_key(tasks[0]["params"]["failed"])
    t0 = time.perf_counter()
    flights = losses.fly_losses(
        base, failed, [s.x0 for s in setups], [s.goal for s in setups],
        [s.failures[0].time for s in setups],
        [s.cfg.controller.detection_delay for s in setups],
        [s.duration for s in setups], [s.real for s in setups])
    share = (time.perf_counter() - t0) / len(tasks)
    out = []
    for task, s, f in zip(tasks, setups, flights):
        m = flight_measures(f.t, f.x, s.goal, s.failures, f.t, f.saturation)
        case = f.final_case
        design = design_case(case, base.vehicle, base.controller)
        m["position_control_feasible"] = bool(
            design.thrust_margin >= base.controller.position.min_thrust_margin)
        m.update(decision_metrics(s.cfg, f.decision_record, f.estimated_health,
                                  f.detected_health, f.switch_time, s.failures))
        out.append(single_flight(task, s, f.t, f.x, f.crashed, m, share))
    return out


def execute_batch(tasks) -> List[dict]:
    """Run ``tasks`` in a worker: ``[{"row", "sim_s"}]`` in their order.
    Those a batch can fly are flown in one batch per lost-rotor set, the
    others alone (:func:`.cases.execute_case`).  A batch that raises is
    flown again case by case, so that a case's error row is its own."""
    if not tasks:
        return []
    check_versions(tasks[0])
    base = _config(tasks[0])
    results = [None] * len(tasks)
    groups = {}
    for i, task in enumerate(tasks):
        if batch_problem(task, base) is None:
            groups.setdefault(losses.group_key(task["params"]["failed"]), []).append(i)
        else:
            results[i] = execute_case(task)
    for idx in groups.values():
        t0 = time.perf_counter()
        try:
            flights = fly_batch([tasks[i] for i in idx])
        except Exception:  # flown alone: each case its own row or error row
            for i in idx:
                results[i] = execute_case(tasks[i])
            continue
        wall = (time.perf_counter() - t0) / len(idx)
        for i, fl in zip(idx, flights):
            fl.row["wall_s"] = wall
            results[i] = {"row": fl.row, "sim_s": fl.sim_s}
    return results

