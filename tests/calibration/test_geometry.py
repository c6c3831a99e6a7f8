import numpy as np
import pinocchio as pin
import pytest

from pantomime import load_arm
from pantomime.calibrate import CalibrationDataError, fit_geometry
from pantomime.calibrate import synthetic as S
from pantomime.calibrate.geometry import PoseKinematics, free_points, model_stretch
from tests.calibration.calib_helpers import write

MUSCLES = ("DELT2", "BIClong", "BRA")  # one shoulder-only, one two-joint, one elbow-only


@pytest.fixture(scope="module")
def world():
    rng = np.random.default_rng(7)
    arm = load_arm(shoulder="euler")
    true = S.perturbed_muscles(arm.muscle_file.muscles, rng)
    return arm, true, rng


def test_vectorised_stretch_equals_the_muscle_layer(world):
    arm, true, rng = world
    q = np.array([arm.rest_euler + rng.normal(0, 0.3, 4) for _ in range(5)])
    kin = PoseKinematics(arm.model, q)
    lam = rng.uniform(0, 3, 5)
    for m in true:
        reference = model_stretch(arm.model, m, kin.datas, lam)
        # Same sums of the same segment lengths: round-off only (1e-12 m).
        np.testing.assert_allclose(kin.stretch(m, np.arange(5), lam), reference, atol=1e-12)


def test_free_points_are_the_ends_of_joint_crossing_segments(world):
    arm, _, _ = world
    by_name = {m.name: m for m in arm.muscle_file.muscles}
    assert free_points(by_name["SUPSP"]) == [0, 1]
    assert free_points(by_name["TRIlong"]) == [0, 1, 3, 4]  # path[2] only joins upper_arm points


def test_recovers_path_points_within_their_uncertainty(tmp_path, world):
    arm, true, rng = world
    csv = write(tmp_path, "g.csv", S.geometry_csv(arm, true, rng, poses=40, names=list(MUSCLES)))
    r = fit_geometry(csv, plot=tmp_path / "g.png")
    truth = {m.name: m for m in true}
    z = []
    for u in r.updates:
        if u["field"] == "tubing_curve":  # fitted with its muscles since issue 24 (the next test)
            continue
        if u["field"] == "cord_length":  # fitted with the points since issue 24; the truth kept its cord
            z.append((u["value"] - truth[u["muscle"]].cord_length) / u["sigma"])
            continue
        i = int(u["field"][5 : u["field"].index("]")])
        z += list((np.array(u["value"]) - truth[u["muscle"]].path[i].xyz) / np.array(u["sigma"]))
    z = np.array(z)
    assert len(z) == 3 * 8 + len(MUSCLES)  # 8 free points, 3 cords
    # 3-sigma per coordinate (see test_pendulum.py) and an honest scale overall: the rms of
    # 27 normalized errors of correct sigmas is 1 within about +/- 0.4 (chi distribution).
    assert np.all(np.abs(z) < 3.5), z
    assert 0.6 < np.sqrt(np.mean(z**2)) < 1.4
    assert not r.residuals["bad_poses"]
    assert (tmp_path / "g.png").exists()


def test_a_corrupted_pose_is_reported(tmp_path, world):
    arm, true, rng = world
    text = S.geometry_csv(arm, true, rng, poses=30, names=["DELT2"])
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("P07,"))
    cells = lines[i].split(",")
    cells[7] = f"{float(cells[7]) + 6.0:.3f}"  # [N] a 20-sigma sensor glitch
    lines[i] = ",".join(cells)
    r = fit_geometry(write(tmp_path, "bad.csv", "\n".join(lines) + "\n"))
    bad = r.residuals["bad_poses"]
    worst = max(bad, key=lambda b: abs(b["normalized"]))
    assert worst["line"] == i + 1 and abs(worst["normalized"]) > 10
    assert any(f"line {i + 1}: pose P07" in n for n in r.notes)


def test_too_few_poses(tmp_path, world):
    arm, true, rng = world
    csv = write(tmp_path, "few.csv", S.geometry_csv(arm, true, rng, poses=4, names=["DELT2"]))
    with pytest.raises(CalibrationDataError, match="too few taut rows for 'DELT2'"):
        fit_geometry(csv)


def test_unknown_muscle(tmp_path, world):
    arm, true, rng = world
    text = S.geometry_csv(arm, true, rng, poses=3, names=["DELT2"]).replace(",DELT2,", ",DELTX,")
    with pytest.raises(CalibrationDataError, match=r"x.csv, line 4: unknown muscle 'DELTX'"):
        fit_geometry(write(tmp_path, "x.csv", text))


def test_pinocchio_is_the_kinematics(world):
    # Guard: the fit's poses are the Euler form of the real model (q = seed angles).
    arm, _, _ = world
    assert arm.model.nq == 4 and isinstance(arm.model, pin.Model)


def test_holding_the_curves_keeps_the_files(tmp_path, world):
    """``curves="hold"``: the curve is not an update, and the block says how the cords move with it."""
    arm, true, rng = world
    r = fit_geometry(write(tmp_path, "h.csv", S.geometry_csv(arm, true, rng, poses=30, names=["BRA"])), curves="hold")
    assert not [u for u in r.updates if u["field"] == "tubing_curve"]
    held = r.extra["covariance"]["given"]["names"]
    assert held == ["curve.green.k", "curve.green.toe_force", "curve.green.toe_strain"]


#: the muscles of two colours (gold: two shoulder muscles; green: elbow-only and the two-joint TRIlat)
SHARED = ("DELT1", "DELT2", "BRA", "TRIlat")
#: each colour's force scale on the true arm against the file's: 10 % and 8 % off (the [E] 10 % band)
SCALE = {"gold": 1.10, "green": 0.92}


@pytest.fixture(scope="module")
def scaled_world(tmp_path_factory):
    """Seeded force-sensor data of an arm whose curves are off by ``SCALE``, fitted with the curves free."""
    import dataclasses

    rng = np.random.default_rng(11)
    arm = load_arm(shoulder="euler")
    moved = S.perturbed_muscles(arm.muscle_file.muscles, rng)
    true = tuple(dataclasses.replace(m, curve=m.curve.scaled(SCALE[m.colour])) if m.colour in SCALE else m
                 for m in moved)  # fmt: skip
    path = tmp_path_factory.mktemp("scaled") / "g.csv"
    csv = write(path.parent, path.name, S.geometry_csv(arm, true, rng, poses=40, names=list(SHARED)))
    return arm, {m.name: m for m in true}, csv, fit_geometry(csv)


def test_a_curve_off_by_ten_percent_is_fitted_with_its_muscles(scaled_world):
    arm, true, _, r = scaled_world
    # 160 rows of correct sigmas: the RMS of the normalized residuals is 1 within about 0.1
    assert 0.8 < r.residuals["rms_normalized"] < 1.2, r.residuals["rms_normalized"]
    z = []
    for colour, muscle in (("gold", "DELT1"), ("green", "BRA")):
        fitted = [u for u in r.updates if u["field"] == "tubing_curve" and u["colour"] == colour][0]
        curve = true[muscle].curve
        g = curve.gradient(0.5)  # the force scale: F(50 %) [N], what a common factor moves
        params = [fitted["value"][k] for k in ("k", "toe_force", "toe_strain")]
        value = arm.muscle_file.curves[colour].with_params(params)
        sigma = float(np.sqrt(g @ np.array(fitted["covariance"]) @ g))
        z.append((float(value.force(0.5)) - float(curve.force(0.5))) / sigma)
        assert sigma < 0.02 * float(curve.force(0.5))  # pinned well below the 10 % prior
    for name in SHARED:
        cord = r.estimates[f"{name}.cord_length"]
        z.append((cord.value - true[name].cord_length) / cord.sigma)
    assert np.all(np.abs(z) < 3.0), np.round(z, 2)


def test_the_record_makes_the_prior_with_cords_and_curves_correlated(tmp_path, scaled_world):
    """calibrate apply writes the fitted curve and the block; from_records makes them the prior."""
    import shutil

    from pantomime.calibrate import apply_results, save_result
    from pantomime.parameters import ParameterSpace, from_records
    from pantomime.physics.arm import bundled_model_dir

    _, _, _, r = scaled_world
    for name in ("pantomime_arm.urdf", "muscles.toml"):
        shutil.copy2(bundled_model_dir() / name, tmp_path / name)
    apply_results([save_result(r, tmp_path / "g.result.json")], urdf=tmp_path / "pantomime_arm.urdf",
                  records_dir=tmp_path / "records")  # fmt: skip
    applied = load_arm(tmp_path / "pantomime_arm.urdf")
    prior = from_records(applied, tmp_path / "records", ParameterSpace.of(applied))
    names = r.extra["covariance"]["names"]
    i, j = prior.space.index("curve.gold.k"), prior.space.index("DELT1.cord_length")
    fit_cov = np.array(r.extra["covariance"]["covariance"])
    a, b = names.index("curve.gold.k"), names.index("DELT1.cord_length")
    np.testing.assert_allclose(prior.covariance[i, j], fit_cov[a, b], rtol=1e-9)  # the block, as fitted
    assert prior.covariance[i, j] != 0.0  # the cords move with their colour's curve in every draw
    assert prior.covariance[i, prior.space.index("BRA.cord_length")] == 0.0  # not with another colour's
    idx = [prior.space.index(f"curve.gold.{p}") for p in ("k", "toe_force", "toe_strain")]
    g = applied.muscle_file.curves["gold"].gradient(0.5)  # the force scale, F(50 %) [N]
    bundled = np.array(load_arm().muscle_file.curves["gold"].covariance)
    assert g @ prior.covariance[np.ix_(idx, idx)] @ g < 0.05**2 * (g @ bundled @ g)  # 20x narrower than the file's
    assert applied.muscle_file.curves["gold"].k == pytest.approx(r.estimates["curve.gold.k"].value, rel=1e-4)
