"""The servos' horn range and slew inside the tension programme (issue 25): what they allow designs, what they
do not is refused by the limit that binds."""

from __future__ import annotations

import numpy as np
import pytest

from pantomime.design import design, gesture
from pantomime.design.servo_limits import RANGE_ROOM, ServoLimits, gradient_operator
from pantomime.design.targets import HandTarget, minimum_jerk
from pantomime.errors import DesignError

CIRCLE_POSE = np.radians([-90.0, 45.0, 180.0, 60.0])  # [rad] the seed's angles of the circle's centre (issue 25)
#: [m] the bundled gestures' forward predictions follow their targets to 0.03-2.2 um RMS, max < 6 um
#: (docs/design.md): the usual tracking, with room for a different motion
USUAL_RMS, USUAL_MAX = 5e-6, 10e-6


def circle(arm, radius: float, duration: float = 4.0) -> HandTarget:
    """A horizontal hand circle [m] (the y-z plane: x is up) about the hand at CIRCLE_POSE, at rest at its ends."""
    t = np.linspace(0.0, duration, 201)
    angle = 2 * np.pi * minimum_jerk(t / duration)
    centre = arm.hand_position(arm.q_from_euler(CIRCLE_POSE))
    hand = centre + radius * np.column_stack([np.zeros_like(t), np.cos(angle), np.sin(angle)])
    return HandTarget(t, hand, label=f"horizontal circle, radius {radius} m")


@pytest.mark.slow
def test_the_horizontal_circle_designs_in_1g_within_the_usual_tracking(arm):
    """The 8 cm circle (4 cm radius, 8 cm across) over 4 s: refused before, 'INFSP: horn angle outside its range ...
    6.364 rad'."""
    result = design(arm, circle(arm, 0.04), 9.81, refine=False)
    tracking = result.tracking
    print(f"\ncircle: {tracking.summary()}; {result.tensions.passes} programmes")
    assert tracking.rms <= USUAL_RMS and tracking.max <= USUAL_MAX
    assert not tracking.stops_touched and not tracking.slack
    servos = [m.servo for m in arm.muscle_file.muscles]
    lo, hi = np.array([s.range[0] for s in servos]), np.array([s.range[1] for s in servos])
    assert np.all(result.servo.lam >= lo) and np.all(result.servo.lam <= hi)
    assert np.all(np.abs(result.servo.lam_rate) <= np.array([s.speed for s in servos]))
    infsp = arm.muscle_names.index("INFSP")
    assert hi[infsp] - result.servo.lam[:, infsp].max() < 1e-3  # the limit did bind: INFSP's horn at its end


def test_the_8_cm_radius_circle_is_refused_at_the_2_N_floor_naming_the_range_and_the_floor_that_works(arm):
    """The issue's figures (INFSP 8.678 rad) are of the 8 cm radius: at the 2 N floor no tensions exist at
    t = 1.22-1.68 s (bounded least squares per sample: certain); the refusal names the horn ranges and the
    highest floor with tensions there (a linear programme), which the next test designs with."""
    with pytest.raises(DesignError) as caught:
        design(arm, circle(arm, 0.08), 9.81, verify=False)
    message = str(caught.value)
    assert "produce the torques this motion needs at t = 1.22-1.68 s" in message
    assert "INFSP (the horn range, " in message and "--pretension 1.04 or lower" in message


@pytest.mark.slow
def test_the_8_cm_radius_circle_designs_at_the_floor_its_refusal_names(arm):
    tracking = design(arm, circle(arm, 0.08), 9.81, refine=False, pretension=1.04).tracking
    assert tracking.rms <= USUAL_RMS and tracking.max <= USUAL_MAX and not tracking.slack


@pytest.mark.slow
def test_a_wave_within_the_slew_designs_and_one_beyond_it_is_refused_by_muscle_and_slew(arm):
    # 1.5x: refused before ("INFSP: horn faster than the servo can slew ... worst -20.157 rad/s")
    fast = design(arm, gesture(arm, "wave", speed=1.5), 9.81, verify=False, stiffness_margin=None)
    speed = np.array([m.servo.speed for m in arm.muscle_file.muscles])
    assert not fast.servo.violations and np.all(np.abs(fast.servo.lam_rate) <= speed)
    assert np.abs(fast.servo.lam_rate / speed).max() > 0.99  # the slew did bind
    with pytest.raises(DesignError, match=r"keep every horn within its servo's slew .*\n  \w+: horn faster than its "
                       r"servo slews at t = 2\.\d\d"):  # fmt: skip
        design(arm, gesture(arm, "wave", speed=2.0), 9.81, verify=False, stiffness_margin=None)


def test_the_rate_rows_are_the_rates_the_servo_check_uses():
    t = np.cumsum(np.r_[0.0, np.random.default_rng(3).uniform(0.01, 0.03, 40)])  # [s] uneven steps
    y = np.sin(3 * t)[:, None] * np.arange(1, 4)
    np.testing.assert_allclose(gradient_operator(t) @ y, np.gradient(y, t, axis=0), rtol=1e-12, atol=1e-12)


def test_the_range_bounds_are_the_tension_law_with_the_horn_at_its_ends(arm):
    """Independently of the programme: the ceiling, inverted through the tubing law, puts the horn at its end."""
    q = np.repeat(arm.q_from_euler(CIRCLE_POSE)[None], 5, axis=0)
    limits = ServoLimits(arm, np.linspace(0.0, 0.1, 5), q, np.zeros((5, arm.nv)), 2.0)
    lower, upper, _, upper_kind = limits.bounds()
    layer = arm.muscles
    horn = upper_kind[0] == 3  # muscles whose ceiling here is the horn range
    assert horn.any()
    L = limits.lengths[0][0]
    lam = (layer.stretch_for_force(upper[0]) - L + layer.slack_length) / layer.horn_radius
    np.testing.assert_allclose(lam[horn], limits.hi[horn] - RANGE_ROOM, atol=1e-9)  # [rad] rounding of the inverse
    assert np.all(lower == 2.0)  # every horn at its start leaves the tubing slack here: the floor is the pretension


@pytest.mark.slow
def test_a_fine_command_rate_sees_the_slew_a_coarse_one_sees(arm):
    """Issue 25: ``--rate 1000`` was refused after 59 s for a slew the same target at 50 Hz did not have."""
    from pantomime.design.designer import DesignOptions

    target = circle(arm, 0.02, duration=2.0)
    peaks = []
    for rate in (50.0, 1000.0):
        result = design(arm, target, 9.81, DesignOptions(rate=rate), refine=False)
        assert result.tracking.rms <= USUAL_RMS
        peaks.append(np.abs(result.servo.lam_rate).max(axis=0))
    # the same horn rates [rad/s] to 2 % (the 50 Hz samples straddle the peaks: 2.75 against 2.75 rad/s seen)
    np.testing.assert_allclose(peaks[1], peaks[0], rtol=0.02, atol=0.02)
