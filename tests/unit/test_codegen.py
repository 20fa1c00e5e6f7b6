"""The compiled plant generated from dynamics.plant_derivatives (issue 23,
rotorloss_drake.codegen): the same equations as the Python path, to
round-off, for one vehicle, a batch, and closed-loop flights."""

import dataclasses as dc

import numpy as np
import pytest

from rotorloss_drake import cache, codegen, dynamics
from rotorloss_drake.batch import losses
from rotorloss_drake.config import Config
from rotorloss_drake.failure import RotorFailure
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.simulate import simulate_flight


def _random_inputs(rng, vp):
    x = rng.normal(size=17)
    x[6:10] *= rng.uniform(0.5, 1.5)  # an unnormalised quaternion
    x[13:17] = rng.uniform(-100.0, 1.2 * vp.max_rotor_speed, 4)
    u = rng.uniform(-200.0, 1.3 * vp.max_rotor_speed, 4)  # both saturations
    h = rng.choice([0.0, 0.3, 1.0], size=4)
    return x, u, h


def _vehicles(rng, k):
    base = VehicleParams()
    return [base] + [dc.replace(base, mass=base.mass * rng.uniform(0.8, 1.2),
                                Jxx=base.Jxx * rng.uniform(0.8, 1.2),
                                Jzz=base.Jzz * rng.uniform(0.8, 1.2),
                                k_thrust=base.k_thrust * rng.uniform(0.9, 1.1),
                                b_drag=[0.2, 0.1, 0.05], arm_length=0.2,
                                rotor_spin=[1.0, -1.0, 1.0, -1.0]) for _ in range(k)]


def test_the_kernel_is_the_python_dynamics_to_round_off():
    rng = np.random.default_rng(7)
    single, _ = codegen.kernels()
    a, out = np.empty(codegen.WIDTH), np.empty(17)
    worst = 0.0
    for vp in _vehicles(rng, 4):
        geo = dynamics.RotorGeometry(vp)
        for _ in range(100):
            x, u, h = _random_inputs(rng, vp)
            a[:17], a[17:21], a[21:25], a[25:] = x, u, h, codegen.parameters(vp)
            single(a, out)
            ref = np.array(dynamics.plant_derivatives(x.tolist(), u.tolist(), h.tolist(),
                                                      vp, geo))
            worst = max(worst, float(np.max(np.abs(out - ref) / (1.0 + np.abs(ref)))))
    assert worst < 1e-12


def test_the_batch_kernel_is_the_single_kernel_per_column():
    rng = np.random.default_rng(8)
    single, batch = codegen.kernels()
    vps = _vehicles(rng, 5)
    cols = [np.concatenate([*_random_inputs(rng, vp), codegen.parameters(vp)]) for vp in vps]
    A = np.column_stack(cols)
    out = np.empty((17, len(vps)))
    batch(A, out)
    one = np.empty(17)
    for j, c in enumerate(cols):
        single(c, one)
        assert np.array_equal(one, out[:, j])


def test_stacked_parameters_are_the_vehicles_parameters():
    from rotorloss_drake.batch.plant import stacked_vehicle
    base = VehicleParams()
    vps = [dc.replace(base, mass=m) for m in (0.4, 0.5, 0.6)]
    p = codegen.parameters(stacked_vehicle(base, vps, 3))
    assert p.shape == (len(codegen.PARAMS), 3)
    for j, vp in enumerate(vps):
        assert np.array_equal(p[:, j], codegen.parameters(vp))


def _config(compiled):
    c = Config()
    c.simulation.compiled_plant = compiled
    return c


def test_a_closed_loop_flight_with_the_compiled_plant_is_the_python_flight():
    """Rotor 4 lost in flight, 10 s: the same trajectory to 1e-9 m."""
    flights = [simulate_flight(_config(c), goal=(1.5, -1.0, 3.0),
                               failures=[RotorFailure([4], 0.5)], duration=10.0)
               for c in (False, True)]
    assert flights[0].x.shape == flights[1].x.shape
    assert np.max(np.abs(flights[0].x - flights[1].x)) < 1e-9
    assert flights[0].metrics.keys() == flights[1].metrics.keys()


def test_a_batched_loss_flight_with_the_compiled_plant_is_the_python_batch():
    n = 4
    out = []
    for c in (False, True):
        cfg = _config(c)
        x0 = np.array(dynamics.hover_state(cfg.vehicle, (0.0, 0.0, 3.0)))
        starts = np.repeat(x0[None, :], n, 0)
        starts[:, 3] = np.linspace(0.0, 0.6, n)
        vps = _vehicles(np.random.default_rng(3), n - 1)
        vps = [dc.replace(cfg.vehicle, mass=v.mass, Jxx=v.Jxx, Jzz=v.Jzz, k_thrust=v.k_thrust)
               for v in vps]
        out.append(losses.fly_losses(cfg, (4,), starts, np.tile([1.0, 0.0, 3.0], (n, 1)),
                                     [0.3, 0.5, 0.7, 0.9], [0.1] * n, [4.0] * n, vehicles=vps))
    for a, b in zip(*out):
        assert a.x.shape == b.x.shape and a.crashed == b.crashed
        assert np.max(np.abs(a.x - b.x)) < 1e-9


def test_the_generated_module_lives_in_the_cache_folder_and_clear_removes_it():
    codegen.kernels()
    mods = list(codegen.folder().glob("plant_*.py"))
    assert [m.name for m in mods] == [f"plant_{codegen.source_key()}.py"]
    assert "derivatives" in mods[0].read_text()
    assert cache.info()["compiled_plant_modules"] == [mods[0].name]


def test_the_cache_clear_empties_the_codegen_folder(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.ENV_DIR, str(tmp_path))
    (tmp_path / cache.CODEGEN).mkdir()
    (tmp_path / cache.CODEGEN / "plant_x.py").write_text("")
    assert cache.info()["compiled_plant_modules"] == ["plant_x.py"]
    cache.clear()
    assert not (tmp_path / cache.CODEGEN).exists()


def test_with_the_cache_off_nothing_is_written_to_the_cache_folder(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.ENV_DIR, str(tmp_path))
    monkeypatch.setattr(codegen, "_loaded", {})
    with cache.disabled():
        single, _ = codegen.kernels()
    assert not (tmp_path / cache.CODEGEN).exists()
    out = np.empty(17)
    a = np.concatenate([np.array(dynamics.hover_state(VehicleParams())), np.zeros(8),
                        codegen.parameters(VehicleParams())])
    single(a, out)
    assert np.all(np.isfinite(out))


def test_compiled_plant_must_be_a_bool():
    c = Config()
    c.simulation.compiled_plant = "yes"
    with pytest.raises(ValueError, match="simulation.compiled_plant = "):
        c.validate()
