"""StaticInputs writes the compiled restoring force's inputs of a theta exactly as building its arm does."""

from __future__ import annotations

import numpy as np
import pytest

from pantomime.errors import ModelFileError
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.parameters.static_inputs import StaticInputs

SAME = 1e-15  # [m, N/m, N, 1/m relative to 1] rounding of R xyz + t computed in another order


def flat(inputs) -> np.ndarray:
    """Every number of a (nested) tuple of arrays, in order."""
    if isinstance(inputs, tuple):
        return np.concatenate([flat(x) for x in inputs])
    return np.ravel(inputs).astype(float)


@pytest.mark.parametrize("fixture", ["arm", "linear_arm"])  # toe-law curves, and Hooke's-law ones (k only)
def test_static_inputs_equal_the_arm_of_theta(fixture, request):
    arm = request.getfixturevalue(fixture)
    space = ParameterSpace.of(arm)  # every kind: inertias and damping change nothing here
    prior = default_prior(arm, space)
    inputs = StaticInputs(space, arm)
    rng = np.random.default_rng(2)
    thetas = [space.clip(prior.mean + prior.factor() @ rng.normal(size=prior.factor().shape[1])) for _ in range(5)]
    together = inputs.many(np.array(thetas))  # the rows at once, as a Jacobian's columns are written
    for theta, row in zip(thetas, together, strict=True):
        built = flat(space.apply(arm, theta).static_inputs)
        written = flat(inputs(theta))
        scale = np.maximum(1.0, np.abs(built))
        assert np.max(np.abs(written - built) / scale) <= SAME
        assert np.max(np.abs(flat(row) - written) / scale) <= SAME
        assert not np.array_equal(written, flat(arm.static_inputs))  # theta did change them
    assert np.array_equal(flat(inputs(space.nominal)), flat(arm.static_inputs))
    points, params = inputs.stacked(np.array(thetas))  # the same numbers, stacked for one compiled call
    for c, row in enumerate(together):
        assert np.array_equal(points[c], row[6][0])
        assert np.array_equal(params[c], np.array(row[7])[[0, 2, 3, 4]])  # all but the horn radius


def test_static_inputs_refuse_an_unphysical_curve(arm):
    space = ParameterSpace.of(arm, ("curve",))
    theta = space.nominal
    theta[space.index(space.names[0])] = -1.0  # a curve's k
    with pytest.raises(ModelFileError, match="unphysical"):
        StaticInputs(space, arm)(theta)
