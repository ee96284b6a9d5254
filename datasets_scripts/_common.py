"""Shared machinery of the data-set scripts: download, verify, extract safely, convert, lay out.

Every script in this folder describes one benchmark as a `Dataset` (where it comes from, its
licence and citation, and a ``collect`` function that finds the models in an unpacked copy) and
hands it to `cli`. This module does the rest, the same way for all of them:

- **Download** (`download`): pooch fetches each file, checks it against the published sha256 or
  the one recorded in ``SHA256SUMS`` on the first download, and moves it into place only when it
  matches. Its downloader here (`ResumingDownloader`) keeps an interrupted transfer in
  ``<file>.part`` and resumes it over HTTP ``Range``; a transfer is complete only when the byte
  count announced by the server is reached and the archive reads to its end. Offline hosts, HTTP
  errors and URLs that now answer with an HTML page (a moved file, a login wall) stop with a
  message saying what to do.
- **Extraction** (`safe_extract`): tar archives go through `tarfile`'s ``data`` filter (PEP 706)
  and zip archives through a check of every member before anything is written; absolute paths,
  ``..``, symbolic and hard links, device files and fifos refuse the archive. Extraction goes to
  a scratch folder renamed into place when finished, so an interrupted or refused extraction
  leaves nothing.
- **Layout** (`build`): ``<root>/<name>/meshes/...``, ``labels.csv`` (``model_id,file,class_name``
  and any extra columns; ``file`` is relative to the CSV), ``segmentations/<id>/<id>_<k>.seg``
  where the source has them, ``SOURCE.txt`` (licence, citation, provenance) and ``MANIFEST``
  (size and sha256 of every file written). The folder is built beside the target and swapped in
  whole; a failed run removes what it began, and a re-run finds the manifest intact and does
  nothing.

Mesh files keep the compression they come with (an ``.off.gz`` stays gzip-compressed: the
project's loader reads ``.gz``); only formats the loader cannot read (TOSCA's ``.vert``/``.tri``)
are converted, to plain OFF.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import os
import platform
import re
import shutil
import stat
import sys
import tarfile
import textwrap
import urllib.parse
import zipfile
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

import pooch
import requests
from tqdm import tqdm

# urllib3 drops a partly read chunk when the connection breaks: with 64 KiB chunks a transfer
# cut short keeps all it received but at most the last 64 KiB.
CHUNK = 1 << 16
USER_AGENT = "nodalgraph-datasets/0.1 (+https://github.com/; research data download)"
ARCHIVE_SUFFIXES = (".zip", ".tar", ".tar.gz", ".tgz", ".tar.bz2", ".tbz2", ".tar.xz", ".txz")
MANIFEST = "MANIFEST"
CHECKSUMS = "SHA256SUMS"


class DatasetError(Exception):
    """A failure the user can act on: `cli` prints it on one line and exits with status 2."""


class DownloadError(DatasetError):
    """The network, the server or the URL failed (offline, HTTP error, moved file)."""


class IncompleteDownloadError(DownloadError):
    """The transfer stopped early; the ``.part`` file is kept and the next run resumes it."""


class ChecksumError(DatasetError):
    """A file's sha256 differs from the published or recorded one."""


class UnsafeArchiveError(DatasetError):
    """An archive member would land outside the target, or is a link or a device file."""


class ManualDownloadRequired(DatasetError):
    """The source needs a login or a form: the user downloads it and passes ``--from``."""


@dataclass(frozen=True)
class Source:
    """One file to download.

    Parameters
    ----------
    filename : str
        Name of the file on disk (under ``<root>/downloads/<name>/``).
    urls : tuple of str
        Official address first, then mirrors; tried in order when one is unreachable or moved.
    sha256 : str, optional
        Published checksum. Without it the checksum of the first complete download is recorded in
        ``SHA256SUMS`` and every later copy must match it.
    password : bytes, optional
        Password of an encrypted zip (also used for zips nested inside it).
    """

    filename: str
    urls: tuple[str, ...]
    sha256: str | None = None
    password: bytes | None = None


@dataclass(frozen=True)
class Model:
    """One model of a collection, as found in an unpacked copy.

    Parameters
    ----------
    model_id : str
        Identifier, unique in the collection (the source's own id where it has one).
    class_name : str
        Ground-truth class.
    mesh : Path
        The source file.
    mesh_name : str
        File name under ``meshes/`` (may contain one sub-folder, e.g. ``cat/1.ply.gz``).
    segmentations : tuple of (Path, str)
        Source file and name under ``segmentations/<model_id>/``.
    columns : tuple of (str, str)
        Extra ``labels.csv`` columns (name, value), the same names for every model.
    writer : callable, optional
        ``writer(mesh, destination)`` writes the mesh; default: copy the bytes unchanged.
    """

    model_id: str
    class_name: str
    mesh: Path
    mesh_name: str
    segmentations: tuple[tuple[Path, str], ...] = ()
    columns: tuple[tuple[str, str], ...] = ()
    writer: Callable[[Path, Path], None] | None = None


@dataclass(frozen=True)
class Dataset:
    """A benchmark: where it comes from, its terms, and how to find its models.

    Parameters
    ----------
    name : str
        Folder name under ``--root`` (and the script's name).
    title, homepage, licence, citation : str
        Shown in ``--help``, in ``SOURCE.txt`` and in the README.
    sources : tuple of Source
        Files to download; empty when the source needs a login (then ``manual`` says how).
    collect : callable
        ``collect(roots) -> list[Model]`` over the unpacked folders (or a ``--from`` folder).
    files_note : str
        What happens to the files (kept compressed, converted, ...).
    manual : str, optional
        Instructions printed when the data cannot be downloaded without the user.
    expected_models : int, optional
        Size of the complete collection; fewer is allowed (a development subset) and reported.
    notes : tuple of str
        Paragraphs for ``--help`` (caveats about the source).
    discover : callable, optional
        ``discover() -> sources``: read the download links off the home page at run time, for
        sources that publish no stable file list (called only when downloading).
    """

    name: str
    title: str
    homepage: str
    licence: str
    citation: str
    sources: tuple[Source, ...]
    collect: Callable[[Sequence[Path]], list[Model]]
    files_note: str
    manual: str | None = None
    expected_models: int | None = None
    notes: tuple[str, ...] = field(default=())
    discover: Callable[[], tuple[Source, ...]] | None = None


# --------------------------------------------------------------------------------------------
# Checksums


def read_checksums(path: Path) -> dict[str, str]:
    """{name: hex} of a ``SHA256SUMS`` file (``sha256sum`` format); {} when it is missing.

    Parameters
    ----------
    path : Path

    Returns
    -------
    dict of str to str
    """
    lines = path.read_text().splitlines() if path.is_file() else []
    found = (re.fullmatch(r"([0-9a-fA-F]{64}) [ *](.+)", line.strip()) for line in lines)
    return {match.group(2): match.group(1).lower() for match in found if match}


def _record_checksum(path: Path, name: str, digest: str) -> None:
    """Add or replace the line of ``name`` in ``SHA256SUMS``, sorted, written atomically."""
    sums = {**read_checksums(path), name: digest}
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(f"{sums[key]}  {key}\n" for key in sorted(sums)))
    os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# Download


def _unreachable(url: str, reason: object) -> str:
    host = urllib.parse.urlsplit(url).hostname or url
    return (
        f"cannot reach {host} for {url} ({reason}). You are offline, or the host is gone. "
        "Check the connection, or download the file elsewhere and pass it with --from."
    )


def _refuse_response(url: str, response: requests.Response, name: str) -> None:
    """Raise `DownloadError` for an HTTP error or an HTML page where ``name`` was expected."""
    code, reason = response.status_code, response.reason
    if code in (404, 410):
        raise DownloadError(
            f"{url}: HTTP {code} ({reason}): the file is not at this address any more (the URL "
            "has moved). Find the new address on the data set's home page and pass the "
            "downloaded file with --from."
        )
    if code in (401, 403):
        raise DownloadError(
            f"{url}: HTTP {code} ({reason}): access denied; the source may now require a login. "
            "Download it in a browser and pass it with --from."
        )
    if code >= 400:
        raise DownloadError(f"{url}: HTTP {code} ({reason})")
    if "text/html" in response.headers.get("Content-Type", "").lower():
        moved = f" (redirected to {response.url})" if response.url != url else ""
        raise DownloadError(
            f"{url}: the server answered an HTML page instead of {name}{moved}: the file has "
            "moved or sits behind a login. Download it in a browser and pass it with --from."
        )


class ResumingDownloader:
    """A pooch downloader that keeps an interrupted transfer and resumes it with HTTP ``Range``.

    pooch's `pooch.HTTPDownloader` sends no ``Range`` and pooch deletes its temporary file when
    a transfer fails, so an archive of several hundred megabytes cut at 90 % would start again
    from zero. This one writes ``<file>.part`` instead and asks for the missing bytes on the
    next run, from the address that began the part only (recorded in ``<file>.part.url``); a
    server that ignores ``Range`` or refuses it (416) restarts the part. pooch receives the file
    once it is complete: the byte count announced is reached and an archive reads to its end
    (`check_archive`: a cut transfer from a server that announces no length). pooch then checks
    the hash and moves the file into place.

    Parameters
    ----------
    part : Path
        The ``<file>.part`` file.
    password : bytes, optional
        Of an encrypted zip, for the integrity check.
    progress : bool
        A tqdm progress bar.
    timeout : float
        Seconds without data before giving up.
    """

    def __init__(self, part: Path, *, password=None, progress=True, timeout=60.0):
        self.part, self.password, self.progress, self.timeout = part, password, progress, timeout
        self.name = part.name.removesuffix(".part")
        self.origin = part.with_name(part.name + ".url")

    def __call__(self, url: str, output_file: str, pooch_instance: object = None) -> None:
        """Bring ``url`` complete into ``output_file`` (pooch's temporary file).

        Raises
        ------
        DownloadError
            Unreachable host, HTTP error, or an HTML page where a data file was expected.
        IncompleteDownloadError
            The transfer stopped early or the archive is cut; ``<file>.part`` is kept.
        """
        if self.part.exists() and (not self.origin.is_file() or self.origin.read_text() != url):
            self.part.unlink()  # begun from another address: maybe the bytes of another file
        offset = self.part.stat().st_size if self.part.exists() else 0
        # identity: Range counts the bytes of the file, not those of a compressed stream
        headers = {"User-Agent": USER_AGENT, "Accept-Encoding": "identity"}
        if offset:
            headers["Range"] = f"bytes={offset}-"
        try:
            response = requests.get(url, headers=headers, stream=True, timeout=self.timeout)
        except requests.RequestException as exc:
            raise DownloadError(_unreachable(url, exc)) from None
        with response:
            if offset and response.status_code == 416:  # the part is not a prefix of the file
                self.part.unlink()
                return self(url, output_file)
            _refuse_response(url, response, self.name)
            resumed = response.status_code == 206
            start = re.match(r"\s*bytes\s+(\d+)-", response.headers.get("Content-Range", ""))
            if resumed and not (start and int(start.group(1)) == offset):
                raise DownloadError(f"{url}: the server resumed at another byte than {offset}")
            length = response.headers.get("Content-Length", "")
            total = int(length) + (offset if resumed else 0) if length.isdigit() else None
            self.origin.write_text(url)
            try:
                with (
                    open(self.part, "ab" if resumed else "wb") as out,
                    tqdm(
                        total=total,
                        initial=offset if resumed else 0,
                        unit="B",
                        unit_scale=True,
                        desc=self.name,
                        disable=not self.progress,
                        leave=False,
                    ) as bar,
                ):
                    for block in response.iter_content(CHUNK):
                        bar.update(out.write(block))
            except (requests.RequestException, OSError) as exc:
                raise IncompleteDownloadError(
                    f"{url}: the transfer stopped at {self.part.stat().st_size} bytes ({exc}); "
                    f"kept {self.part.name}: run the script again to resume"
                ) from None
        size = self.part.stat().st_size
        if total is not None and size != total:
            raise IncompleteDownloadError(
                f"{url}: incomplete download, {size} of {total} bytes; kept {self.part.name}: "
                "run the script again to resume"
            )
        if _is_archive_name(self.name):
            try:
                _check_archive(self.part, self.password, name=self.name)
            except DatasetError as exc:
                raise IncompleteDownloadError(
                    f"{exc}; kept {self.part.name}: run again to resume, or delete it to start "
                    "afresh"
                ) from None
        os.replace(self.part, output_file)
        self.origin.unlink()


def fetch_links(url: str, *, timeout: float = 60.0) -> list[str]:
    """Absolute addresses of the ``<a href>`` links of an HTML page, in page order.

    Parameters
    ----------
    url : str
        The page.
    timeout : float
        Seconds per network operation.

    Returns
    -------
    list of str

    Raises
    ------
    DownloadError
        Unreachable host or HTTP error.
    """
    try:
        response = requests.get(url, headers={"User-Agent": USER_AGENT}, timeout=timeout)
    except requests.RequestException as exc:
        raise DownloadError(_unreachable(url, exc)) from None
    if response.status_code >= 400:
        raise DownloadError(
            f"{url}: HTTP {response.status_code} ({response.reason}); has the page moved?"
        )
    found: list[str] = []

    class Links(HTMLParser):
        def handle_starttag(self, tag, attrs):
            href = dict(attrs).get("href")
            if tag == "a" and href:
                found.append(urllib.parse.urljoin(response.url, href))

    Links().feed(response.content.decode(response.encoding or "latin-1", errors="replace"))
    return list(dict.fromkeys(found))


def _check_archive(path: Path, password: bytes | None = None, name: str | None = None) -> None:
    """Read an archive to its end (zip CRCs, tar and gzip framing); raise if it is cut or corrupt.

    ``name`` tells the format when ``path`` (a ``.part`` file) has another name.
    """
    name = name or path.name
    try:
        if name.lower().endswith(".zip"):
            with zipfile.ZipFile(path) as archive:
                archive.setpassword(password)
                bad = archive.testzip()
            if bad is not None:
                raise DatasetError(f"{name}: member {bad!r} fails its CRC check (corrupt archive)")
        else:
            with tarfile.open(path) as archive:
                for member in archive:
                    if member.isreg():
                        handle = archive.extractfile(member)
                        while handle.read(CHUNK):
                            pass
    except (zipfile.BadZipFile, tarfile.TarError, EOFError, OSError, zlib.error) as exc:
        raise DatasetError(f"{name}: truncated or corrupt archive ({exc})") from None
    except RuntimeError as exc:  # zipfile: encrypted member without (or with a wrong) password
        raise DatasetError(f"{name}: cannot read the encrypted archive ({exc})") from None


def download(source: Source, directory: Path, *, progress: bool = True) -> Path:
    """Bring ``source`` into ``directory``, complete and verified; return its path.

    pooch decides what to do from the file on disk and the expected sha256 (the published one,
    else the one recorded in ``SHA256SUMS`` by the first download): a file that matches is used
    without a request, a missing or differing one is downloaded and checked before it replaces
    anything. Each URL is tried in turn; an interrupted transfer is resumed on the next run
    (`ResumingDownloader`).

    Parameters
    ----------
    source : Source
        The file name, its URLs, its published sha256 and password.
    directory : Path
        Where the download and ``SHA256SUMS`` live.
    progress : bool
        A tqdm progress bar.

    Returns
    -------
    Path
        The complete, verified file.

    Raises
    ------
    DownloadError
        No URL worked (every failure is listed).
    IncompleteDownloadError
        The transfer stopped early (the part is kept for the next run).
    ChecksumError
        The download differs from the published or recorded checksum (it is discarded).
    """
    directory.mkdir(parents=True, exist_ok=True)
    sums = directory / CHECKSUMS
    expected = (source.sha256 or read_checksums(sums).get(source.filename) or "").lower()
    downloader = ResumingDownloader(
        directory / f"{source.filename}.part", password=source.password, progress=progress
    )
    failures = []
    for url in source.urls:
        try:
            path = pooch.retrieve(
                url,
                known_hash=f"sha256:{expected}" if expected else None,
                fname=source.filename,
                path=directory,
                downloader=downloader,
            )
        except IncompleteDownloadError:
            raise
        except DownloadError as exc:
            failures.append(str(exc))
            continue
        except ValueError as exc:  # pooch's hash check; it has deleted the download
            advice = (
                "the published one: the source has changed or the transfer was corrupted; "
                "run again, and if it fails again report it"
                if source.sha256
                else f"the one recorded in {sums} by the first download: if the source changed "
                "on purpose, delete its line there to accept the new file"
            )
            raise ChecksumError(
                f"{source.filename}: {exc} The expected sha256 is {advice}."
            ) from None
        break
    else:
        raise DownloadError(f"{source.filename}: no address worked: " + " | ".join(failures))
    if not expected:
        digest = pooch.file_hash(path)
        _record_checksum(sums, source.filename, digest)
        print(f"recorded sha256 {digest} of {source.filename} in {sums}")
    return Path(path)


# --------------------------------------------------------------------------------------------
# Safe extraction


def _is_archive_name(name: str) -> bool:
    return name.lower().endswith(ARCHIVE_SUFFIXES)


def _is_archive(path: Path) -> bool:
    return path.is_file() and _is_archive_name(path.name)


def _unsafe_name(name: str) -> str | None:
    """Why a member of this name could land outside the target, or None."""
    posix = name.replace("\\", "/")
    if posix.startswith("/") or re.match(r"[A-Za-z]:", posix):
        return "has an absolute path"
    if ".." in posix.split("/"):
        return "climbs out of the target with '..'"
    return None


def _refuse(archive: Path, member: str, problem: str) -> UnsafeArchiveError:
    return UnsafeArchiveError(
        f"{archive}: member {member!r} {problem}; refusing to extract the archive"
    )


def _check_zip(handle: zipfile.ZipFile, archive: Path) -> None:
    """Refuse the zip if a member is absolute, climbs with ``..``, or is a link or device."""
    for info in handle.infolist():
        mode = info.external_attr >> 16
        kind = stat.S_IFMT(mode)  # 0 when the archiver stored no Unix file type
        problem = _unsafe_name(info.filename)
        if problem is None and kind == stat.S_IFLNK:
            problem = "is a symbolic link"
        elif problem is None and kind not in (0, stat.S_IFREG, stat.S_IFDIR):
            problem = f"is a device file or fifo (mode {oct(mode)})"
        if problem:
            raise _refuse(archive, info.filename, problem)


def _tar_filter(archive: Path) -> Callable[[tarfile.TarInfo, str], tarfile.TarInfo]:
    """PEP 706's ``data`` filter, refusing also absolute names and links of any kind.

    The ``data`` filter alone would strip a leading ``/`` and accept links that stay inside
    the target; none of the data sets ships either, so such an archive is not the one expected.
    """

    def check(member: tarfile.TarInfo, destination: str) -> tarfile.TarInfo:
        problem = _unsafe_name(member.name)
        if problem is None and (member.issym() or member.islnk()):
            kind = "symbolic" if member.issym() else "hard"
            problem = f"is a {kind} link to {member.linkname!r}"
        if problem:
            raise _refuse(archive, member.name, problem)
        return tarfile.data_filter(member, destination)

    return check


def safe_extract(archive: Path, target: Path, password: bytes | None = None) -> Path:
    """Extract a zip or tar archive into ``target``, refusing unsafe members.

    An absolute path, a ``..`` component, a symbolic or hard link, a device file or fifo
    refuses the whole archive (zip: checked before anything is written; tar: `tarfile`'s
    ``data`` filter of PEP 706, member by member). The members are written into
    ``<target>.partial``, renamed to ``target`` at the end and removed on any failure, so
    ``target`` exists only when the extraction finished.

    Parameters
    ----------
    archive : Path
        ``.zip``, ``.tar``, ``.tar.gz``/``.tgz``, ``.tar.bz2``, ``.tar.xz``.
    target : Path
        Folder to create.
    password : bytes, optional
        For encrypted zips.

    Returns
    -------
    Path
        ``target``.

    Raises
    ------
    UnsafeArchiveError
        A member is unsafe (nothing is left behind).
    DatasetError
        Not an archive, corrupt, ``target`` exists already, or a tar archive on a Python
        without extraction filters.
    """
    if target.exists():
        raise DatasetError(f"{target}: already exists; extract into a new folder")
    if not _is_archive_name(archive.name):
        raise DatasetError(f"{archive}: not a zip or tar archive (by its name)")
    if not archive.name.lower().endswith(".zip") and not hasattr(tarfile, "data_filter"):
        raise DatasetError(
            f"{archive}: extracting a tar archive safely needs tarfile's extraction filters "
            f"(PEP 706: Python 3.10.12, 3.11.4, 3.12 or later); this is Python "
            f"{platform.python_version()}. Upgrade Python, or unpack the archive yourself and "
            "pass the folder with --from."
        )
    scratch = target.with_name(target.name + ".partial")
    if scratch.exists():
        shutil.rmtree(scratch)
    scratch.mkdir(parents=True)
    try:
        _extract_into(archive, scratch, password)
    except BaseException:
        shutil.rmtree(scratch, ignore_errors=True)
        raise
    os.replace(scratch, target)
    return target


def _extract_into(archive: Path, folder: Path, password: bytes | None) -> None:
    """Extract into ``folder``, with the errors of zipfile and tarfile told as ours."""
    try:
        if archive.name.lower().endswith(".zip"):
            with zipfile.ZipFile(archive) as handle:
                _check_zip(handle, archive)
                handle.extractall(folder, pwd=password)
        else:
            with tarfile.open(archive) as handle:
                handle.extractall(folder, filter=_tar_filter(archive))
    except tarfile.SpecialFileError as exc:
        raise _refuse(archive, exc.tarinfo.name, "is a device file or fifo") from None
    except tarfile.FilterError as exc:
        raise UnsafeArchiveError(f"{archive}: {exc}; refusing to extract the archive") from None
    except RuntimeError as exc:  # zipfile: encrypted member, no or wrong password
        raise DatasetError(
            f"{archive}: encrypted member needs the right password ({exc})"
        ) from None
    except (zipfile.BadZipFile, tarfile.TarError, EOFError, OSError, zlib.error) as exc:
        raise DatasetError(
            f"{archive}: cannot extract: truncated or corrupt, or the disk refused ({exc})"
        ) from None


def _archive_stem(path: Path) -> str:
    name = path.name
    for suffix in sorted(ARCHIVE_SUFFIXES, key=len, reverse=True):
        if name.lower().endswith(suffix):
            return name[: -len(suffix)]
    return name


def unpack(archive: Path, target: Path, password: bytes | None = None, depth: int = 2) -> Path:
    """`safe_extract` an archive into ``target``, then the archives nested in it.

    Nested archives (e.g. a password-protected zip inside the downloaded zip) are extracted
    beside themselves into ``<name>.d/``, down to ``depth`` levels.

    Parameters
    ----------
    archive : Path
    target : Path
        Created; must not exist.
    password : bytes, optional
        Of encrypted zips (the outer one and nested ones).
    depth : int
        Levels of nested archives to extract.

    Returns
    -------
    Path
        `target`.
    """
    safe_extract(archive, target, password)
    if depth > 0:
        for inner in sorted(p for p in target.rglob("*") if _is_archive(p)):
            unpack(inner, inner.with_name(inner.name + ".d"), password, depth - 1)
    return target


# --------------------------------------------------------------------------------------------
# Finding and reading files


def find_files(roots: Iterable[Path], pattern: str) -> list[Path]:
    """Files under ``roots`` whose name fully matches the regular expression, sorted.

    Parameters
    ----------
    roots : iterable of Path
        Folders searched recursively.
    pattern : str
        A regular expression matched case-insensitively against the whole file name.

    Returns
    -------
    list of Path
    """
    regex = re.compile(pattern, re.IGNORECASE)
    found = set()
    for root in roots:
        for path in Path(root).rglob("*"):
            if path.is_file() and regex.fullmatch(path.name):
                found.add(path)
    return sorted(found)


def _read(path: Path, size: int = -1) -> bytes:
    """The first ``size`` bytes of a file (all by default), decompressed when it ends in ``.gz``."""
    opener = gzip.open if path.name.lower().endswith(".gz") else open
    try:
        with opener(path, "rb") as handle:
            return handle.read(size)
    except (OSError, EOFError, zlib.error) as exc:
        raise DatasetError(f"{path}: unreadable ({exc})") from None


def off_face_count(path: Path) -> int:
    """Number of faces announced by an OFF header (``OFF`` then ``n_vertices n_faces n_edges``).

    Parameters
    ----------
    path : Path
        An OFF file, maybe ``.gz``.

    Returns
    -------
    int

    Raises
    ------
    DatasetError
        The file is unreadable or its header is not that of an OFF file.
    """
    tokens: list[str] = []
    for line in _read(path, 1 << 16).decode("latin-1").splitlines():  # a header is short
        tokens.extend(line.split("#", 1)[0].split())
        if len(tokens) >= 4:
            break
    if not tokens or not tokens[0].upper().endswith("OFF"):
        raise DatasetError(f"{path}: not an OFF file (first token {tokens[:1]})")
    try:
        return int(tokens[2])
    except (IndexError, ValueError):
        raise DatasetError(f"{path}: malformed OFF header {tokens[:4]}") from None


def count_tokens(path: Path) -> int:
    """Number of whitespace-separated tokens (``.gz`` decompressed): the labels of a ``.seg``.

    Parameters
    ----------
    path : Path

    Returns
    -------
    int

    Raises
    ------
    DatasetError
        The file is unreadable (a broken ``.gz``).
    """
    return len(_read(path).split())


def read_labels(path: Path) -> list[dict[str, str]]:
    """Rows of a ``labels.csv`` (``model_id,file,class_name`` at least, UTF-8).

    Parameters
    ----------
    path : Path

    Returns
    -------
    list of dict
        One dict a row, keyed by column name.

    Raises
    ------
    DatasetError
        Not a readable CSV file, a required column missing, or a row without a value in one.
    """
    required = ("model_id", "file", "class_name")
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            missing = sorted(set(required) - set(reader.fieldnames or ()))
            if missing:
                raise DatasetError(
                    f"{path}: missing column(s) {missing}; expected model_id,file,class_name"
                )
            rows = list(reader)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise DatasetError(f"{path}: not a readable UTF-8 CSV file ({exc})") from None
    for line, row in enumerate(rows, start=2):
        empty = [column for column in required if not row.get(column)]
        if empty:
            raise DatasetError(f"{path}: line {line} has no {' and no '.join(empty)}")
    return rows


def to_int(text: str | None, what: str) -> int:
    """``text`` as an integer, else a `DatasetError` naming ``what`` (the file and the field).

    Parameters
    ----------
    text : str or None
    what : str
        Where the text comes from, for the message.

    Returns
    -------
    int
    """
    try:
        return int(text)
    except (TypeError, ValueError):
        raise DatasetError(f"{what}: {text!r} is not an integer") from None


# --------------------------------------------------------------------------------------------
# The layout


def _manifest_ok(folder: Path) -> bool:
    """Whether ``folder/MANIFEST`` exists and every file it lists has the recorded size."""
    manifest = folder / MANIFEST
    if not manifest.is_file():
        return False
    for line in manifest.read_text().splitlines():
        digest, size, name = line.split(" ", 2)
        path = folder / name
        if not path.is_file() or path.stat().st_size != int(size):
            return False
    return True


def _source_text(dataset: Dataset, origin: str, n_models: int, n_classes: int) -> str:
    return (
        f"{dataset.title}\n\nHome page: {dataset.homepage}\nObtained from: {origin}\n"
        f"Models: {n_models} in {n_classes} classes\nFiles: {dataset.files_note}\n\n"
        f"Licence: {dataset.licence}\n\nCite: {dataset.citation}\n"
    )


def _check_models(dataset: Dataset, models: list[Model], origin: str) -> None:
    if not models:
        raise DatasetError(
            f"{dataset.name}: no models found in {origin}; is it a copy of {dataset.title}?"
        )
    ids = [model.model_id for model in models]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise DatasetError(f"{dataset.name}: duplicate model ids {duplicates[:5]} in {origin}")
    extra = [name for name, _ in models[0].columns]
    for model in models:
        if [name for name, _ in model.columns] != extra:
            raise DatasetError(f"{dataset.name}: model {model.model_id} has other columns")


def _write_stage(
    dataset: Dataset, models: list[Model], stage: Path, origin: str, progress: bool
) -> None:
    (stage / "meshes").mkdir(parents=True)
    rows = []
    bar = tqdm(models, desc=f"{dataset.name}: writing", unit="model", disable=not progress)
    for model in bar:
        mesh_out = stage / "meshes" / model.mesh_name
        mesh_out.parent.mkdir(parents=True, exist_ok=True)
        (model.writer or shutil.copyfile)(model.mesh, mesh_out)
        for seg_source, seg_name in model.segmentations:
            seg_out = stage / "segmentations" / model.model_id / seg_name
            seg_out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(seg_source, seg_out)
        rows.append(
            [model.model_id, f"meshes/{model.mesh_name}", model.class_name]
            + [value for _, value in model.columns]
        )
    with open(stage / "labels.csv", "w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(
            ["model_id", "file", "class_name", *(name for name, _ in models[0].columns)]
        )
        writer.writerows(rows)
    n_classes = len({model.class_name for model in models})
    (stage / "SOURCE.txt").write_text(_source_text(dataset, origin, len(models), n_classes))
    lines = []
    for path in sorted(p for p in stage.rglob("*") if p.is_file()):
        relative = path.relative_to(stage).as_posix()
        lines.append(f"{pooch.file_hash(str(path))} {path.stat().st_size} {relative}")
    (stage / MANIFEST).write_text("\n".join(lines) + "\n")


def write_layout(
    dataset: Dataset, models: list[Model], root: Path, origin: str, progress: bool = True
) -> Path:
    """Write ``<root>/<name>/`` from the models and swap it into place; return the folder.

    The folder is written as ``<root>/.<name>.partial`` (removed if anything fails) and renamed
    into place whole, so ``<root>/<name>`` is never half-written.

    Parameters
    ----------
    dataset : Dataset
    models : list of Model
    root : Path
        The folder that receives ``<dataset.name>/``.
    origin : str
        Where the files came from, for ``SOURCE.txt``.
    progress : bool
        A tqdm progress bar.

    Returns
    -------
    Path
        ``<root>/<dataset.name>``.

    Raises
    ------
    DatasetError
        No models, duplicate ids, inconsistent extra columns, or a file a writer refuses.
    """
    _check_models(dataset, models, origin)
    final = root / dataset.name
    stage = root / f".{dataset.name}.partial"
    old = root / f".{dataset.name}.old"
    for leftover in (stage, old):
        if leftover.exists():
            shutil.rmtree(leftover)
    try:
        _write_stage(dataset, models, stage, origin, progress)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if final.exists():
        os.replace(final, old)
    os.replace(stage, final)
    if old.exists():
        shutil.rmtree(old)
    return final


def _inputs_from(path: Path, scratch: Path, password: bytes | None) -> list[Path]:
    """Folders to search for ``--from PATH``: the folder itself and its archives, unpacked."""
    if path.is_file():
        return [unpack(path, scratch / _archive_stem(path), password)]
    roots = [path]
    for archive in sorted(p for p in path.iterdir() if _is_archive(p)):
        roots.append(unpack(archive, scratch / _archive_stem(archive), password))
    return roots


def _check_arguments(dataset: Dataset, root: Path, from_path: Path | None) -> None:
    """Refuse a bad ``--root`` or ``--from`` before anything is written."""
    existing = next(folder for folder in (root, *root.parents) if folder.exists())
    if not existing.is_dir():
        raise DatasetError(f"--root {root}: {existing} is a file; pass a folder (it may be new)")
    if from_path is None:
        return
    if not from_path.exists():
        raise DatasetError(f"--from {from_path}: no such file or folder")
    if from_path.is_file() and not _is_archive(from_path):
        raise DatasetError(
            f"--from {from_path}: a file that is not a zip or tar archive; pass the archive "
            "as downloaded or the folder that holds the unpacked copy"
        )
    if not (from_path.is_file() or from_path.is_dir()):
        raise DatasetError(f"--from {from_path}: neither a file nor a folder")
    if from_path.resolve().is_relative_to((root / dataset.name).resolve()):
        raise DatasetError(
            f"--from {from_path} lies inside the output folder {root / dataset.name}; pass "
            "another --root"
        )


def build(
    dataset: Dataset,
    root: Path,
    from_path: Path | None = None,
    *,
    force: bool = False,
    progress: bool = True,
) -> Path:
    """Download (or take ``from_path``), unpack, convert and lay out a data set.

    The arguments are checked before anything is written. A failed run leaves no partial
    ``root/<name>``, no unpacked scratch and no empty folder it created; only an interrupted
    download's ``.part`` stays, for the next run to resume.

    Parameters
    ----------
    dataset : Dataset
    root : Path
        The collection lands in ``root/<name>``; downloads in ``root/downloads/<name>``.
    from_path : Path, optional
        A folder or an archive already on disk; no network is used.
    force : bool
        Rebuild even if ``root/<name>`` is complete.
    progress : bool
        Show progress bars.

    Returns
    -------
    Path
        ``root/<name>``.

    Raises
    ------
    DatasetError
        With a message saying what failed and what to do.
    """
    root = Path(root).expanduser()
    from_path = Path(from_path).expanduser() if from_path is not None else None
    _check_arguments(dataset, root, from_path)
    final = root / dataset.name
    if not force and _manifest_ok(final):
        print(f"{final}: already complete (MANIFEST intact); nothing to do (--force rebuilds)")
        return final
    sources = ()
    if from_path is None:
        sources = dataset.sources or (dataset.discover() if dataset.discover else ())
        if not sources:
            raise ManualDownloadRequired(dataset.manual or f"{dataset.name}: pass --from")
    downloads = root / "downloads" / dataset.name
    created = [p for p in (downloads, downloads.parent, root, *root.parents) if not p.exists()]
    unpacked = root / f".{dataset.name}.unpacked"  # scratch, fresh each run
    if unpacked.exists():
        shutil.rmtree(unpacked)
    password = next((s.password for s in dataset.sources if s.password), None)
    try:
        if from_path is not None:
            roots = _inputs_from(from_path, unpacked, password)
            origin = str(from_path.resolve())
        else:
            roots = []
            for source in sources:
                archive = download(source, downloads, progress=progress)
                roots.append(unpack(archive, unpacked / _archive_stem(archive), source.password))
            origin = ", ".join(source.urls[0] for source in sources)
        models = dataset.collect(roots)
        folder = write_layout(dataset, models, root, origin, progress)
    finally:
        shutil.rmtree(unpacked, ignore_errors=True)
        for folder_created in created:  # innermost first
            if folder_created.is_dir() and not any(folder_created.iterdir()):
                folder_created.rmdir()
    classes = sorted({model.class_name for model in models})
    expected = dataset.expected_models
    share = f" of the {expected}" if expected and expected != len(models) else ""
    print(f"{folder}: {len(models)}{share} models in {len(classes)} classes")
    return folder


# --------------------------------------------------------------------------------------------
# Command line


def epilog(dataset: Dataset) -> str:
    """The ``--help`` epilog: sources, files, licence, citation, wrapped to 100 columns.

    Parameters
    ----------
    dataset : Dataset

    Returns
    -------
    str
    """

    def wrap(text: str, indent: str = "") -> str:
        return textwrap.fill(text, 100, initial_indent=indent, subsequent_indent=indent + "  ")

    urls = "\n".join(f"  {url}" for source in dataset.sources for url in source.urls)
    if urls:
        where = f"Downloads from:\n{urls}"
    elif dataset.discover:
        where = f"Downloads the archives linked from {dataset.homepage}"
    else:
        where = f"Download by hand:\n{dataset.manual}"
    parts = [
        dataset.title,
        f"Home page: {dataset.homepage}",
        where,
        wrap(
            f"Writes <root>/{dataset.name}/: meshes/, labels.csv (model_id,file,class_name; file "
            "relative to the CSV), SOURCE.txt, MANIFEST; downloads are kept in "
            f"<root>/downloads/{dataset.name}/ with their SHA256SUMS."
        ),
        wrap(f"Files: {dataset.files_note}."),
        *(wrap(note) for note in dataset.notes),
        wrap(f"Licence: {dataset.licence}"),
        wrap(f"Cite: {dataset.citation}"),
    ]
    return "\n\n".join(parts) + "\n"


def _path(text: str) -> Path:
    """An argument naming a path; an empty one would silently mean the current folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; name a folder or a file")
    return Path(text)


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad argument told on one line like every other error (status 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def parser_for(dataset: Dataset, description: str) -> argparse.ArgumentParser:
    """The common arguments: ``--root``, ``--from``, ``--force``, ``--quiet``.

    Parameters
    ----------
    dataset : Dataset
        Named in the program name and the epilog (`epilog`).
    description : str
        The first line of ``--help``.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(
        prog=f"{dataset.name}.py",
        description=description,
        epilog=epilog(dataset),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--root", required=True, type=_path, help=f"folder that receives {dataset.name}/"
    )
    parser.add_argument(
        "--from",
        dest="from_path",
        type=_path,
        metavar="PATH",
        help="convert a copy already on disk (a folder or a zip/tar archive); no network",
    )
    parser.add_argument("--force", action="store_true", help="rebuild even if already complete")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    return parser


def cli(
    make: Callable[[argparse.Namespace], Dataset],
    parser: argparse.ArgumentParser,
    argv: Sequence[str] | None = None,
) -> int:
    """Parse ``argv``, build the data set, print errors plainly; return the exit status.

    Parameters
    ----------
    make : callable
        The parsed arguments -> the Dataset to build.
    parser : argparse.ArgumentParser
        From `parser_for`, maybe with more arguments.
    argv : sequence of str, optional
        Default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 done; 2 on any error (a `DatasetError`, a download to make by hand, a disk that
        refuses), with one line ``<prog>: error: ...`` on stderr, as argparse does for a bad
        argument; 130 on Ctrl-C (128 + SIGINT, as a shell reports it), with one line. Either way
        nothing half-written is left (`build`). The same convention as nodalgraph's commands.
    """
    args = parser.parse_args(argv)
    dataset = make(args)
    # The command owns its process and says what it does itself; pooch's INFO lines (and its
    # advice to pass the hash to pooch.retrieve) are meant for programmers.
    pooch.get_logger().setLevel("WARNING")
    try:
        build(dataset, args.root, args.from_path, force=args.force, progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130
    except ManualDownloadRequired as exc:
        message = f"cannot download automatically. {exc}"
    except DatasetError as exc:
        message = str(exc)
    except OSError as exc:  # the disk: an unwritable --root, a full disk
        message = f"{exc.filename}: {exc.strerror}" if exc.filename else str(exc)
    else:
        return 0
    print(f"{parser.prog}: error: {' '.join(message.split())}", file=sys.stderr)
    return 2


def main_for(dataset: Dataset, doc: str, argv: Sequence[str] | None = None) -> int:
    """The command of a script with only the common arguments (`parser_for`, then `cli`).

    The description is the first paragraph of the script's docstring `doc`.

    Parameters
    ----------
    dataset : Dataset
    doc : str
        The script's ``__doc__``.
    argv : sequence of str, optional
        Default ``sys.argv[1:]``.

    Returns
    -------
    int
        As `cli`.
    """
    return cli(lambda args: dataset, parser_for(dataset, doc.split("\n\n")[0]), argv)


def ids_by_range(model_id: int, classes: Sequence[str], per_class: int) -> str | None:
    """Class of a 1-based id in a collection of consecutive, equal-sized classes.

    Parameters
    ----------
    model_id : int
        1-based.
    classes : sequence of str
        The class names in id order.
    per_class : int
        Models per class.

    Returns
    -------
    str or None
        None for an id outside ``1..len(classes) * per_class``.
    """
    index = (model_id - 1) // per_class
    return classes[index] if 0 <= index < len(classes) and model_id >= 1 else None
