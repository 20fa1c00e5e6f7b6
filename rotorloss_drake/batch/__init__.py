"""Batched systems: N vehicles of one failure case in one Drake system each.

Each system here carries N vehicles on arrays with a leading component
axis (a vector port of size k N holds component i of vehicle j at
``i * N + j``), and calls the same law functions as the ordinary systems
(:mod:`rotorloss_drake.dynamics`, and the module functions of
:mod:`rotorloss_drake.control.position_controller`, ``attitude_controller``
and ``mixer``, written on :mod:`rotorloss_drake.control.columns`).  Drake's
``Simulator`` integrates the batch; a sample costs one Python crossing per
system for all N vehicles instead of one per vehicle.

The diagram they make, and its first users (the FLY library's calibration
and library flights), are in :mod:`rotorloss_drake.planning.batched_flyer`
(issue 23; docs/control.md, "Batched flights").
"""
