"""The force sensors' rows as identification data (pantomime.identify.force_rows).

SYNTHETIC: a seeded true arm's force-sensor CSV (pantomime.identify.lab_geometry, 0.3 N noise).
The rows' tensions are checked against the muscle layer's own state on the Euler-form arm (an
independent path: other kinematics, one muscle state per row), their Jacobian against central
differences, and a fit of the rows alone from the nominal arm under the documented defaults
against the truth.
"""

import numpy as np
import pinocchio as pin
import pytest

from pantomime import load_arm
from pantomime.calibrate.errors import CalibrationDataError
from pantomime.identify.errors import IdentifyError
from pantomime.identify.fit import identify
from pantomime.identify.force_rows import STATIC_FREE, STEP, ForceRows
from pantomime.identify.lab_geometry import geometry_tensions
from pantomime.identify.observations import LabData
from pantomime.identify.problem import Problem
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.physics.muscle_layer import MuscleLayer

SEED = 2
KINDS = ("cord", "point", "curve")  # what the sensors inform
#: [N] tensions against the muscle layer's state on the Euler-form arm: the same model by other
#: kinematics (quaternion against three revolutes); measured ~1e-12
AGREE = 1e-9
#: [-] the forward-difference Jacobian against central differences of the residuals (relative norm):
#: forward truncation at STEP (1e-6 relative) on curvatures of ~1/(1 mm) of stretch; measured ~1e-5
JACOBIAN = 1e-3
TENSION = 0.2  # [N RMS] the identified arm's tensions at the rows against the truth's (test below)
#: [-] each Jacobian column (static inputs, the changed muscles' rows recomputed) against the forward
#: difference of the residuals through ``space.apply`` (the arm rebuilt), per entry over the largest entry:
#: the same step, so only round-off differs (d10f190 measured 5e-5 on entries up to 3.7e3 at the nominal arm)
COLUMN = 1e-6
WITHIN = 0.95  # share of the parameters within 3 posterior sigma of the truth (a Gaussian gives 99.7 %)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    arm = load_arm()
    truth = true_arm(arm, SEED)
    path = tmp_path_factory.mktemp("geometry") / "geometry.csv"
    path.write_text(geometry_tensions(truth, SEED), encoding="utf-8")
    return arm, truth, path, ForceRows.read(path, arm)


def test_the_rows_tensions_are_the_muscle_layers_on_the_euler_form_arm(lab):
    arm, truth, path, rows = lab
    euler = load_arm(shoulder="euler")
    table = [line.split(",") for line in path.read_text().splitlines() if line[:1] == "P"]
    taut = [r for r in table if float(r[7]) >= 3 * float(r[8])]
    assert len(taut) == rows.size
    data = euler.model.createData()
    names = list(euler.muscles.names)
    layer = MuscleLayer(euler.model, truth.arm.muscle_file.muscles)
    expected = []
    for r in taut:
        pin.forwardKinematics(euler.model, data, np.array([float(v) for v in r[1:5]]), np.zeros(euler.model.nv))
        lam = np.zeros(len(names))
        lam[names.index(r[5])] = float(r[6])
        expected.append(layer.state(data, lam, np.zeros(len(names)))[0].tension[names.index(r[5])])
    assert np.max(np.abs(rows.tensions(truth.arm) - np.array(expected))) < AGREE


def test_the_truth_fits_its_rows_at_their_noise(lab):
    _, truth, _, rows = lab
    r = rows.residual(truth.arm)
    # 479 rows of 0.3 N noise: chi^2/n is 1 within ~0.07 (1 sigma); the nominal arm misses by far more
    assert 0.8 < np.mean(r**2) < 1.2


def test_the_jacobian_is_the_residuals_slope(lab):
    arm, _, _, rows = lab
    space = ParameterSpace.of(arm, KINDS)
    theta = space.nominal
    J = rows.jacobian(space, arm, theta)
    rng = np.random.default_rng(0)
    d = rng.standard_normal(theta.size) * default_prior(arm, space).sigma * 1e-3
    central = (rows.residual(space.apply(arm, theta + d)) - rows.residual(space.apply(arm, theta - d))) / 2
    assert np.linalg.norm(J @ d - central) / np.linalg.norm(central) < JACOBIAN


def test_each_column_is_the_forward_difference_through_the_rebuilt_arm(lab):
    arm, _, _, rows = lab
    space = ParameterSpace.of(arm, KINDS)
    prior = default_prior(arm, space)
    theta = space.clip(prior.mean + prior.sigma * np.random.default_rng(1).standard_normal(prior.sigma.size))
    J = rows.jacobian(space, arm, theta)
    base = rows.residual(space.apply(arm, theta))
    for i in range(theta.size):  # off the nominal arm, where every muscle's inputs differ from the files'
        moved = theta.copy()
        moved[i] += STEP * max(abs(theta[i]), 1e-3)
        column = (rows.residual(space.apply(arm, moved)) - base) / (moved[i] - theta[i])
        assert np.max(np.abs(J[:, i] - column)) <= COLUMN * np.max(np.abs(J)), space.names[i]


def test_the_problem_carries_the_rows_after_the_markers(lab):
    arm, _, _, rows = lab
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS))
    data = LabData((), (), {}, None, forces=rows)
    with Problem(arm, prior, data, 1) as problem:
        x = np.zeros(problem.n)
        assert problem.data_size == rows.size
        assert np.allclose(problem.residual(x)[: rows.size], rows.residual(arm))
        J = problem.jacobian(x)
        assert J.shape == (rows.size + problem.n, problem.n)
        assert np.allclose(J[: rows.size], rows.jacobian(prior.space, arm, prior.mean) @ problem.L)


def test_the_rows_alone_identify_the_cords(lab):
    arm, truth, _, rows = lab
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS))
    result = identify(arm, prior, LabData((), (), {}, None, forces=rows), workers=1)
    assert 0.7 < result.chi2 / result.dof < 1.3
    post = result.posterior
    z = (post.mean - truth.theta_of(post.space.names)) / post.sigma
    assert np.mean(np.abs(z) < 3) >= WITHIN  # measured: all 111, the worst at 2.8
    # what the rows pin is each muscle's tension over the poses: the identified arm's, noise-free, against
    # the truth's. A fit of p coordinates to n rows of noise s misses the truth there by ~s sqrt(p / n):
    # 0.3 N sqrt(111 / 479) = 0.14 N (measured 0.10 N; the nominal arm's 2.3 N)
    identified = post.space.apply(arm, post.mean)
    assert np.sqrt(np.mean((rows.tensions(identified) - rows.tensions(truth.arm)) ** 2)) < TENSION


def test_an_unknown_muscle_or_a_malformed_row_is_refused_with_its_file(lab, tmp_path):
    arm, _, path, _ = lab
    renamed = tmp_path / "renamed.csv"
    renamed.write_text(path.read_text().replace(",DELT1,", ",DELT9,"), encoding="utf-8")
    with pytest.raises(IdentifyError, match=r"renamed\.csv.*DELT9"):
        ForceRows.read(renamed, arm)
    broken = tmp_path / "broken.csv"
    lines = path.read_text().splitlines()
    row = next(i for i, line in enumerate(lines) if line[:1] == "P")
    lines[row] = lines[row].replace(lines[row].split(",")[7], "heavy", 1)
    broken.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(CalibrationDataError, match="broken.csv"):
        ForceRows.read(broken, arm)


def test_the_inertias_and_damping_leave_the_rows_alone(lab):
    # why their Jacobian columns are zero without differencing (ForceRows.jacobian)
    arm, _, _, rows = lab
    space = ParameterSpace.of(arm)
    moved = space.nominal.copy()
    free = np.isin(space.kinds, STATIC_FREE)
    moved[free] *= 1.3
    assert free.sum() > 0
    np.testing.assert_array_equal(rows.residual(space.apply(arm, moved)), rows.residual(arm))
    assert not np.any(rows.jacobian(space, arm, space.nominal)[:, free])
