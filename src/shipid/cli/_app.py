"""The Typer application and the error handling every command shares.

Output is plain text: console markup is off (a user's ``[...]`` in a path or value is printed
verbatim) and messages are not wrapped mid-sentence when the output is not a terminal.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from typing import Any, ParamSpec, TypeVar

import typer
from rich.console import Console
from rich.progress import Progress
from typer.core import TyperGroup, TyperOption

from shipid.errors import InputError


class Group(TyperGroup):
    """A command group whose ``--help`` flag is ``False`` when not given (Typer leaves it
    ``None``, and coerces ``None`` through pydantic, whose import cost every subcommand's
    ``--help`` 0.2-0.4 s: the group parses its own options before the subcommand's)."""

    def get_help_option(self, ctx: Any) -> TyperOption | None:
        option = super().get_help_option(ctx)
        if option is not None:
            option.default = False
        return option


app = typer.Typer(
    name="shipid",
    help="Ship manoeuvring simulation and system identification (Abkowitz model).",
    cls=Group,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode=None,
)
console = Console(markup=False, highlight=False, soft_wrap=True)
error_console = Console(stderr=True, markup=False, highlight=False, soft_wrap=True)

P = ParamSpec("P")
R = TypeVar("R")


def warn(message: str) -> None:
    """Print ``warning: message`` on stderr (for a flag that is ignored or a doubtful input)."""
    error_console.print(f"warning: {message}")


@contextmanager
def progress(description: str) -> Iterator[Callable[[int, int], None]]:
    """A callback ``report(done, total)`` shown on stderr while the block runs.

    A transient bar on a terminal; otherwise a line ``description: done/total`` at each tenth
    of the work, so that logs show it too.
    """
    if error_console.is_terminal:
        with Progress(console=error_console, transient=True) as bar:
            task = bar.add_task(description, total=None)
            yield lambda done, total: bar.update(task, completed=done, total=total)
        return
    shown = [-1]

    def report(done: int, total: int) -> None:
        tenth = 10 * done // max(total, 1)
        if tenth > shown[0]:
            shown[0] = tenth
            error_console.print(f"{description}: {done}/{total}")

    yield report


@contextmanager
def stage_progress() -> Iterator[Callable[[str, int, int], None]]:
    """A callback ``report(stage, done, total)``: a :func:`progress` display per stage, the
    previous one closed when a new stage begins."""
    shown: list[str] = []
    with ExitStack() as stack:
        reports: list[Callable[[int, int], None]] = []

        def report(stage: str, done: int, total: int) -> None:
            if shown[-1:] != [stage]:
                stack.close()
                shown.append(stage)
                reports.append(stack.enter_context(progress(stage)))
            reports[-1](done, total)

        yield report


@contextmanager
def shown_warnings() -> Iterator[None]:
    """Python warnings raised in the block shown as they happen, as :func:`warn` lines."""
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda message, *args, **kwargs: warn(str(message))
        yield


@contextmanager
def stages(first: str) -> Iterator[Callable[[str], None]]:
    """A callback ``stage(message)`` shown on stderr: a spinner on a terminal, else one line
    per stage."""
    if error_console.is_terminal:
        with error_console.status(first) as status:
            yield lambda message: status.update(message)
        return
    error_console.print(first)
    yield lambda message: error_console.print(message)


def reports_input_errors(command: Callable[P, R]) -> Callable[P, R]:
    """Turn bad user input into ``error: ...`` on stderr and exit code 2, without a traceback.

    Bad input is an :class:`InputError`, any other ``ValueError`` raised on the user's values,
    or an ``OSError`` on the user's files (a folder not writable, a disk full).
    """

    @functools.wraps(command)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except (InputError, ValueError) as err:
            error_console.print(f"error: {err}", style="bold red")
        except OSError as err:
            where = f"{err.filename}: " if err.filename else ""
            error_console.print(f"error: {where}{err.strerror or err}", style="bold red")
        raise typer.Exit(code=2)

    return wrapper
