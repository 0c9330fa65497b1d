"""The block Levenberg-Marquardt of the refinement against dense linear algebra and scipy."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from shipid.identification import OutputErrorProblem, OutputErrorSettings
from shipid.identification.output_error.fit import _Objective
from shipid.identification.output_error.solver import _damped_step, levenberg_marquardt
from support import short_trials

NOISE = {"x": 0.5, "y": 0.5, "psi": 1e-3, "u": 5e-3, "v": 5e-3, "r": 1e-4}  # SI, given


@pytest.fixture(scope="module")
def small(mariner):
    """A two-trial problem (four segments) on clean data with given noise levels, a few
    coefficients 0.2 % off the truth."""
    settings = OutputErrorSettings(noise=NOISE)
    problem = OutputErrorProblem(list(short_trials()[:2]), mariner, settings)
    truth = mariner.coefficient_vector()
    start = truth * (1 + 2e-3 * np.random.default_rng(0).standard_normal(len(truth)))
    objective = _Objective(problem, start, np.eye(len(truth)))
    theta = np.concatenate([start, problem.measured_states().ravel()])
    scale = np.concatenate([np.abs(start), problem.state_scale().ravel()])
    return objective, theta, scale


def test_block_normal_equations_and_damped_step_match_the_dense_jacobian(small):
    objective, theta, scale = small
    f = objective.residuals(theta)
    blocks = objective.blocks(theta)
    dense = blocks.dense() * scale
    assert dense.shape == (len(f), len(theta))
    n_cc, n_cs, bands, g = blocks.normal(f, scale)
    normal = dense.T @ dense
    p = objective.n_coef
    size = np.max(np.abs(normal))
    np.testing.assert_allclose(n_cc, normal[:p, :p], rtol=0, atol=1e-13 * size)
    np.testing.assert_allclose(n_cs, normal[:p, p:], rtol=0, atol=1e-13 * size)
    np.testing.assert_allclose(g, dense.T @ f, rtol=1e-12, atol=1e-13 * np.max(np.abs(g)))
    damping = 1e-3 * np.max(np.diag(normal))
    step = _damped_step(n_cc, n_cs, bands, g, damping)
    reference = np.linalg.solve(normal + damping * np.eye(len(g)), -g)
    np.testing.assert_allclose(step, reference, rtol=0, atol=1e-10 * np.max(np.abs(reference)))


def test_block_solver_reaches_the_dense_trust_region_solution(small):
    """The same minimum as scipy's trust-region reflective solver on the dense Jacobian."""
    objective, theta, scale = small
    found = levenberg_marquardt(
        objective.residuals, objective.blocks, theta, scale, max_nfev=12, tol=1e-12
    )
    dense = least_squares(
        objective.residuals,
        theta,
        jac=objective.jacobian,
        method="trf",
        x_scale=scale,
        ftol=1e-12,
        xtol=1e-12,
        gtol=1e-12,
        max_nfev=12,
    )
    assert not found.spent
    assert found.cost == pytest.approx(dense.cost, rel=1e-6, abs=1e-12)
    np.testing.assert_allclose(found.x[: objective.n_coef], dense.x[: objective.n_coef], rtol=1e-9)
    np.testing.assert_allclose(found.x, dense.x, rtol=0, atol=1e-9 * np.max(np.abs(dense.x)))


def test_compressed_jacobian_keeps_the_normal_matrix(small):
    objective, theta, _ = small
    blocks = objective.blocks(theta)
    dense, compressed = blocks.dense(), blocks.compressed()
    assert compressed.shape[1] == dense.shape[1] and len(compressed) < len(dense) / 4
    normal = dense.T @ dense
    np.testing.assert_allclose(
        compressed.T @ compressed, normal, rtol=0, atol=1e-12 * np.max(np.abs(normal))
    )
