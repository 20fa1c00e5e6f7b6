"""The plant as a Drake system, before any physics (underactuated's
test_drake_diagrams style): ports, sizes, names and scalar conversion."""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression

from rotorloss_drake.params import VehicleParams
from rotorloss_drake.plant import RotorLossQuadrotor, RotorLossQuadrotor_


def test_ports_and_sizes():
    p = RotorLossQuadrotor(VehicleParams())
    assert p.num_input_ports() == 2 and p.num_output_ports() == 2
    assert p.get_input_port(0).get_name() == "rotor_speed_command"
    assert p.get_rotor_speed_command_input_port().size() == 4
    assert p.get_rotor_health_input_port().get_name() == "rotor_health"
    assert p.get_rotor_health_input_port().size() == 4
    assert p.get_state_output_port().get_name() == "state"
    assert p.get_state_output_port().size() == 17
    assert p.get_specific_force_output_port().get_name() == "specific_force"
    assert p.get_specific_force_output_port().size() == 3
    ctx = p.CreateDefaultContext()
    assert ctx.num_continuous_states() == 17 and ctx.num_discrete_state_groups() == 0


def test_scalar_conversion_keeps_the_derivatives():
    p = RotorLossQuadrotor(VehicleParams())
    ad = p.ToAutoDiffXd()
    sym = p.ToSymbolic()
    assert isinstance(ad, RotorLossQuadrotor_[AutoDiffXd])
    assert isinstance(sym, RotorLossQuadrotor_[Expression])
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.normal(size=6), [0.9, 0.1, -0.3, 0.2], rng.normal(size=3),
                        rng.uniform(300, 700, 4)])
    u, h = rng.uniform(300, 700, 4), np.array([1.0, 1.0, 1.0, 0.0])
    out = []
    for s in (p, ad):
        c = s.CreateDefaultContext()
        c.SetContinuousState(x)
        s.get_rotor_speed_command_input_port().FixValue(c, u)
        s.get_rotor_health_input_port().FixValue(c, h)
        d = s.EvalTimeDerivatives(c).CopyToVector()
        out.append(np.array([v.value() if hasattr(v, "value") else v for v in d]))
    np.testing.assert_allclose(out[1], out[0], rtol=1e-12, atol=1e-12)
    c = sym.CreateDefaultContext()
    c.SetContinuousState(x)
    sym.get_rotor_speed_command_input_port().FixValue(c, u)
    sym.get_rotor_health_input_port().FixValue(c, h)
    d = sym.EvalTimeDerivatives(c).CopyToVector()
    np.testing.assert_allclose([e.Evaluate() for e in d], out[0], rtol=1e-12, atol=1e-12)
