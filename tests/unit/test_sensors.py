"""Sensors as Drake systems (sensors.enabled): noise statistics, seeds, the
controllers reading the measurement, and a recovery flown on it."""

import copy

import numpy as np
import pytest

from rotorloss_drake.builders import build_closed_loop
from rotorloss_drake.config import Config, ConfigError, load_config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.run import start_simulator
from rotorloss_drake.simulate import simulate_flight, start_state


def _sensed(seed=0, duration=8.0, dt=0.01):
    """Measured minus held-true state at every dt over a hover."""
    cfg = Config()
    cfg.sensors.enabled = True
    cfg.sensors.seed = seed
    d, h = build_closed_loop(cfg, log=False)
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3)))
    sim.Initialize()
    m = h.measured_state
    holds = {s.get_name().replace("_noise", ""): hold for s, hold in h.sensor_sources}
    rows = []
    for k in range(1, int(duration / dt) + 1):
        sim.AdvanceTo(k * dt)
        mc = m.GetMyContextFromRoot(ctx)
        y = m.GetOutputPort("measured_state").Eval(mc)
        true = {n: hold.get_output_port().Eval(hold.GetMyContextFromRoot(ctx))
                for n, hold in holds.items()}
        rows.append((y.copy(), {n: v.copy() for n, v in true.items()}))
    return cfg, m, rows


def test_each_sensor_has_its_configured_noise():
    cfg, m, rows = _sensed()
    s = cfg.sensors
    pos = np.array([y[0:3] - t["mocap"][0:3] for y, t in rows])
    vel = np.array([y[3:6] - t["mocap"][3:6] for y, t in rows])
    gyro = np.array([y[10:13] - t["gyro"][10:13] for y, t in rows]) - m.gyro_bias
    rot = np.array([y[13:17] - t["telemetry"][13:17] for y, t in rows])
    # Attitude: the angle between measured and true quaternion, per axis ~ sigma.
    att = []
    for y, t in rows:
        q, qt = y[6:10], t["mocap"][6:10]
        w = abs(float(np.dot(q, qt)))
        att.append(2 * np.arccos(min(1.0, w)))
    for name, e, sigma in (("position", pos, s.position_noise_std),
                           ("velocity", vel, s.velocity_noise_std),
                           ("gyro", gyro, s.gyro_noise_std),
                           ("rotor speed", rot, s.rotor_speed_noise_std)):
        assert np.std(e) == pytest.approx(sigma, rel=0.10), name
        assert abs(np.mean(e)) < 4 * sigma / np.sqrt(e.size), name
    # The rotation angle of a 3-D Gaussian vector: rms = sqrt(3) sigma.
    assert np.sqrt(np.mean(np.square(att))) == pytest.approx(np.sqrt(3) * s.attitude_noise_std,
                                                               rel=0.10)
    # The bias is constant per run, drawn with the configured spread.
    assert np.all(np.abs(m.gyro_bias) < 5 * s.gyro_bias_std) and np.any(m.gyro_bias != 0)


def test_a_seed_reproduces_the_noise_and_another_changes_it():
    a = [y for y, _ in _sensed(seed=3, duration=0.5)[2]]
    b = [y for y, _ in _sensed(seed=3, duration=0.5)[2]]
    c = [y for y, _ in _sensed(seed=4, duration=0.5)[2]]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_controllers_read_the_measurement_not_the_true_state():
    cfg = Config()
    cfg.sensors.enabled = True
    d, h = build_closed_loop(cfg, failures=[RotorFailure([4], 1.0)], log=False)
    feeds = {(sys_.get_name(), int(i)): src.get_name()
             for (sys_, i), (src, _) in d.connection_map().items()}
    for a in h.attitude_controllers.values():
        assert feeds[(a.get_name(), int(a.GetInputPort("state").get_index()))] == "measured_state"
    assert feeds[("measurement_filter", 0)] == "measured_state"
    # The plant's true state reaches the controllers only through the sensors.
    assert {n for (n, _), s in feeds.items() if s == "plant"} == \
        {"mocap_sample", "gyro_sample", "telemetry_sample", "accel_sample"}
    # Off (the default, the paper's path): no sensor systems at all.
    d0, h0 = build_closed_loop(Config(), log=False)
    assert h0.measured_state is None and "measured_state" not in d0.GetGraphvizString()


@pytest.mark.parametrize("rotors", [[4], [2, 4]])
def test_recovery_flown_on_noisy_measurements(rotors):
    cfg = Config()
    cfg.sensors.enabled = True
    res = simulate_flight(cfg, goal=(0, 0, 3), failures=[RotorFailure(rotors, 2.0)],
                          duration=12.0)
    m = res.metrics
    # Measured (seed 0): rotor 4 swing 0.79 m against 0.71 m noiseless, final
    # error 0.015 m; rotors 2, 4: 0.01 m and 0.001 m.
    assert not res.crashed and m["position_error"] < 0.1
    assert m["altitude_lost_m"] < 0.5 and m["horizontal_excursion_m"] < 1.0
    if rotors == [4]:
        assert 0.75 < m["horizontal_excursion_m"] < 0.85  # noiseless: 0.707 m


@pytest.mark.parametrize("text, fragment", [
    ("sensors:\n  gyro_noise_std: -0.1\n", "sensors.gyro_noise_std"),
    ("sensors:\n  mocap_rate_hz: 0\n", "sensors.mocap_rate_hz"),
    ("sensors:\n  position_noise_std: .nan\n", "sensors.position_noise_std"),
    ("sensors:\n  seed: -1\n", "sensors.seed"),
    ("sensors:\n  flight_seed: -2\n", "sensors.flight_seed"),
    ("sensors:\n  noise: 1\n", "unknown key 'sensors.noise'"),
])
def test_bad_sensor_settings_name_the_field(tmp_path, text, fragment):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.")):
        load_config(p)


def test_attitude_filter_tracks_a_spinning_vehicle_between_motion_capture_samples():
    """Rotor 4 lost, spinning at 16.6 rad/s: the motion-capture attitude held
    for up to 10 ms lags by ~0.12 rad rms; the gyro-propagated filter stays
    within a few mrad (measured 0.9 mrad), and learns the gyro bias."""
    cfg = Config()
    cfg.sensors.enabled = True
    cfg.sensors.attitude_filter = True
    d, h = build_closed_loop(cfg, initial_failed=[4], log=False)
    sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3), [4]))
    sim.Initialize()
    af = d.GetSubsystemByName("attitude_filter")
    feeds = {(s.get_name(), int(i)): src.get_name() for (s, i), (src, _) in
             d.connection_map().items()}
    a = h.attitude_controllers[(4,)]
    assert feeds[(a.get_name(), int(a.GetInputPort("state").get_index()))] == "attitude_filter"

    def angle(q, p):
        q, p = q / np.linalg.norm(q), p / np.linalg.norm(p)
        return 2 * np.arccos(min(1.0, abs(float(q @ p))))
    ef, em = [], []
    for k in range(1, 1501):
        sim.AdvanceTo(k * 0.002 - 1e-6)  # what the controller reads at the next sample
        x = h.plant.get_state_output_port().Eval(h.plant.GetMyContextFromRoot(ctx))
        f = af.GetOutputPort("filtered_state").Eval(af.GetMyContextFromRoot(ctx))
        m = h.measured_state.GetOutputPort("measured_state").Eval(
            h.measured_state.GetMyContextFromRoot(ctx))
        if k > 500:
            ef.append(angle(f[6:10], x[6:10]))
            em.append(angle(m[6:10], x[6:10]))
    assert np.sqrt(np.mean(np.square(em))) > 0.08
    assert np.sqrt(np.mean(np.square(ef))) < 0.003
    bias = af.GetMyContextFromRoot(ctx).get_discrete_state(0).get_value()[4:7]
    assert np.max(np.abs(bias - h.measured_state.gyro_bias)) < 0.006


def test_a_missions_own_flights_fly_flight_seed_and_the_planners_keys_ignore_it():
    """``sensors.flight_seed`` (a campaign mission case's own draw) is what
    config.flown_config gives the mission's flights as their seed; cache keys
    leave it out, so the planner's cached flights (which fly sensors.seed)
    are shared by the cases; -1 leaves the configuration as it is."""
    from rotorloss_drake.config import dataclass_key, flown_config

    cfg = Config()
    cfg.sensors.enabled = True
    assert flown_config(cfg) is cfg
    other = copy.deepcopy(cfg)
    other.sensors.flight_seed = 12345
    assert dataclass_key(other) == dataclass_key(cfg)
    f = flown_config(other)
    assert (f.sensors.seed, f.sensors.flight_seed) == (12345, -1)
    assert other.sensors.seed == 0  # the planner's configuration is unchanged
    assert dataclass_key(f) != dataclass_key(cfg)
    # The flown diagram's noise is its own: the measured states differ.
    meas = []
    for c in (cfg, f):
        d, h = build_closed_loop(c, log=False)
        sim, ctx = start_simulator(c, d, h, start_state(c, (0, 0, 3), []))
        sim.AdvanceTo(0.1)
        meas.append(h.measured_state.GetOutputPort("measured_state").Eval(
            h.measured_state.GetMyContextFromRoot(ctx)).copy())
    assert not np.allclose(meas[0], meas[1])


def test_a_later_flight_does_not_replay_the_first_ones_noise():
    """A new diagram started at t0 > 0 (a mission's next segment) seeds its
    white noise with its start time too: its gyro noise is not the t0 = 0
    flight's, and the same t0 reproduces it."""
    cfg = Config()
    cfg.sensors.enabled = True
    noise = {}
    for key, t0 in (("a", 0.0), ("b", 5.0), ("c", 5.0)):
        d, h = build_closed_loop(cfg, log=False)
        sim, ctx = start_simulator(cfg, d, h, start_state(cfg, (0, 0, 3), []), t0=t0)
        sim.AdvanceTo(t0 + 0.05)
        src = d.GetSubsystemByName("gyro_noise")
        noise[key] = src.get_output_port(0).Eval(src.GetMyContextFromRoot(ctx)).copy()
    assert not np.allclose(noise["a"], noise["b"]) and np.array_equal(noise["b"], noise["c"])
