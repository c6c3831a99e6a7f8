"""Rig advice (issue 25): the re-scored spread, the servo limits of a suggested rig, its file read back."""

from __future__ import annotations

import re

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.cli import main
from pantomime.design import gesture
from pantomime.design.designer import DesignOptions, design_open_loop
from pantomime.design.rig.candidate import CORD_BOUNDS, RADIUS_BOUNDS, REST_LENGTH_BOUNDS, MuscleRig, arm_with, rig_of
from pantomime.design.rig.colours import tubing_range
from pantomime.design.rig.fixed_plan import curve_factor, muscle_tubing, plan_data, spread_of
from pantomime.design.robust import static_spread
from pantomime.parameters.prior import default_prior
from pantomime.parameters.space import curve_key

RATE = 20.0  # [Hz] the reach sampled coarsely: the holds every 0.1 s are the same, the designs 2.5x faster
#: [-] relative: the split score against static_spread (measured 2e-10: the same central differences but the
#: curves', analytic here; a wrong k, sign or colour grouping shows at the per cent level)
SAME_SCORE = 1e-6
STRIDE = 0.5  # [s] holds for the comparison (the split is exact at any spacing; 5x fewer than the default)


def _options():
    return DesignOptions(rate=RATE)


def _own_score(design):
    """The split score of ``design`` on its own rig, and static_spread's."""
    arm = design.arm
    belief = default_prior(arm)
    data = plan_data(design, belief, "reach", stride=STRIDE)
    file = arm.muscle_file
    tubing = [muscle_tubing(data, j, curve_key(m, file), m.curve, m.tubing_rest_length)
              for j, m in enumerate(file.muscles)]  # fmt: skip
    factors = {curve_key(m, file): curve_factor(m.curve) for m in file.muscles}
    return spread_of(data, tubing, factors)[0], static_spread(design, belief, STRIDE).spread


@pytest.mark.slow
def test_the_split_score_is_static_spread_on_the_bundled_rig_and_on_another():
    arm = load_arm().with_shoulder("spherical")
    rig = list(rig_of(arm))
    rig[0] = MuscleRig("red", 0.08, rig[0].cord_length - 0.02, rig[0].horn_radius)  # DELT1: a colour new to the file
    rig[4] = MuscleRig("gold", 0.06, rig[4].cord_length, rig[4].horn_radius)  # INFSP joins the gold muscles' curve
    other = arm_with(arm, rig, tubing_range(arm.muscle_file.curves))
    for a in (arm, other):
        split, direct = _own_score(design_open_loop(a, gesture(a, "reach"), 0.0, _options()))
        assert split == pytest.approx(direct, rel=SAME_SCORE)


@pytest.mark.slow
def test_rig_design_suggests_a_rig_within_the_servos_that_reads_back_and_reports_its_re_score(tmp_path, capsys):
    out = tmp_path / "rig"
    argv = ["rig-design", "reach", "--gravity", "0", "--out", str(out), "--rounds", "1", "--colours",
            "silver,gold", "--rate", f"{RATE:g}", "--ensemble", "0"]  # fmt: skip
    assert main(argv) == 0
    bundled = load_arm().with_shoulder("spherical")
    arm = load_arm(None, out / "muscles.toml").with_shoulder("spherical")  # the model reads it back
    for before, m in zip(bundled.muscle_file.muscles, arm.muscle_file.muscles):
        assert m.colour in ("silver", "gold", before.colour)
        assert REST_LENGTH_BOUNDS[0] - 1e-12 <= m.tubing_rest_length <= REST_LENGTH_BOUNDS[1] + 1e-12
        assert CORD_BOUNDS[0] <= m.cord_length <= CORD_BOUNDS[1]
        assert RADIUS_BOUNDS[0] <= m.servo.horn_radius <= RADIUS_BOUNDS[1]
    assert [m.colour for m in arm.muscle_file.muscles] != [m.colour for m in bundled.muscle_file.muscles]

    design = design_open_loop(arm, gesture(arm, "reach"), 0.0, _options())  # refuses what the servos cannot do
    servos = [m.servo for m in arm.muscle_file.muscles]
    lo, hi = (np.array([s.range[i] for s in servos]) for i in (0, 1))
    assert np.all(design.servo.lam >= lo) and np.all(design.servo.lam <= hi)
    assert np.all(np.abs(design.servo.lam_rate) <= np.array([s.speed for s in servos]))
    held = np.array([s.stall_torque / s.horn_radius for s in servos])  # [N] what each servo holds
    assert np.all(design.tensions.tension <= held)

    report = (out / "rig_report.md").read_text(encoding="utf-8")
    row = re.search(r"^\| reach_0g \| ([\d.]+) \| ([\d.]+) \|", report, re.M)
    assert row, report
    before = static_spread(design_open_loop(bundled, gesture(bundled, "reach"), 0.0, _options()),
                           default_prior(bundled)).spread  # fmt: skip
    after = static_spread(design, default_prior(arm)).spread
    assert (float(row[1]), float(row[2])) == (round(1e3 * before, 1), round(1e3 * after, 1))
    assert after < before

    capsys.readouterr()
    assert main(argv) == 1  # declared outputs: an existing muscle file is not replaced without --overwrite
    assert "exist already: add --overwrite" in capsys.readouterr().err
