"""`_ray.pairs`: a function of one (observer, element) pair mapped over every pair, its arguments named by role."""

import jax.numpy as jnp
import numpy as np
import pytest

from qsam_jax.ground import _ray


def one_pair(observer, centre, offset, scale):
    return scale * jnp.sum((observer - centre) ** 2) + offset


OBSERVERS, CENTRES = np.arange(12.0).reshape(4, 3), np.arange(6.0).reshape(2, 3) ** 2
OFFSETS = np.arange(8.0).reshape(4, 2)  # one per (observer, element) pair


def test_every_pair_is_the_function_of_that_pair():
    at = _ray.pairs(one_pair, observer=("observer",), element=("centre",), pair=("offset",))
    got = at(OBSERVERS, CENTRES, OFFSETS, 0.5)  # scale: shared
    assert got.shape == (4, 2)
    for o in range(4):
        for e in range(2):
            assert float(got[o, e]) == float(one_pair(OBSERVERS[o], CENTRES[e], OFFSETS[o, e], 0.5))


def test_unknown_names_are_refused():
    with pytest.raises(ValueError, match=r"\['centres'\] are not positional parameters of one_pair"):
        _ray.pairs(one_pair, element=("centres",))
