"""The closed loop's optional command inputs (build_closed_loop(...,
command_inputs=True)), which the live view drives from the browser: a rotor
health command into the failure schedule and a position set-point."""

import numpy as np
import pytest

from rotorloss_drake.builders import WaypointOptions, build_closed_loop
from rotorloss_drake.config import Config
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import start_state

START = np.array([0.0, 0.0, 3.0])


def _loop():
    diagram, h = build_closed_loop(Config(), extra_cases=[(2,)], goal=START, log=False,
                                   command_inputs=True)
    sim, ctx = start_simulator(Config(), diagram, h, start_state(Config(), START))
    return diagram, h, sim, ctx


def _plant_health(h, ctx):
    plant = h.plant
    return plant.get_rotor_health_input_port().Eval(plant.GetMyContextFromRoot(ctx))


def test_without_a_value_the_ports_change_nothing():
    diagram, h, sim, ctx = _loop()
    sim.AdvanceTo(1.0)
    assert _plant_health(h, ctx).tolist() == [1.0] * 4
    x = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
    assert np.linalg.norm(x[0:3] - START) < 0.01  # hovering at its held set-point


def test_a_health_command_loses_the_rotor_and_the_loop_catches_it():
    diagram, h, sim, ctx = _loop()
    sim.AdvanceTo(0.5)
    diagram.GetInputPort("health_command").FixValue(ctx, np.array([1.0, 0.0, 1.0, 1.0]))
    assert _plant_health(h, ctx).tolist() == [1.0, 0.0, 1.0, 1.0]  # at once, at t = 0.5 s
    sim.AdvanceTo(6.0)
    sw = h.switch
    assert tuple(sw.active_case(sw.GetMyContextFromRoot(ctx))) == (2,)
    x = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
    assert np.linalg.norm(x[0:3] - START) < 0.3  # caught, back near the set-point
    # The schedule's own (scheduled) health is untouched: the loss is the command's.
    s = h.failure_schedule.GetMyContextFromRoot(ctx)
    assert s.get_discrete_state_vector().get_value().tolist() == [1.0] * 4


def test_a_position_command_moves_the_set_point():
    diagram, h, sim, ctx = _loop()
    goal = START + [1.0, -0.5, 0.0]
    diagram.GetInputPort("position_command").FixValue(ctx, goal)
    sp = h.setpoint
    assert sp.GetOutputPort("position_desired").Eval(sp.GetMyContextFromRoot(ctx)).tolist() \
        == goal.tolist()
    sim.AdvanceTo(8.0)
    x = h.plant.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
    assert np.linalg.norm(x[0:3] - goal) < 0.05


def test_command_inputs_with_a_route_is_refused():
    with pytest.raises(ValueError, match="not with a route"):
        build_closed_loop(Config(), route=WaypointOptions(waypoints=[[0, 0, 3], [1, 0, 3]]),
                          command_inputs=True)
