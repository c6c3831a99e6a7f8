"""Gravity settings: numbers, vectors, files and the parabolic-flight profile."""

import numpy as np
import pytest

from pantomime import GravityError, parabolic_flight
from pantomime.physics.gravity import STANDARD_GRAVITY, as_gravity


def test_number_means_down_the_x_axis():
    np.testing.assert_array_equal(as_gravity(9.81)(3.0), [-9.81, 0, 0])
    np.testing.assert_array_equal(as_gravity("0")(0.0), [0, 0, 0])
    np.testing.assert_array_equal(as_gravity([0, -1.0, 0])(0.0), [0, -1, 0])


def test_parabola_profile():
    g = parabolic_flight(seed=1)
    assert abs(g(-10.0)[0] + 1.8 * STANDARD_GRAVITY) < 1e-9  # pull-up
    zero_g = np.array([g(t) for t in np.arange(0.0, 22.0, 0.1)])
    assert np.abs(zero_g).max() <= 0.0100001 * STANDARD_GRAVITY  # residual jitter only
    assert np.abs(zero_g).max() > 0.001 * STANDARD_GRAVITY
    assert abs(g(40.0)[0] + 1.8 * STANDARD_GRAVITY) < 1e-9  # pull-out
    np.testing.assert_array_equal(parabolic_flight(seed=1)(5.0), g(5.0))  # seeded


def test_gravity_file(tmp_path):
    path = tmp_path / "g.csv"
    path.write_text("# accelerometer log\nt [s],gx [m/s^2],gy [m/s^2],gz [m/s^2]\n0,-9.81,0,0\n2,0,0,0\n")
    g = as_gravity(str(path))
    np.testing.assert_allclose(g(1.0), [-4.905, 0, 0])
    np.testing.assert_array_equal(g.breakpoints, [0.0, 2.0])


@pytest.mark.parametrize(
    "text, message",
    [
        ("t,gx,gy,gz\n0,1,2,3\n", "header"),
        (
            "t [s],gx [m/s^2],gy [m/s^2],gz [m/s^2]\n0,1,2,3\n0,1,2,3\n",
            r"line 3, column 't \[s\]': time 0 does not increase",
        ),
        ("t [s],gx [m/s^2],gy [m/s^2],gz [m/s^2]\n0,1,2,nan\n", r"line 2, column 'gz \[m/s\^2\]': nan is not finite"),
    ],
)
def test_bad_gravity_files(tmp_path, text, message):
    path = tmp_path / "g.csv"
    path.write_text(text)
    with pytest.raises(GravityError, match=message):
        as_gravity(str(path))
