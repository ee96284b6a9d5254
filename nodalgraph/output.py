"""Output files: check a path before any work, then write it whole or not at all.

Every writer of the package (pictures, PLY files, the studies' tables) goes through two steps:

1. `output_path` checks the path when the arguments are checked, before anything is computed or
   created: its suffix, that it is not a folder, that no parent is a file, and that the nearest
   existing folder can be written into.
2. `written_atomically` creates the missing folders, lets the writer write into a temporary file
   beside the target, and renames it onto the target only when the writer succeeded
   (``os.replace`` is atomic on POSIX and Windows within one file system). When the writer fails,
   the temporary file and the folders created for it are removed: a failed write leaves nothing
   behind, and a reader never sees half a file.

Both raise `RenderError` (the stage of pictures and output files, see `nodalgraph.errors`), or
the exception class given as `error`: a package built on nodalgraph (``retrieval``) passes its
own, so that a bad output path is one error of that package's family like its other bad inputs.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator, Sequence
from pathlib import Path

from .errors import RenderError

__all__ = ["output_path", "written_atomically"]


def output_path(
    path,
    suffixes: Sequence[str],
    where: str,
    *,
    argument: str = "path",
    error: type[Exception] = RenderError,
) -> Path:
    """`path` checked as a file to write, without creating anything.

    Parameters
    ----------
    path : str or os.PathLike
    suffixes : sequence of str
        Accepted suffixes, lower case with the dot (``".png"``); the first is named in messages.
    where : str
        The calling function's name, for the messages.
    argument : str
        The argument's name, for the messages.
    error : exception class
        What is raised (`RenderError` by default; the caller's package's own class otherwise).

    Returns
    -------
    Path

    Raises
    ------
    RenderError (or `error`)
        `path` is not a str or path, is empty, is a folder, has a suffix not in `suffixes` (a
        missing suffix too: matplotlib would append one and write another file), lies under a
        file, or its nearest existing folder cannot be written into.
    """
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise error(
            f"{where}: {argument} must be a str or os.PathLike naming the file to write, got "
            f"{type(path).__name__}"
        )
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip() or "\0" in text:
        raise error(
            f"{where}: {argument} must name a file ending in {suffixes[0]} (not empty, no NUL "
            f"character), got {text!r}"
        )
    path = Path(text)
    try:
        return _checked(path, text, suffixes, where, argument, error)
    except OSError as exc:  # e.g. a name longer than the file system allows (ENAMETOOLONG)
        raise error(
            f"{where}: cannot write {text!r} ({exc.strerror or exc}); choose another {argument}"
        ) from None


def _checked(path: Path, text: str, suffixes, where: str, argument: str, error) -> Path:
    """The checks of `output_path` that ask the file system (which may raise OSError)."""
    if path.is_dir():
        raise error(
            f"{where}: {argument} {text!r} is a folder; give a file name in it ending in "
            f"{suffixes[0]}"
        )
    if path.suffix.lower() not in suffixes:
        raise error(
            f"{where}: {argument} {text!r} must end in one of {list(suffixes)}, got "
            f"{path.suffix or 'no suffix'!r}"
        )
    absolute = path.absolute()
    existing = next(p for p in absolute.parents if p.exists())
    if not existing.is_dir():
        raise error(
            f"{where}: cannot write {text!r}: {str(existing)!r} is a file, not a folder; choose "
            "another location"
        )
    if not os.access(existing, os.W_OK | os.X_OK):
        raise error(
            f"{where}: cannot write {text!r}: the folder {str(existing)!r} is not writable; "
            "choose a writable location"
        )
    return path


@contextlib.contextmanager
def written_atomically(
    path: Path, where: str, *, error: type[Exception] = RenderError
) -> Iterator[Path]:
    """A temporary file to write `path` through, renamed onto `path` when the block succeeds.

    Parameters
    ----------
    path : Path
        The target, checked by `output_path`. Its missing parent folders are created here.
    where : str
        The calling function's name, for the messages.
    error : exception class
        What is raised (`RenderError` by default), as in `output_path`.

    Yields
    ------
    Path
        A fresh file in the target's folder, with the target's suffix (writers that infer the
        format from the suffix, like matplotlib's ``savefig``, write the right one).

    Raises
    ------
    RenderError (or `error`)
        A folder cannot be created, or the file cannot be written or renamed (``OSError``
        underneath). Any exception of the block is re-raised after the clean-up.
    """
    path = Path(path)
    created = [p for p in reversed(path.absolute().parents) if not p.exists()]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _remove_folders(created)
        raise error(
            f"{where}: cannot create the folder of {str(path)!r} ({exc}); choose a writable "
            "location"
        ) from None
    # Not tempfile.mkstemp: its files are private (mode 0600); this one gets the mode the user's
    # umask gives every new file, as the target would. The stem is shortened so that the
    # temporary name fits wherever the target's does (255 bytes on common file systems).
    temporary = path.parent / f".{path.stem[:64]}.{secrets.token_hex(8)}.part{path.suffix}"
    try:
        with open(temporary, "xb"):
            pass
    except OSError as exc:
        _remove_folders(created)
        raise error(
            f"{where}: cannot write {str(path)!r} ({exc}); choose a writable location"
        ) from None
    try:
        yield temporary
        os.replace(temporary, path)
    except BaseException as exc:
        temporary.unlink(missing_ok=True)
        _remove_folders(created)
        if isinstance(exc, OSError):
            raise error(
                f"{where}: cannot write {str(path)!r} ({exc}); choose a writable location"
            ) from None
        raise


def _remove_folders(created: list[Path]) -> None:
    """Remove the folders a failed write created, deepest first, if they are still empty."""
    for folder in reversed(created):
        with contextlib.suppress(OSError):
            folder.rmdir()
