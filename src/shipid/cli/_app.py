"""The Typer application and the error handling every command shares.

Output is plain text: console markup is off (a user's ``[...]`` in a path or value is printed
verbatim) and messages are not wrapped mid-sentence when the output is not a terminal.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

import typer
from rich.console import Console

from shipid.errors import InputError

app = typer.Typer(
    name="shipid",
    help="Ship manoeuvring simulation and system identification (Abkowitz model).",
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
