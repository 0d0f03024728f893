"""Newton's rounding floor (16 eps max |J| |x|) never passes a residual when the Jacobian has an infinite
entry: such an iterate has no rounding level, and tol alone judges it."""

import numpy as np
import pytest
import scipy.sparse as sps

from symspiral.numeric.newton import SingularJacobian, newton


def test_an_infinite_jacobian_entry_is_no_convergence():
    # (a lac:3 span whose end radius is under its closed forms' rounding gave ∂/∂ρ = inf: the floor was inf,
    # and a residual of 0.88 was reported converged, a spline whose spans miss their next knots by 0.04)
    def fun(x):
        return np.array([x[0] - 2.0, x[1] - 3.0]), sps.csr_matrix(np.array([[1.0, np.inf], [0.0, 1.0]]))

    try:
        res = newton(fun, np.array([1.0, 1.0]), maxiter=5, lm=False)
    except SingularJacobian:
        return
    assert not res.converged and res.residual > 1.0


def test_a_finite_jacobian_keeps_its_floor():
    def fun(x):
        return np.array([x[0] ** 2 - 2.0]), sps.csr_matrix(np.array([[2.0 * x[0]]]))

    res = newton(fun, np.array([1.0]), tol=0.0)
    assert res.converged and res.x[0] == pytest.approx(np.sqrt(2.0), rel=1e-15)
