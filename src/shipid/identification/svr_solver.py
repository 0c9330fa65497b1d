"""An exact solver for the linear ε-SVR problem of the paper's eq. (20), built for few unknowns.

The problem, for samples ``a_i`` (rows of ``A``, shape (n, p)) and targets ``y_i``::

    minimise  F(z) = 1/2 z' Q z + sum_i max(0, |y_i - a_i z| - eps)

with ``Q`` diagonal and non-negative (a zero entry leaves that unknown unregularised: the
intercept).  With slacks ``xi, xi* >= 0`` it is the convex quadratic program (QP)::

    minimise  1/2 z' Q z + 1'xi + 1'xi*
    subject to  xi >= y - A z - eps,   xi* >= A z - y - eps,   xi >= 0,   xi* >= 0,

whose dual is the box-constrained QP of the paper's eq. (22) in ``beta = alpha* - alpha``::

    maximise  D(beta) = y'beta - eps ||beta||_1 - 1/2 (A'beta)' Q^-1 (A'beta),   |beta_i| <= 1,

with ``(A'beta)_j = 0`` for every unregularised unknown ``j``; at the optimum ``Q z = A'beta``.

Why a solver of its own
-----------------------
The QP has ``p + 2n`` variables and ``4n`` inequalities, but only ``p`` (at most 16) of them are
coupled: every other variable belongs to one sample.  General solvers do not see that.  On the
paper's 2400-sample problem (columns and target scaled, 2-core machine) HiGHS's dual simplex
takes 94-145 ms per equation on the LP limit alone (eps = 0, no ``Q``); Clarabel's interior point
method takes 190-260 ms per equation on this QP and 100-130 ms on its dual (3-7 ms per
iteration of its general sparse factorisation); HiGHS's QP solver did not finish the dual within
ten minutes.  :func:`solve_svr` is a Mehrotra predictor-corrector primal-dual interior point
method for exactly this QP, in which each Newton step eliminates the per-sample variables in
closed form and leaves one ``p x p`` symmetric positive definite system ``(Q + A' D A) dz = g``
(solved through a QR factor, not the normal matrix): an iteration costs about as much as one
weighted least-squares solve, about 1.5 ms here, and the paper's setting (C = 1e8, eps = 0)
takes 34-38 iterations, 0.16 s for the three equations together.  HiGHS, a well-kept
solver, remains in use where it is the right tool: the ``lad`` method and the reference the
tests check this solver against.

Why the answer can be trusted
-----------------------------
It is not trusted, it is checked: every iterate has an exactly box-feasible dual point ``beta``,
and the solver stops only when the duality gap ``F(z) - D(beta)``, evaluated from ``z`` and
``beta`` alone (not from the solver's internal variables), is below ``tol`` relative to ``F``.
Weak duality makes this a bound on the distance to the optimum that does not depend on the
algorithm being right.  The tests compare the result with HiGHS (LP limit) and libsvm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_triangular
from threadpoolctl import threadpool_limits

_STEP_FRACTION = 0.99  # fraction of the distance to the boundary taken by each step


@dataclass(frozen=True)
class SVRSolution:
    """The outcome of :func:`solve_svr`.

    Attributes
    ----------
    z : ndarray, shape (p,)
        The minimiser (to the certified gap).
    beta : ndarray, shape (n,)
        A dual point with ``|beta_i| <= 1`` satisfying the dual's equality rows.
    primal, dual : float
        ``F(z)`` and ``D(beta)``; ``dual <= optimum <= primal``.
    iterations : int
    converged : bool
        Whether the certified gap met the tolerance of :func:`solve_svr`.
    """

    z: NDArray[np.float64]
    beta: NDArray[np.float64]
    primal: float
    dual: float
    iterations: int
    converged: bool

    @property
    def gap(self) -> float:
        """Certified bound on ``F(z) - min F``."""
        return self.primal - self.dual


def primal_objective(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: float,
    z: NDArray[np.float64],
) -> float:
    """``F(z) = 1/2 sum_j q_j z_j^2 + sum_i max(0, |y_i - a_i z| - eps)``."""
    return float(0.5 * z @ (q * z) + np.maximum(np.abs(y - A @ z) - eps, 0.0).sum())


def dual_objective(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: float,
    beta: NDArray[np.float64],
) -> float:
    """``D(beta)`` for a dual-feasible ``beta`` (see :func:`feasible_dual`)."""
    u = A.T @ beta
    regularised = q > 0
    return float(
        y @ beta
        - eps * np.abs(beta).sum()
        - 0.5 * u[regularised] @ (u[regularised] / q[regularised])
    )


def feasible_dual(
    A: NDArray[np.float64], q: NDArray[np.float64], beta: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Make ``beta`` dual feasible: remove its component violating ``(A'beta)_j = 0`` for the
    unregularised unknowns (``q_j = 0``) by least squares, then scale it into ``|beta_i| <= 1``."""
    free = q == 0
    if np.any(free):
        Af = A[:, free]
        beta = beta - Af @ np.linalg.lstsq(Af, beta, rcond=None)[0]
    return beta / max(1.0, float(np.abs(beta).max(initial=0.0)))


@dataclass(frozen=True)
class _Iterate:
    """Interior point: ``z``; slacks ``xi, xs`` (xi*) and constraint slacks ``s1, s2``; the
    multipliers ``l1, l2`` of the two tube constraints and ``m1, m2`` of ``xi, xs >= 0``
    (dual feasibility asks ``l + m = 1``; tracking ``m`` keeps ``1 - l`` exact near 1)."""

    z: NDArray[np.float64]
    xi: NDArray[np.float64]
    xs: NDArray[np.float64]
    s1: NDArray[np.float64]
    s2: NDArray[np.float64]
    l1: NDArray[np.float64]
    l2: NDArray[np.float64]
    m1: NDArray[np.float64]
    m2: NDArray[np.float64]

    def pairs(self) -> tuple[NDArray[np.float64], ...]:
        """The four complementary products (l1 s1, m1 xi, l2 s2, m2 xs)."""
        return self.l1 * self.s1, self.m1 * self.xi, self.l2 * self.s2, self.m2 * self.xs

    def gap(self) -> float:
        """Mean complementary product."""
        return float(sum(p.sum() for p in self.pairs()) / (4 * len(self.l1)))

    def positive(self) -> tuple[NDArray[np.float64], ...]:
        """Every variable that must stay positive."""
        return self.xi, self.xs, self.s1, self.s2, self.l1, self.l2, self.m1, self.m2

    def moved(self, step: _Iterate, alpha: float) -> _Iterate:
        return _Iterate(*(getattr(self, f) + alpha * getattr(step, f) for f in _FIELDS))


_FIELDS = ("z", "xi", "xs", "s1", "s2", "l1", "l2", "m1", "m2")


def _start(A: NDArray[np.float64], y: NDArray[np.float64], eps: float) -> _Iterate:
    """Least-squares ``z`` with slacks shifted by the residual scale into the interior."""
    z = np.asarray(np.linalg.lstsq(A, y, rcond=None)[0], dtype=np.float64)
    r = y - A @ z
    shift = max(float(np.sqrt(np.mean(r * r))), float(np.sqrt(np.mean(y * y))), 1e-300)
    xi = np.maximum(r - eps, 0.0) + shift
    xs = np.maximum(-r - eps, 0.0) + shift
    half = np.full_like(y, 0.5)
    return _Iterate(
        z, xi, xs, xi - (r - eps), xs - (-r - eps), half, half.copy(), half.copy(), half.copy()
    )


def _max_step(x: _Iterate, d: _Iterate) -> float:
    """Largest alpha in (0, 1] keeping every slack and multiplier positive."""
    ratios = [1.0]
    for value, change in zip(x.positive(), d.positive(), strict=True):
        falling = change < 0
        if np.any(falling):
            ratios.append(float(np.min(-value[falling] / change[falling])))
    return min(ratios)


class _NormalFactor:
    """Solves ``(A' W A + Q) x = b`` through the QR factor of ``[W^1/2 A; Q^1/2]``.

    Near the optimum the weights ``W`` span many decades; working with the triangular factor
    ``R`` (``R'R = A'WA + Q``) instead of forming the normal matrix squares no condition number.
    """

    def __init__(
        self, A: NDArray[np.float64], weight: NDArray[np.float64], q: NDArray[np.float64]
    ) -> None:
        stacked = np.vstack([A * np.sqrt(weight)[:, None], np.diag(np.sqrt(q))])
        self.r = cast(NDArray[np.float64], np.linalg.qr(stacked, mode="r"))
        tiny = np.abs(np.diag(self.r)) <= 1e-300
        self.r[tiny, tiny] = 1e-300

    def solve(self, rhs: NDArray[np.float64]) -> NDArray[np.float64]:
        return solve_triangular(self.r, solve_triangular(self.r, rhs, trans="T"))


class _Newton:
    """The Newton system at one iterate, with the per-sample variables eliminated.

    Linearised, the complementarity rows give ``ds1 = (c1 - s1 dl1) / l1`` and
    ``dxi = (c3 - xi dm1) / m1`` with ``dm1 = rm1 - dl1``; the tube rows then give
    ``dl1 = e1 - A dz / h1``, ``dl2 = e2 + A dz / h2`` and the stationarity row
    ``(Q + A' D A) dz = A'(e1 - e2) - rd`` with ``D = 1/h1 + 1/h2``.
    """

    def __init__(self, A, y, q, eps, x: _Iterate) -> None:
        self.A, self.x = A, x
        self.h1 = x.s1 / x.l1 + x.xi / x.m1
        self.h2 = x.s2 / x.l2 + x.xs / x.m2
        weight = 1 / self.h1 + 1 / self.h2
        self.factor = _NormalFactor(A, weight, q)
        Az = A @ x.z
        self.rd = q * x.z - A.T @ (x.l1 - x.l2)
        self.rp1 = x.s1 - x.xi - (Az - y + eps)
        self.rp2 = x.s2 - x.xs - (y - Az + eps)
        self.rm1 = 1 - x.l1 - x.m1
        self.rm2 = 1 - x.l2 - x.m2

    def direction(self, targets: tuple[NDArray[np.float64], ...]) -> _Iterate:
        """Step making each complementary product equal its ``targets`` entry (linearised)."""
        x, A = self.x, self.A
        c1, c3, c2, c4 = (t - p for t, p in zip(targets, x.pairs(), strict=True))
        e1 = (self.rp1 + c1 / x.l1 - (c3 - x.xi * self.rm1) / x.m1) / self.h1
        e2 = (self.rp2 + c2 / x.l2 - (c4 - x.xs * self.rm2) / x.m2) / self.h2
        dz = self.factor.solve(A.T @ (e1 - e2) - self.rd)
        Adz = A @ dz
        dl1 = e1 - Adz / self.h1
        dl2 = e2 + Adz / self.h2
        dm1 = self.rm1 - dl1
        dm2 = self.rm2 - dl2
        return _Iterate(
            dz,
            (c3 - x.xi * dm1) / x.m1,
            (c4 - x.xs * dm2) / x.m2,
            (c1 - x.s1 * dl1) / x.l1,
            (c2 - x.s2 * dl2) / x.l2,
            dl1,
            dl2,
            dm1,
            dm2,
        )


def solve_svr(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: float = 0.0,
    tol: float = 1e-9,
    max_iter: int = 100,
) -> SVRSolution:
    """Minimise ``F(z) = 1/2 sum_j q_j z_j^2 + sum_i max(0, |y_i - a_i z| - eps)``.

    Parameters
    ----------
    A : ndarray, shape (n, p)
        Samples (best scaled to comparable column sizes).
    y : ndarray, shape (n,)
        Targets.
    q : ndarray, shape (p,)
        Non-negative regularisation weights; ``q_j = 0`` leaves ``z_j`` free (an intercept).
        The free columns must have full column rank.
    eps : float
        Tube half-width, >= 0, in the units of ``y``.
    tol : float
        Certified relative accuracy: stop when ``F(z) - D(beta) <= tol * max(F(z), 1e-6 S)``
        with ``S = sum |y_i|`` (the floor matters only when the optimum is near 0).
    max_iter : int

    Returns
    -------
    SVRSolution
        The iterate with the smallest certified gap; ``converged`` says whether it met ``tol``.
        The iterations also stop once the complementarity has fallen by 1e-14 from the start,
        where rounding rather than progress dominates.
    """
    # one BLAS thread: the thin QR factors of every iteration ran 2x slower with the default
    # threads on a busy 2-core machine (shipid identify: 18 s against 36 s), and gain nothing
    with threadpool_limits(limits=1, user_api="blas"):
        return _iterate(A, y, q, eps, tol, max_iter)


def _iterate(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: float,
    tol: float,
    max_iter: int,
) -> SVRSolution:
    """The Mehrotra iterations of :func:`solve_svr`."""
    x = _start(A, y, eps)
    floor = 1e-14 * x.gap()
    scale = 1e-6 * float(np.abs(y).sum())
    best: SVRSolution | None = None
    for iteration in range(1, max_iter + 1):
        x = _mehrotra_step(A, y, q, eps, x)
        beta = feasible_dual(A, q, x.l1 - x.l2)
        primal = primal_objective(A, y, q, eps, x.z)
        dual = dual_objective(A, y, q, eps, beta)
        converged = primal - dual <= tol * max(primal, scale)
        if best is None or primal - dual < best.gap:
            best = SVRSolution(x.z, beta, primal, dual, iteration, converged)
        if converged or x.gap() < floor:
            break
    assert best is not None
    return best


def _mehrotra_step(A, y, q, eps, x: _Iterate) -> _Iterate:
    """One predictor-corrector step: an affine-scaling predictor sets the centring target
    ``(mu_aff / mu)^3 mu`` and its second-order terms correct the step."""
    newton = _Newton(A, y, q, eps, x)
    zero = np.zeros(len(y))
    affine = newton.direction((zero, zero, zero, zero))
    mu = x.gap()
    target = (x.moved(affine, _max_step(x, affine)).gap() / mu) ** 3 * mu
    corrections = (
        affine.l1 * affine.s1,
        affine.m1 * affine.xi,
        affine.l2 * affine.s2,
        affine.m2 * affine.xs,
    )
    step = newton.direction(tuple(target - c for c in corrections))
    return x.moved(step, min(1.0, _STEP_FRACTION * _max_step(x, step)))
