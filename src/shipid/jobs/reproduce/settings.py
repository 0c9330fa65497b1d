"""What the reproduction runs: the paper's setting and a quick one."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shipid.errors import InputError
from shipid.executor import Executor
from shipid.manoeuvres import Manoeuvre, Turning, ZigZag, paper_training_set

FIGURE_FORMATS = ("png", "svg", "pdf")
"""Figure file formats the job can write (matplotlib's savefig)."""


IMPROVED_METHOD = "svr:kalman+refine"
"""The *improved* pipeline, as a :meth:`~shipid.identification.Pipeline.from_spec` spec: in
the 20-seed noise study of the README the best method that assumes nothing about the ship
(``svr:spline+refine`` is as good, within the spread over seeds, and ten times slower; the
structured remedy does better only through ties that hold exactly for the simulated Mariner)."""


def generalisation_manoeuvres() -> list[Manoeuvre]:
    """Manoeuvres outside the training set: the other turning side, a 25 deg turn, 20/10, 30/30."""
    rad = math.radians
    return [
        Turning(rad(35), side="port"),
        Turning(rad(25), side="starboard"),
        ZigZag(rad(20), rad(10)),
        ZigZag(rad(30), rad(30)),
    ]


@dataclass(frozen=True)
class Settings:
    """What the job runs; :data:`PAPER` is the paper's setting, :data:`QUICK` a short test run.

    Attributes
    ----------
    training_duration, rate : float
        Length of each training trial (s) and sampling rate (Hz).
    turn_duration, zigzag_duration : float
        Length of the generalisation simulations, s.
    grid_C, grid_epsilon : tuple of float
        The hyperparameter grid of the *grid* pipeline (default the paper's: C in 1e3..1e8,
        eps in {0, 1e-10}).
    study_levels : tuple of float
        Relative noise levels of the small noise study.
    study_seeds : int
        Seeds per level (0: no noise study).
    study_methods : tuple of str
        Its method specs (:meth:`~shipid.identification.Pipeline.from_spec`).
    training : tuple of Manoeuvre
        The training manoeuvres (default :func:`~shipid.manoeuvres.paper_training_set`).
    unseen : tuple of Manoeuvre
        Manoeuvres predicted but never trained on; turns run ``turn_duration``, the others
        ``zigzag_duration``.
    figure_formats : tuple of str
        File formats of every figure (``"png"``, ``"svg"``, ``"pdf"``); the first is the one
        the report shows.
    n_jobs : int
        Local worker processes of the noise study and of the figures (1: this process only).
    """

    training_duration: float = 300.0
    rate: float = 2.0
    turn_duration: float = 800.0
    zigzag_duration: float = 500.0
    grid_C: tuple[float, ...] = (1e3, 1e4, 1e5, 1e6, 1e7, 1e8)
    grid_epsilon: tuple[float, ...] = (0.0, 1e-10)
    study_levels: tuple[float, ...] = (0.01,)
    study_seeds: int = 2
    study_methods: tuple[str, ...] = ("svr:euler", "svr:kalman", IMPROVED_METHOD)
    training: tuple[Manoeuvre, ...] = field(default_factory=lambda: tuple(paper_training_set()))
    unseen: tuple[Manoeuvre, ...] = field(
        default_factory=lambda: tuple(generalisation_manoeuvres())
    )
    figure_formats: tuple[str, ...] = ("png",)
    n_jobs: int = 2

    def __post_init__(self) -> None:
        Executor(n_jobs=self.n_jobs)  # validates n_jobs
        unknown = sorted(set(self.figure_formats) - set(FIGURE_FORMATS))
        if not self.figure_formats or unknown:
            raise InputError(
                f"figure formats {list(self.figure_formats)}: use one or more of {FIGURE_FORMATS}"
            )


PAPER = Settings()
QUICK = Settings(
    training_duration=120.0,
    turn_duration=400.0,
    zigzag_duration=300.0,
    grid_C=(1e4, 1e8),
    grid_epsilon=(0.0, 1e-10),
    study_seeds=1,
    study_methods=("svr:euler", IMPROVED_METHOD),
)
