import numpy as np
import pytest
from numpy.testing import assert_allclose


def translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


# Not symmetric and not commuting with A, so an order or transpose bug shows.
A = np.array([[0.0, -1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]])
B = np.array([[1.0, 0.0, 0.0, 0.5], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -0.25], [0.0, 0.0, 0.0, 1.0]])


def test_starts_with_identity(backend):
    s = backend.MatrixStack()
    assert_allclose(s.top(), np.eye(4))
    assert len(s) == 1


def test_push_stores_top_times_m(backend):
    s = backend.MatrixStack()
    s.push(A)
    assert_allclose(s.top(), A)
    s.push(B)
    assert_allclose(s.top(), A @ B, atol=1e-6)
    assert not np.allclose(A @ B, B @ A)
    assert len(s) == 3


def test_pop_restores_previous_top(backend):
    s = backend.MatrixStack()
    s.push(A)
    s.push(B)
    s.pop()
    assert_allclose(s.top(), A)
    s.pop()
    assert_allclose(s.top(), np.eye(4))


def test_pop_base_identity_is_an_error(backend):
    s = backend.MatrixStack()
    with pytest.raises(IndexError):
        s.pop()
    s.push(translation(1, 2, 3))
    s.pop()
    with pytest.raises(IndexError):
        s.pop()
    assert_allclose(s.top(), np.eye(4))


def test_clear_goes_back_to_identity(backend):
    s = backend.MatrixStack()
    s.push(A)
    s.push(B)
    s.clear()
    assert len(s) == 1
    assert_allclose(s.top(), np.eye(4))
    s.push(B)
    assert_allclose(s.top(), B)


def test_push_refuses_wrong_shape(backend):
    s = backend.MatrixStack()
    with pytest.raises(ValueError, match=r"3, 3"):
        s.push(np.eye(3))
    assert len(s) == 1


def test_top_is_a_copy(backend):
    s = backend.MatrixStack()
    s.push(A)
    t = s.top()
    t[0, 0] = 42.0
    assert_allclose(s.top(), A)
