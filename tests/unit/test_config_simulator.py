"""The integrator is Drake's own SimulatorConfig schema (simulation.simulator),
loaded from YAML like every other group and applied with ApplySimulatorConfig."""

import pathlib

import pytest

from rotorloss_drake.config import Config, ConfigError, continuous_form, dataclass_key, load_config

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_default_is_rk2_at_the_controller_period():
    s = Config().simulation.simulator
    assert (s.integration_scheme, s.max_step_size, s.use_error_control) == \
        ("runge_kutta2", 0.002, False)
    assert s.max_step_size == pytest.approx(Config().controller.period)


def test_shipped_continuous_form_file_is_continuous_form():
    a = load_config(ROOT / "examples" / "configs" / "continuous_form.yaml")
    assert dataclass_key(a) == dataclass_key(continuous_form())
    assert a.controller.rate_hz == 0.0 and a.simulation.simulator.use_error_control


@pytest.mark.parametrize("text, fragment", [
    ("simulation:\n  simulator:\n    integration_scheme: rk9\n", "integration_scheme"),
    ("simulation:\n  simulator:\n    max_step_size: -1\n", "max_step_size"),
    ("simulation:\n  simulator:\n    accuracy: 2\n", "accuracy"),
    ("simulation:\n  simulator:\n    start_time: 1.0\n", "start_time"),
    ("simulation:\n  simulator:\n    max_step: 0.1\n",
     "unknown key 'simulation.simulator.max_step'"),
    ("simulation:\n  simulator:\n    use_error_control: 3\n", "use_error_control"),
    ("simulation:\n  accuracy: 1e-4\n", "unknown key 'simulation.accuracy'"),
    ("simulation:\n  log_period: -0.1\n", "log_period"),
    ("controller:\n  lqr_form: discrete\n  rate_hz: 0\n", "needs controller.rate_hz"),
    ("controller:\n  lqr_form: exact\n", "lqr_form"),
])
def test_bad_simulator_settings_name_the_field(tmp_path, text, fragment):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=fragment.replace("(", r"\(")):
        load_config(p)


def test_a_flight_uses_the_configured_integrator(tmp_path):
    from rotorloss_drake.builders import build_closed_loop
    from rotorloss_drake.run import start_simulator
    from rotorloss_drake.simulate import start_state
    cfg = Config()
    d, h = build_closed_loop(cfg, initial_failed=[4], log=False)
    sim, _ = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3), [4]))
    integ = sim.get_integrator()
    assert type(integ).__name__.startswith("RungeKutta2Integrator")
    assert integ.get_maximum_step_size() == pytest.approx(0.002)
