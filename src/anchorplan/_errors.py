"""Errors raised for bad user input: each names the field, the value and the reason."""

from __future__ import annotations

import reprlib
from typing import Any

#: Longest shown value, field and reason [characters]: a refused 250 MB value must not become a
#: 250 MB error line.
SHOWN_LENGTH = 100
REASON_LENGTH = 400

_SHORT = reprlib.Repr()
_SHORT.maxstring = _SHORT.maxother = _SHORT.maxlong = SHOWN_LENGTH
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = _SHORT.maxset = 8
_SHORT.maxlevel = 3


def shorten(text: str, limit: int = SHOWN_LENGTH) -> str:
    """``text`` cut to ``limit`` characters, an ellipsis marking the cut."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


def shown_value(value: Any) -> str:
    """A bounded ``repr`` of ``value``: never longer than :data:`SHOWN_LENGTH`, never slow.

    ``reprlib`` stops at a few items per level, so even a huge or deeply nested value costs
    little to show.
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        return f"<integer of about {int(value.bit_length() * 0.30103)} digits>"
    if isinstance(value, str):
        text = repr(value[: SHOWN_LENGTH + 1])
    else:
        text = _SHORT.repr(value)
    return shorten(text)


class InputError(ValueError):
    """Bad input: a scenario, device, experiment or measurement file that cannot be used.

    Attributes
    ----------
    field : str
        Dotted path of the offending field (``"target.coverage"``), or a file/row/column.
    value : Any
        The offending value as given (``None`` where not applicable).
    reason : str
        Why it is refused, in words a user can act on.
    source : str
        File the input came from, if any.
    """

    def __init__(self, field: str, value: Any, reason: str, source: str = "") -> None:
        self.field = field
        self.value = value
        self.reason = reason
        self.source = source
        super().__init__(self.message)

    @property
    def message(self) -> str:
        """One line: ``source: field = value: reason``, each part bounded in length."""
        where = f"{shorten(str(self.source), 2 * SHOWN_LENGTH)}: " if self.source else ""
        shown = "" if self.value is None else f" = {shown_value(self.value)}"
        reason = shorten(" ".join(str(self.reason).split()), REASON_LENGTH)
        return f"{where}{shorten(str(self.field))}{shown}: {reason}"


class UnknownNameError(InputError):
    """A registry name that does not exist; the message lists the valid ones."""

    def __init__(self, kind: str, name: str, valid: list[str], field: str | None = None) -> None:
        super().__init__(
            field or kind,
            name,
            f"unknown {kind}; valid names are: {', '.join(sorted(valid))}",
        )
        self.valid = sorted(valid)


class RunError(RuntimeError):
    """A run that could not finish for a reason outside its input: a worker process killed
    (out of memory, say), a disk that filled up.

    The message is one line that says what happened, what was kept and what to do next; the
    command line prints it without a traceback and exits with code 1.
    """

    def __init__(self, message: str) -> None:
        self.message = " ".join(str(message).split())
        super().__init__(self.message)
