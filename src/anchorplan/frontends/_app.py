"""The typer application object shared by every CLI command module, and its error handling."""

from __future__ import annotations

import functools
from typing import Any, Callable, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from anchorplan._errors import InputError, RunError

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

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what shells report for Ctrl-C

#: Whether this process already said it was interrupted (typer turns a Ctrl-C that falls
#: between its own steps into exit code 130 without a word; the entry point then says it).
interruption_reported = False


def report_interruption(message: str = "[yellow]interrupted[/]") -> typer.Exit:
    """Print the one line about a Ctrl-C (markup: escape user text in it) and return the exit."""
    global interruption_reported
    interruption_reported = True
    error_console.print(message, highlight=False)
    return typer.Exit(EXIT_INTERRUPTED)


def reports_input_errors(function: F) -> F:
    """Turn an :class:`InputError` into one red line on stderr and exit code 2, a run that
    could not finish (:class:`RunError`: a killed worker; an ``OSError``: a full disk, a file
    that vanished) into one line and exit code 1, and Ctrl-C (while the command reads and
    checks its input, say) into one line and exit code 130; never a traceback. The message
    is user text (a field's value, a path): escaped, never markup."""

    @functools.wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return function(*args, **kwargs)
        except InputError as exc:
            error_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False, markup=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except RunError as exc:
            error_console.print(f"[bold red]error:[/] {escape(exc.message)}", highlight=False, markup=True)
            raise typer.Exit(EXIT_FAILED) from None
        except OSError as exc:
            # outputs are staged and swapped in whole (results.replace_folder), so a failed
            # write leaves the old results, and a checkpoint keeps the finished work
            where = f": {exc.filename}" if exc.filename else ""
            error_console.print(f"[bold red]error:[/] {escape(exc.strerror or str(exc))}{escape(str(where))}; "
                                "nothing half-written was left — free the space or fix the path, then rerun "
                                "the same command", highlight=False, markup=True)
            raise typer.Exit(EXIT_FAILED) from None
        except KeyboardInterrupt:
            raise report_interruption() from None

    return wrapper  # type: ignore[return-value]
