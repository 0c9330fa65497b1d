"""A Levenberg-Marquardt solver for the arrow-shaped multiple-shooting least-squares problem.

The Jacobian of the shooting residuals is block-sparse: each segment's rows depend on the
coefficient parameters ``z`` (p columns shared by all), on the segment's own initial state
(6 columns) and, in its 6 continuity-defect rows only, on the next segment's initial state.
The normal matrix is therefore an arrow: a dense p x p coefficient block, a coupling block and
a block-tridiagonal states block.  :func:`levenberg_marquardt` never forms the dense
Jacobian: it accumulates the normal equations segment by segment (:class:`BlockJacobian`),
eliminates the segment states through a banded Cholesky factorisation of the states block
(the Schur complement, a p x p reduced system) and damps the step Levenberg-Marquardt
fashion in variables scaled by ``scale`` (as ``x_scale`` in :func:`scipy.optimize.least_squares`),
the damping chosen so that the step fills a trust region, as in Moré's (1978) implementation
and scipy's ``"trf"``.  Time and memory grow linearly with the samples and
the segments.

Why not :func:`scipy.optimize.least_squares`: its ``"trf"`` and ``"lm"`` methods take the SVD
or QR of the dense m x (p + 6 n_segments) Jacobian (3 GB for thirteen full-rate KVLCC2
records), and its sparse ``tr_solver="lsmr"`` path solves the trust-region subproblem only
approximately, which on these stiffly weighted continuity rows converges poorly.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import LinAlgError, cho_factor, cho_solve, cho_solve_banded, cholesky_banded

N_STATE = 6
"""Unknown initial states per segment."""


@dataclass(frozen=True)
class SegmentBlock:
    """The rows of one segment in :class:`BlockJacobian`.

    ``first`` is its first row; ``block`` (rows, p + 6) the derivatives with respect to the p
    coefficient parameters and the segment's own 6 states; ``link`` (6, 6), or None, those of
    its last 6 rows (the continuity defect) with respect to the next segment's states.
    """

    first: int
    block: NDArray[np.float64]
    link: NDArray[np.float64] | None


@dataclass(frozen=True)
class BlockJacobian:
    """The block-sparse Jacobian of the shooting residuals (see the module docstring).

    Attributes
    ----------
    n_coef : int
        Coefficient parameter columns (first), then 6 state columns per segment.
    segments : tuple of SegmentBlock
    """

    n_coef: int
    segments: tuple[SegmentBlock, ...]

    @property
    def shape(self) -> tuple[int, int]:
        last = self.segments[-1]
        return last.first + len(last.block), self.n_coef + N_STATE * len(self.segments)

    def dense(self) -> NDArray[np.float64]:
        """The Jacobian as a dense array, shape :attr:`shape`."""
        jac = np.zeros(self.shape)
        p = self.n_coef
        for j, seg in enumerate(self.segments):
            rows = slice(seg.first, seg.first + len(seg.block))
            own = p + N_STATE * j
            jac[rows, :p] = seg.block[:, :p]
            jac[rows, own : own + N_STATE] = seg.block[:, p:]
            if seg.link is not None:
                jac[rows.stop - N_STATE : rows.stop, own + N_STATE : own + 2 * N_STATE] = seg.link
        return jac

    def compressed(self) -> NDArray[np.float64]:
        """A matrix ``R`` with ``R^T R = J^T J`` (so the same singular values and right
        singular vectors as the Jacobian ``J``), of at most p + 12 rows per segment: each
        segment's block reduced by a QR factorisation; shape (k, :attr:`shape` [1])."""
        p, n = self.n_coef, len(self.segments)
        parts = []
        for j, seg in enumerate(self.segments):
            block = np.zeros((len(seg.block), p + 2 * N_STATE))
            block[:, : p + N_STATE] = seg.block
            if seg.link is not None:
                block[-N_STATE:, p + N_STATE :] = seg.link
            r = np.linalg.qr(block, mode="r")
            rows = np.zeros((len(r), p + N_STATE * (n + 1)))  # a spare next state: the last's
            rows[:, np.r_[0:p, p + N_STATE * j : p + N_STATE * (j + 2)]] = r
            parts.append(rows[:, : p + N_STATE * n])
        return np.vstack(parts)

    def normal(
        self, f: NDArray[np.float64], scale: NDArray[np.float64]
    ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        """The normal equations of the columns scaled by ``scale`` (p + 6 n,).

        Returns ``(n_cc (p, p), n_cs (p, 6 n), n_ss (12, 6 n) upper banded storage of the
        block-tridiagonal states block, g = J^T f (p + 6 n,))``.
        """
        p, n = self.n_coef, len(self.segments)
        n_cc = np.zeros((p, p))
        n_cs = np.zeros((p, N_STATE * n))
        bands = np.zeros((2 * N_STATE, N_STATE * n))
        g = np.zeros(p + N_STATE * n)
        for j, seg in enumerate(self.segments):
            own = slice(N_STATE * j, N_STATE * (j + 1))
            a = seg.block * np.concatenate([scale[:p], scale[p:][own]])
            rows_f = f[seg.first : seg.first + len(a)]
            c, s = a[:, :p], a[:, p:]
            n_cc += c.T @ c
            n_cs[:, own] += c.T @ s
            _add_band(bands, j, j, s.T @ s)
            g[:p] += c.T @ rows_f
            g[p:][own] += s.T @ rows_f
            if seg.link is not None:
                nxt = slice(own.stop, own.stop + N_STATE)
                link = seg.link * scale[p:][nxt]
                tail, tail_f = a[-N_STATE:], rows_f[-N_STATE:]
                n_cs[:, nxt] += tail[:, :p].T @ link
                _add_band(bands, j, j + 1, tail[:, p:].T @ link)
                _add_band(bands, j + 1, j + 1, link.T @ link)
                g[p:][nxt] += link.T @ tail_f
        return n_cc, n_cs, bands, g


def _add_band(bands: NDArray[np.float64], i: int, k: int, block: NDArray[np.float64]) -> None:
    """Add the 6 x 6 ``block`` at block row ``i``, column ``k >= i`` of a symmetric matrix
    held in LAPACK upper banded storage ``bands`` (u = 11): entry (r, c), c >= r, at
    ``bands[u + r - c, c]``."""
    u = bands.shape[0] - 1
    for a in range(N_STATE):
        for b in range(N_STATE):
            r, c = N_STATE * i + a, N_STATE * k + b
            if c >= r:
                bands[u + r - c, c] += block[a, b]


@dataclass(frozen=True)
class Solution:
    """What :func:`levenberg_marquardt` found: the point ``x``, its residuals ``fun`` and
    Jacobian ``jac``, the cost ``0.5 |fun|^2``, residual evaluations ``nfev``, ``message``,
    and whether the ``deadline`` stopped it (``spent``)."""

    x: NDArray[np.float64]
    fun: NDArray[np.float64]
    jac: BlockJacobian
    cost: float
    nfev: int
    message: str
    spent: bool


def levenberg_marquardt(
    fun: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    jac: Callable[[NDArray[np.float64]], BlockJacobian],
    x0: NDArray[np.float64],
    scale: NDArray[np.float64],
    *,
    max_nfev: int,
    tol: float = 1e-12,
    deadline: float | None = None,
) -> Solution:
    """Minimise ``0.5 |fun(x)|^2`` from ``x0`` with the block-sparse Jacobian ``jac(x)``.

    ``scale`` (same shape as ``x``) gives the typical size of each unknown: the trust region
    bounds ``|step / scale|``, starting at ``|x0 / scale|``.  ``fun`` may return non-finite
    residuals at a trial point (rejected, the region shrunk).  ``jac`` is evaluated at each
    accepted point; the solution's is the last evaluated (at the solution or the accepted
    point before it, as scipy's).  Stops after ``max_nfev`` residual evaluations, when the
    cost changes by less than ``tol`` relatively (with the step's reduction as predicted),
    the scaled step is below ``tol`` relatively, or the scaled gradient below ``tol``; past
    ``deadline`` (:func:`time.monotonic`) it returns the last accepted point.
    """
    x = np.array(x0, float)
    f = fun(x)
    nfev, cost = 1, 0.5 * float(f @ f)
    radius = float(np.linalg.norm(x / scale)) or 1.0
    while True:
        jx = jac(x)
        system = jx.normal(f, scale)
        g = system[3]
        if np.max(np.abs(g), initial=0.0) < tol:
            return Solution(x, f, jx, cost, nfev, "the gradient is below tolerance", False)
        while True:  # steps from x, the trust region shrinking, until one lowers the cost
            if nfev >= max_nfev:
                message = "the maximum number of function evaluations is exceeded"
                return Solution(x, f, jx, cost, nfev, message, False)
            if deadline is not None and time.monotonic() > deadline:
                return Solution(x, f, jx, cost, nfev, "stopped at the best point so far", True)
            step, damping = _trust_step(system, radius)
            length = float(np.linalg.norm(step))
            trial_f = fun(x + step * scale)
            nfev += 1
            trial_cost = 0.5 * float(trial_f @ trial_f)
            predicted = 0.5 * (damping * length**2 - float(g @ step))
            ratio = (cost - trial_cost) / predicted if np.isfinite(trial_cost) else -np.inf
            radius = _new_radius(radius, ratio, length)
            small_step = length < tol * (tol + np.linalg.norm(x / scale))
            small_change = 0 < cost - trial_cost < tol * cost and ratio > 0.25
            if ratio > 0:
                x, f, cost = x + step * scale, trial_f, trial_cost
            if small_step or small_change:
                message = f"the {'step' if small_step else 'cost change'} is below tolerance"
                return Solution(x, f, jx, cost, nfev, message, False)
            if ratio > 0:
                break


def _new_radius(radius: float, ratio: float, length: float) -> float:
    """The trust radius after a step of scaled ``length`` whose actual over predicted cost
    reduction was ``ratio`` (shrunk below 0.25, doubled above 0.75 at the boundary)."""
    if ratio < 0.25:
        return 0.25 * length
    if ratio > 0.75 and length > 0.95 * radius:
        return 2.0 * radius
    return radius


def _trust_step(
    system: tuple[NDArray, NDArray, NDArray, NDArray], radius: float
) -> tuple[NDArray[np.float64], float]:
    """The scaled step and its damping: the Gauss-Newton step if it is within ``radius``,
    else the damped step of length ``radius`` within 10 % (damping by bisection on a log
    scale; ``|step| <= |g| / damping`` bounds it)."""
    step = _damped_step(*system, 0.0)
    if step is not None and np.linalg.norm(step) <= radius:
        return step, 0.0
    high = float(np.linalg.norm(system[3])) / radius
    low = high * 1e-14
    while (first := _damped_step(*system, high)) is None:  # only if badly conditioned
        low, high = high, 10.0 * high
        if not np.isfinite(high):
            raise FloatingPointError("no damping makes the normal equations solvable")
    best = first, high
    for _ in range(60):
        damping = np.sqrt(low * high)
        step = _damped_step(*system, damping)
        if step is None:
            low = damping
            continue
        length = float(np.linalg.norm(step))
        if length <= radius:
            best, high = (step, damping), damping
        else:
            low = damping
        if 0.9 * radius <= length <= 1.1 * radius:
            return step, damping
    return best


def _damped_step(
    n_cc: NDArray[np.float64],
    n_cs: NDArray[np.float64],
    bands: NDArray[np.float64],
    g: NDArray[np.float64],
    damping: float,
) -> NDArray[np.float64] | None:
    """The scaled step ``y`` solving ``(N + damping I) y = -g`` by eliminating the states
    (banded Cholesky of the states block, then the p x p Schur complement); None if a
    factorisation fails (the damping is then raised)."""
    p = len(n_cc)
    damped = bands.copy()
    damped[-1] += damping
    try:
        states = cholesky_banded(damped, lower=False, check_finite=False)
        solved = cho_solve_banded((states, False), np.column_stack([n_cs.T, g[p:]]))
        if p == 0:
            return -solved[:, 0]
        reduced = n_cc + damping * np.eye(p) - n_cs @ solved[:, :p]
        rhs = -(g[:p] - n_cs @ solved[:, p])
        coef = cho_solve(cho_factor(reduced, check_finite=False), rhs, check_finite=False)
    except LinAlgError:
        return None
    return np.concatenate([coef, -(solved[:, p] + solved[:, :p] @ coef)])
