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

Many problems at once
---------------------
:func:`solve_svr_batch` solves a stack of these problems sharing ``A`` and ``y`` (a grid of
``C`` and ``eps`` on one data set), :func:`solve_svr` being its batch of one.  The iterations
run in step on arrays with a leading batch axis, which removes most of the per-iteration
interpreter cost of many small array operations (on the reproduction's grid, 12 problems of
1797 samples and 15 unknowns, the batch took 0.13 s of CPU against 0.3 s one by one); the
least-squares start is computed once;
each problem stops, and leaves the batch, when its own certified gap meets ``tol``.  The
``p x p`` systems stay QR-factored one by one: their weights differ per problem, and forming
the normal matrices, which would batch into one matrix product, squares the condition number
the weights make large near the optimum.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg.lapack import dgeqrf, dpotrs

from shipid.errors import InputError
from shipid.identification.blas import one_blas_thread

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
    eps: ArrayLike,
    z: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``F(z) = 1/2 sum_j q_j z_j^2 + sum_i max(0, |y_i - a_i z| - eps)``.

    ``q`` and ``z`` of shape (p,) or (B, p) and ``eps`` a float or shape (B,) give one value
    per problem: shape () or (B,).
    """
    loss = np.maximum(np.abs(y - z @ A.T) - np.asarray(eps)[..., None], 0.0).sum(axis=-1)
    return np.asarray(0.5 * (q * z * z).sum(axis=-1) + loss)


def dual_objective(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: ArrayLike,
    beta: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``D(beta)`` for a dual-feasible ``beta`` (see :func:`feasible_dual`), shape (n,) or
    (B, n), with ``q`` and ``eps`` as in :func:`primal_objective`: shape () or (B,)."""
    u = beta @ A
    regularised = q > 0
    quadratic = np.where(regularised, u * u / np.where(regularised, q, 1.0), 0.0)
    return np.asarray(
        beta @ y - np.asarray(eps) * np.abs(beta).sum(axis=-1) - 0.5 * quadratic.sum(axis=-1)
    )


def feasible_dual(
    A: NDArray[np.float64], q: NDArray[np.float64], beta: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Make ``beta`` (shape (n,) or (B, n)) dual feasible: remove its component violating
    ``(A'beta)_j = 0`` for the unregularised unknowns (``q_j = 0``, ``q`` shape (p,)) by least
    squares, then scale each row into ``|beta_i| <= 1``."""
    free = q == 0
    if np.any(free):
        Af = A[:, free]
        beta = beta - (Af @ np.linalg.lstsq(Af, beta.T, rcond=None)[0]).T
    return beta / np.maximum(1.0, np.abs(beta).max(axis=-1, keepdims=True, initial=0.0))


@dataclass(frozen=True)
class _Iterate:
    """Interior points of a batch of B problems: ``z`` (B, p); slacks ``xi, xs`` (xi*) and
    constraint slacks ``s1, s2``; the multipliers ``l1, l2`` of the two tube constraints and
    ``m1, m2`` of ``xi, xs >= 0``, each (B, n) (dual feasibility asks ``l + m = 1``; tracking
    ``m`` keeps ``1 - l`` exact near 1)."""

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

    def gap(self) -> NDArray[np.float64]:
        """Mean complementary product of each problem, shape (B,)."""
        total = sum(p.sum(axis=1) for p in self.pairs())
        return np.asarray(total) / (4 * self.l1.shape[1])

    def positive(self) -> tuple[NDArray[np.float64], ...]:
        """Every variable that must stay positive."""
        return self.xi, self.xs, self.s1, self.s2, self.l1, self.l2, self.m1, self.m2

    def moved(self, step: _Iterate, alpha: NDArray[np.float64]) -> _Iterate:
        """``self + alpha step`` with one step length per problem, ``alpha`` shape (B,)."""
        a = alpha[:, None]
        return _Iterate(*(getattr(self, f) + a * getattr(step, f) for f in _FIELDS))

    def take(self, keep: NDArray[np.bool_]) -> _Iterate:
        """The problems where ``keep`` (shape (B,)) is true."""
        return _Iterate(*(getattr(self, f)[keep] for f in _FIELDS))


_FIELDS = ("z", "xi", "xs", "s1", "s2", "l1", "l2", "m1", "m2")


def _start(A: NDArray[np.float64], y: NDArray[np.float64], eps: NDArray[np.float64]) -> _Iterate:
    """Least-squares ``z`` (one solve for the batch) with slacks shifted by the residual scale
    into the interior; ``eps`` shape (B,)."""
    z = np.asarray(np.linalg.lstsq(A, y, rcond=None)[0], dtype=np.float64)
    r = y - A @ z
    shift = max(float(np.sqrt(np.mean(r * r))), float(np.sqrt(np.mean(y * y))), 1e-300)
    tube = eps[:, None]
    xi = np.maximum(r - tube, 0.0) + shift
    xs = np.maximum(-r - tube, 0.0) + shift
    half = np.full_like(xi, 0.5)
    return _Iterate(
        np.tile(z, (len(eps), 1)),
        xi,
        xs,
        xi - (r - tube),
        xs - (-r - tube),
        half,
        half.copy(),
        half.copy(),
        half.copy(),
    )


def _max_step(x: _Iterate, d: _Iterate) -> NDArray[np.float64]:
    """Per problem, the largest alpha in (0, 1] keeping every slack and multiplier positive:
    ``1 / max(1, -min_i d_i / x_i)`` over them all."""
    fall = np.full(len(x.z), -1.0)
    for value, change in zip(x.positive(), d.positive(), strict=True):
        fall = np.minimum(fall, (change / value).min(axis=1))
    return -1.0 / fall


class _NormalFactor:
    """Solves ``(A' W_b A + Q_b) x_b = r_b`` for each problem b through the QR factor of
    ``[W_b^1/2 A; Q_b^1/2]``.

    Near the optimum the weights ``W`` span many decades; working with the triangular factor
    ``R`` (``R'R = A'WA + Q``) instead of forming the normal matrix squares no condition number.
    Each ``R`` comes from LAPACK's ``dgeqrf`` and each solve is its ``dpotrs`` with ``R`` (two
    triangular solves), called per problem: numpy's stacked QR and scipy's batched
    triangular solves cost several times more at these sizes.
    """

    def __init__(self, work: _Workspace, weight: NDArray[np.float64], q: NDArray[np.float64]):
        n, p = work.n, work.p
        stacked = work.matrices[: len(q)]
        np.multiply(work.At, np.sqrt(weight)[:, None, :], out=stacked[:, :, :n])
        stacked[:, :, n:] = 0.0
        stacked[:, work.diagonal, n + work.diagonal] = np.sqrt(q)
        # stacked[b].T is the Fortran-ordered (n + p, p) matrix dgeqrf factors in place
        self.r = np.array([dgeqrf(m.T, overwrite_a=True)[0][:p] for m in stacked])
        diagonal = self.r[:, work.diagonal, work.diagonal]
        self.r[:, work.diagonal, work.diagonal] = np.where(
            np.abs(diagonal) <= 1e-300, 1e-300, diagonal
        )

    def solve(self, rhs: NDArray[np.float64]) -> NDArray[np.float64]:
        """``x`` (B, p) for ``rhs`` (B, p)."""
        return np.array([dpotrs(r, b)[0] for r, b in zip(self.r, rhs, strict=True)])


class _Workspace:
    """What every iteration of one batch reuses: ``A'`` contiguous and the memory of the
    stacked matrices of :class:`_NormalFactor`."""

    def __init__(self, A: NDArray[np.float64], batch: int) -> None:
        self.A = A
        self.n, self.p = A.shape
        self.At = np.ascontiguousarray(A.T)
        self.matrices = np.empty((batch, self.p, self.n + self.p))
        self.diagonal = np.arange(self.p)


class _Newton:
    """The Newton systems at one batch of iterates, with the per-sample variables eliminated.

    Linearised, the complementarity rows give ``ds1 = (c1 - s1 dl1) / l1`` and
    ``dxi = (c3 - xi dm1) / m1`` with ``dm1 = rm1 - dl1``; the tube rows then give
    ``dl1 = e1 - A dz / h1``, ``dl2 = e2 + A dz / h2`` and the stationarity row
    ``(Q + A' D A) dz = A'(e1 - e2) - rd`` with ``D = 1/h1 + 1/h2``.
    """

    def __init__(self, work: _Workspace, y, q, eps, x: _Iterate) -> None:
        self.work, self.x = work, x
        self.pairs = x.pairs()
        self.h1 = x.s1 / x.l1 + x.xi / x.m1
        self.h2 = x.s2 / x.l2 + x.xs / x.m2
        weight = 1 / self.h1 + 1 / self.h2
        self.factor = _NormalFactor(work, weight, q)
        Az = x.z @ work.At
        tube = eps[:, None]
        self.rd = q * x.z - (x.l1 - x.l2) @ work.A
        self.rp1 = x.s1 - x.xi - (Az - y + tube)
        self.rp2 = x.s2 - x.xs - (y - Az + tube)
        self.rm1 = 1 - x.l1 - x.m1
        self.rm2 = 1 - x.l2 - x.m2

    def direction(self, targets: tuple[NDArray[np.float64], ...]) -> _Iterate:
        """Step making each complementary product equal its ``targets`` entry (linearised)."""
        x, A = self.x, self.work.A
        c1, c3, c2, c4 = (t - p for t, p in zip(targets, self.pairs, strict=True))
        e1 = (self.rp1 + c1 / x.l1 - (c3 - x.xi * self.rm1) / x.m1) / self.h1
        e2 = (self.rp2 + c2 / x.l2 - (c4 - x.xs * self.rm2) / x.m2) / self.h2
        dz = self.factor.solve((e1 - e2) @ A - self.rd)
        Adz = dz @ self.work.At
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
    return solve_svr_batch(A, y, np.asarray(q)[None], [eps], tol, max_iter)[0]


def solve_svr_batch(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: Sequence[float] | NDArray[np.float64],
    tol: float = 1e-9,
    max_iter: int = 100,
) -> list[SVRSolution]:
    """:func:`solve_svr` for B problems sharing ``A`` (n, p) and ``y`` (n,), solved together.

    Problem b has the weights ``q[b]`` (``q`` shape (B, p), all rows with their zeros at the
    same unknowns) and the tube half-width ``eps[b]`` (shape (B,)).  Each problem stops when
    its own certified gap meets ``tol`` (or its complementarity floor is reached) and answers
    with its own best certified iterate, as :func:`solve_svr` would alone.

    Returns
    -------
    list of SVRSolution
        One per problem, in order.
    """
    q = np.asarray(q, dtype=np.float64)
    tubes = np.asarray(eps, dtype=np.float64)
    if q.ndim != 2 or tubes.shape != (len(q),) or q.shape[1] != A.shape[1]:
        raise InputError(
            f"solve_svr_batch: q must be (B, {A.shape[1]}) and eps (B,), got {q.shape} "
            f"and {tubes.shape}"
        )
    if np.any((q == 0) != (q[0] == 0)):
        raise InputError("solve_svr_batch: every problem must leave the same unknowns free")
    # one BLAS thread: the thin QR factors of every iteration ran 2x slower with the default
    # threads on a busy 2-core machine (shipid identify: 18 s against 36 s), and gain nothing
    with one_blas_thread():
        return _iterate(A, y, q, tubes, tol, max_iter)


@dataclass
class _Best:
    """Per problem of a batch, its iterate with the smallest certified gap so far."""

    z: NDArray[np.float64]
    beta: NDArray[np.float64]
    primal: NDArray[np.float64]
    dual: NDArray[np.float64]
    iterations: NDArray[np.int64]
    converged: NDArray[np.bool_]

    @classmethod
    def empty(cls, batch: int, n: int, p: int) -> _Best:
        nan = np.full(batch, np.nan)
        zero = np.zeros(batch, dtype=np.int64)
        return cls(np.zeros((batch, p)), np.zeros((batch, n)), nan, nan.copy(), zero, zero > 0)

    def update(self, running, iteration, z, beta, primal, dual, converged) -> None:
        """Keep the iterate of each running problem (indices ``running``) whose gap is smaller
        than its best so far (any iterate at the first)."""
        better = (self.iterations[running] == 0) | (
            primal - dual < self.primal[running] - self.dual[running]
        )
        to = running[better]
        self.z[to], self.beta[to] = z[better], beta[better]
        self.primal[to], self.dual[to] = primal[better], dual[better]
        self.iterations[to], self.converged[to] = iteration, converged[better]

    def solutions(self) -> list[SVRSolution]:
        return [
            SVRSolution(
                self.z[b],
                self.beta[b],
                float(self.primal[b]),
                float(self.dual[b]),
                int(self.iterations[b]),
                bool(self.converged[b]),
            )
            for b in range(len(self.z))
        ]


def _iterate(
    A: NDArray[np.float64],
    y: NDArray[np.float64],
    q: NDArray[np.float64],
    eps: NDArray[np.float64],
    tol: float,
    max_iter: int,
) -> list[SVRSolution]:
    """The Mehrotra iterations of :func:`solve_svr_batch`; ``running`` indexes the problems
    still iterating, the rows of ``x``."""
    x = _start(A, y, eps)
    work = _Workspace(A, len(q))
    floor = 1e-14 * x.gap()
    scale = 1e-6 * float(np.abs(y).sum())
    best = _Best.empty(len(q), *A.shape)
    running = np.arange(len(q))
    for iteration in range(1, max_iter + 1):
        x = _mehrotra_step(work, y, q[running], eps[running], x)
        beta = feasible_dual(A, q[0], x.l1 - x.l2)
        primal = primal_objective(A, y, q[running], eps[running], x.z)
        dual = dual_objective(A, y, q[running], eps[running], beta)
        converged = primal - dual <= tol * np.maximum(primal, scale)
        best.update(running, iteration, x.z, beta, primal, dual, converged)
        going = ~(converged | (x.gap() < floor[running]))
        if not going.any():
            break
        x, running = x.take(going), running[going]
    return best.solutions()


def _mehrotra_step(work: _Workspace, y, q, eps, x: _Iterate) -> _Iterate:
    """One predictor-corrector step of each problem: an affine-scaling predictor sets the
    centring target ``(mu_aff / mu)^3 mu`` and its second-order terms correct the step."""
    newton = _Newton(work, y, q, eps, x)
    zero = np.zeros_like(x.l1)
    affine = newton.direction((zero, zero, zero, zero))
    mu = x.gap()
    target = ((x.moved(affine, _max_step(x, affine)).gap() / mu) ** 3 * mu)[:, None]
    corrections = (
        affine.l1 * affine.s1,
        affine.m1 * affine.xi,
        affine.l2 * affine.s2,
        affine.m2 * affine.xs,
    )
    step = newton.direction(tuple(target - c for c in corrections))
    return x.moved(step, np.minimum(1.0, _STEP_FRACTION * _max_step(x, step)))
