"""What a study over a collection keeps of the items it could not process.

A study over many models (the benchmark's 380, the poses of a family, the test meshes of the
correctness study) must not lose the work of hours to one broken file: each item runs inside
`attempt`, which turns an exception into a `Failure` (the item, its file and the error) and lets
the study go on with the rest. The study's result carries its failures, its table and summary
name them, and a command line exits non-zero when there are any.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

__all__ = ["Failure", "attempt", "format_failures"]

T = TypeVar("T")


@dataclass(frozen=True)
class Failure:
    """One item of a collection that a study could not process.

    Attributes
    ----------
    study : str
        The study (``"psb"``, ``"poses"``, ...).
    item : str
        What failed: a model id, a pose, a mesh name, an operator on a case.
    path : str
        The file it came from ("" for meshes made in memory).
    error : str
        The exception's class and message (``"MeshError: ..."``).
    """

    study: str
    item: str
    path: str
    error: str

    def to_dict(self) -> dict:
        """The fields by name, for JSON."""
        return {"study": self.study, "item": self.item, "path": self.path, "error": self.error}

    def __str__(self) -> str:
        where = f" ({self.path})" if self.path else ""
        return f"{self.study}: {self.item}{where}: {self.error}"


def attempt(work: Callable[[], T], failures: list, study: str, item, path="") -> T | None:
    """The value of ``work()``, or None with a `Failure` appended to `failures`.

    Every `Exception` is caught: a study over a collection records what went wrong with one item
    and goes on (an unexpected exception is a bug to report, and recording it with the item that
    caused it is how it gets reported). ``KeyboardInterrupt`` and ``SystemExit`` pass.

    Parameters
    ----------
    work : callable
        No arguments.
    failures : list
        Receives the `Failure`.
    study, item, path
        As in `Failure` (`item` and `path` are turned into text).

    Returns
    -------
    The value of ``work()``, or None when it raised.
    """
    try:
        return work()
    except Exception as exc:  # noqa: BLE001 - see the docstring: one item must not stop a study
        failures.append(
            Failure(study, str(item), str(path), f"{type(exc).__name__}: {exc}".strip())
        )
        return None


def format_failures(failures) -> str:
    """A Markdown section listing `failures` ("" when there are none).

    Parameters
    ----------
    failures : iterable of Failure

    Returns
    -------
    str
    """
    failures = list(failures)
    if not failures:
        return ""
    lines = [f"\n{len(failures)} item(s) failed and are left out of the figures above:\n"]
    lines += [f"- {failure}" for failure in failures]
    return "\n".join(lines)
