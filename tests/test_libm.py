"""losca.core.libm: numpy's transcendental functions through the C library, element by element."""

import math

import numpy as np
import pytest

from losca.core import libm

ANGLES = np.concatenate([np.random.default_rng(1).uniform(-40.0, 40.0, 5000), [0.0, -0.0, math.pi, -math.pi, 1e-300, 1e6, -7e5]])


@pytest.mark.parametrize("name", ["cos", "sin"])
def test_each_element_is_maths_own(name):
    got = getattr(libm, name)(ANGLES.reshape(-1, 3)).reshape(-1)
    want = np.array([getattr(math, name)(a) for a in ANGLES])
    assert got.tobytes() == want.tobytes()


def test_arctan2_broadcasts_and_is_maths_own():
    rng = np.random.default_rng(2)
    y, x = rng.normal(size=(300, 1)), rng.normal(size=(1, 40))
    x[0, :3] = (0.0, -0.0, -1.0)
    got = libm.arctan2(y, x)
    want = np.array([[math.atan2(a, b) for b in x[0]] for a in y[:, 0]])
    assert got.shape == (300, 40) and got.tobytes() == want.tobytes()
    assert libm.arctan2(-0.0, -1.0) == -math.pi


def test_log_is_maths_own():
    values = np.random.default_rng(3).lognormal(0.0, 5.0, 4000)
    assert libm.log(values).tobytes() == np.array([math.log(v) for v in values]).tobytes()


def test_wrapped_is_atan2_of_maths_sine_and_cosine():
    """atan2(sin a, cos a) to the bit, a zero as +0 (as numpy's ``angle(exp(1j a))`` gives it), in
    [-pi, pi], and a itself to rounding inside (-pi, pi)."""
    wrapped = libm.wrapped(ANGLES)
    assert wrapped.tobytes() == np.array([math.atan2(math.sin(a), math.cos(a)) + 0.0 for a in ANGLES]).tobytes()
    assert not np.signbit(libm.wrapped(np.array([-0.0, 0.0]))).any()
    assert np.all(np.abs(wrapped) <= math.pi)
    inside = np.abs(ANGLES) < 3.0
    np.testing.assert_allclose(wrapped[inside], ANGLES[inside], rtol=0.0, atol=1e-15)
