"""The body-frame figure of docs/conventions.md: it is written, and the conventions it
prints are the ones the dynamics use."""

import numpy as np

from rotorloss_drake import dynamics
from rotorloss_drake.params import VehicleParams
from rotorloss_drake.plotting.frame_figure import (
    moment_coefficients,
    moment_convention_lines,
    plot_body_frame,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_body_frame_figure_is_a_non_empty_png(tmp_path):
    path = tmp_path / "sub" / "body_frame.png"
    out = plot_body_frame(path)
    assert out == str(path)
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 10_000  # bytes: a drawn figure, not an empty canvas
    # IHDR: width and height (big-endian) of the image [px].
    w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert w > 500 and h > 500


def test_printed_conventions_are_those_of_vehicle_md():
    lines = moment_convention_lines()
    assert lines[0] == r"$M_\phi = k\,l\,(\Omega_2^2 - \Omega_4^2)$"
    assert lines[1] == r"$M_\theta = k\,l\,(\Omega_3^2 - \Omega_1^2)$"
    assert lines[2] == r"$M_\psi = d\,(\Omega_1^2 + \Omega_3^2 - \Omega_2^2 - \Omega_4^2)$"
    assert lines[3] == r"$\Omega = -\Omega_1 + \Omega_2 - \Omega_3 + \Omega_4$"


def test_printed_coefficients_match_rotor_wrench():
    # Oracle: the coefficients the figure prints reproduce dynamics.rotor_wrench at
    # random rotor speeds, to 1e-12 relative.
    vp = VehicleParams()
    c = moment_coefficients(vp)
    rng = np.random.default_rng(7)
    for _ in range(5):
        O = rng.uniform(100.0, 1000.0, 4)
        _, (Mx, My, Mz), Onet = dynamics.rotor_wrench(O.tolist(), [1.0] * 4, vp)
        kl = vp.k_thrust * vp.arm_length
        np.testing.assert_allclose(Mx, kl * c["M_phi"] @ O**2, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(My, kl * c["M_theta"] @ O**2, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(Mz, vp.d_drag * c["M_psi"] @ O**2, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(Onet, c["Omega"] @ O, rtol=1e-12)
