"""The typer application object shared by every CLI command module, and its error handling."""

from __future__ import annotations

import functools
from typing import Any, Callable, TypeVar

import typer
from rich.markup import escape
from rich.console import Console

from anchorplan._errors import InputError

app = typer.Typer(
    name="anchorplan",
    help="Design anchor-based (UWB) indoor localization systems by simulation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
error_console = Console(stderr=True, soft_wrap=True)

F = TypeVar("F", bound=Callable[..., Any])

EXIT_BAD_INPUT = 2


def reports_input_errors(function: F) -> F:
    """Turn an :class:`InputError` into one red line on stderr and exit code 2, no traceback."""

    @functools.wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return function(*args, **kwargs)
        except InputError as exc:
            error_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False, markup=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None

    return wrapper  # type: ignore[return-value]
