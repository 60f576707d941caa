"""sto.core.linalg gives numpy.linalg's numbers bit for bit, and its errors."""

import numpy as np
import pytest

from sto.core import linalg

RNG = np.random.default_rng(34)
SHAPES = [(3, 10), (10, 3), (4, 4), (1, 7), (7, 1)]


def _same(a, b):
    assert a.shape == b.shape and a.dtype == b.dtype
    assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("shape", SHAPES)
def test_lstsq_and_qr_as_numpy(shape):
    A = RNG.standard_normal(shape)
    b = RNG.standard_normal(shape[0])
    _same(linalg.lstsq(A, b), np.linalg.lstsq(A, b, rcond=None)[0])
    _same(linalg.lstsq(A.T.copy().T, b), np.linalg.lstsq(A, b, rcond=None)[0])
    for got, want in zip(linalg.qr_complete(A), np.linalg.qr(A, mode="complete"), strict=True):
        _same(got, want)
    for got, want in zip(linalg.qr_complete(A.T), np.linalg.qr(A.T, mode="complete"), strict=True):
        _same(got, want)


@pytest.mark.parametrize("n", [1, 3, 8])
def test_solve_eigh_norm_as_numpy(n):
    a = RNG.standard_normal((n, n))
    b = RNG.standard_normal(n)
    _same(linalg.solve(a, b), np.linalg.solve(a, b))
    s = a @ a.T
    for got, want in zip(linalg.eigh(s), np.linalg.eigh(s), strict=True):
        _same(got, want)
    _same(linalg.eigvalsh(s), np.linalg.eigvalsh(s))
    assert linalg.norm(b) == float(np.linalg.norm(b))


def test_errors_as_numpy():
    with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
        linalg.solve(np.zeros((2, 2)), np.ones(2))
    with pytest.raises(np.linalg.LinAlgError, match="non-finite"):
        linalg.lstsq(np.array([[1.0, np.inf]]), np.ones(1))
    with pytest.raises(np.linalg.LinAlgError, match="non-finite"):
        linalg.lstsq(np.ones((1, 2)), np.array([np.nan]))
    # after an error the error state is numpy's again
    with np.errstate(invalid="raise"):
        with pytest.raises(FloatingPointError):
            np.sqrt(np.array([-1.0]))


def test_other_input_goes_to_numpy():
    a = np.arange(4.0).reshape(2, 2) + np.eye(2)
    _same(
        linalg.solve(a.astype(np.float32), np.ones(2)),
        np.linalg.solve(a.astype(np.float32), np.ones(2)),
    )
    _same(linalg.lstsq(a, np.ones((2, 2))), np.linalg.lstsq(a, np.ones((2, 2)), rcond=None)[0])


@pytest.mark.parametrize("shape", SHAPES)
def test_qr_diagonal_as_numpy(shape):
    A = RNG.standard_normal(shape)
    Q, d = linalg.qr_complete_diagonal(A)
    Qn, Rn = np.linalg.qr(A, mode="complete")
    _same(Q, Qn)
    _same(np.ascontiguousarray(d), np.diag(Rn).copy())
