"""Reading mesh files: strict where a file can disagree with itself; plyfile and trimesh read.

The rule: the vertices come back in file order, all of them, and a file that disagrees with its
own header is a `MeshError` naming the file, the counts promised and the counts found; the same
defect gets the same answer in every format (an unreferenced vertex is the validation error of
`Mesh` for OFF, PLY and OBJ alike; ``repair=True`` drops it everywhere).

- PLY is read by plyfile, which checks every record against the header; what plyfile leaves
  unchecked (data after the last element) is checked here.
- OFF is checked record by record against its counts line here (trimesh's reader ignores what
  follows the promised records and splits polygons without looking at them); the format is a
  keyword, a counts line and two blocks of numbers, so the check reads the numbers too.
- OBJ is read by trimesh with ``maintain_order=True`` (all ``v`` records, in file order), after
  the checks trimesh leaves out (index 0, the number of vertices read).
- STL and every other format go through trimesh as they are.

Polygons with more than three corners are split into fans of triangles from their first corner
(as trimesh does), which is exact for convex polygons; a polygon whose fan folds over itself
(non-convex, or not planar enough to tell) is reported with a `MeshWarning`.
"""

from __future__ import annotations

import gzip
import io
import os
import re
import stat
import warnings
from pathlib import Path

import numpy as np

from .errors import MeshError, MeshWarning, first_indices
from .mesh import Mesh, clean_mesh

#: Formats trimesh reads as points only: no faces to validate.
_POINT_FORMATS = frozenset({"xyz"})

#: An OBJ face corner whose vertex index is 0 (OBJ counts from 1, or from -1 backwards).
_OBJ_NON_ASCII_RECORD = re.compile(rb"^[ \t]*(v|vt|vn|vp|f|l|p)[ \t][^\n#]*?[\x80-\xff]", re.M)
_OBJ_ZERO_INDEX = re.compile(rb"^[ \t]*f[ \t](?:[^\n]*?[ \t])?[+]?0+(?=[/ \t\r\n]|$)", re.MULTILINE)

#: An OBJ vertex record, and a face record with four or more corners.
_OBJ_VERTEX = re.compile(rb"^[ \t]*v[ \t]", re.MULTILINE)
_OBJ_POLYGON = re.compile(rb"^[ \t]*f(?:[ \t]+[^ \t\r\n]+){4,}[ \t]*\r?$", re.MULTILINE)
_OBJ_RELATIVE = re.compile(rb"^[ \t]*f[ \t][^\n]*?(?<=[ \t/])-[0-9]", re.MULTILINE)
_OBJ_SHORT_FACE = re.compile(rb"^[ \t]*f(?:[ \t]+[^ \t\r\n]+){0,2}[ \t]*\r?$", re.MULTILINE)

#: The keyword line of an ASCII OFF file: optional ST (texture), C (colour), N (normal) prefixes.
_OFF_KEYWORD = re.compile(r"^(?:ST)?C?N?OFF$")

_TEXT_FORMATS = frozenset({"off", "obj"})


def load_mesh(path, *, repair: bool = False) -> Mesh:
    """Read a triangle mesh file (OFF, OBJ, PLY, STL, ... ; ``.gz`` too).

    Parameters
    ----------
    path : str or os.PathLike
        The file. A ``.gz`` suffix is decompressed first; the format comes from the suffix before.
    repair : bool, default False
        Apply `clean_mesh` (merge coincident vertices, drop degenerate and duplicate faces and
        unreferenced vertices, orient the faces consistently) before validating, and warn with
        what it changed. Without it the arrays are validated as stored.

    Returns
    -------
    Mesh
        Its vertices are the file's vertex records, all of them, in file order; its faces are
        the file's faces in file order, polygons split into fans of triangles in place.

    Raises
    ------
    MeshError
        The path is missing, a folder or not a regular file (a FIFO, ``/dev/null``); the format
        is not a mesh format; the data is compressed or UTF-16 text under a plain suffix; the
        file disagrees with its own header (more or fewer vertex or face records than promised,
        data after them, a face with fewer than 3 indices or with another number of indices
        than its count); it holds no triangles; the mesh fails validation; or `path` is not a
        path, or `repair` not a bool.

    Warns
    -----
    MeshWarning
        Polygons whose fan of triangles overlaps itself (non-convex polygons), what
        ``repair=True`` changed, and the warnings of `Mesh`.
    """
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise MeshError(
            f"load_mesh: path must be a str or os.PathLike naming a mesh file, got "
            f"{type(path).__name__}"
        ) from None
    if not isinstance(repair, (bool, np.bool_)):
        raise MeshError(f"load_mesh: repair must be True or False, got {repair!r}")
    name = str(path)
    _check_regular_file(path, name)
    file_type, compressed = _file_type(path, name)
    try:
        data = path.read_bytes()
        if compressed:
            data = gzip.decompress(data)
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise MeshError(f"{name}: cannot read the file ({exc})") from None
    if not data.strip():
        raise MeshError(f"{name}: the file is empty")
    if data[:2] == b"\x1f\x8b":
        raise MeshError(
            f"{name}: the data is gzip-compressed although the name does not end in .gz; "
            f"rename it to {path.name}.gz or decompress it"
        )
    if file_type in _TEXT_FORMATS:
        data = _as_text(data, name, file_type)
    if file_type == "off":
        vertices, faces = _read_off(data, name)
    elif file_type == "ply":
        vertices, faces = _read_ply(data, name)
    elif file_type == "obj":
        vertices, faces = _read_obj(data, name)
    else:
        vertices, faces = _read_with_trimesh(data, name, file_type)
    if repair:
        vertices, faces, report = clean_mesh(vertices, faces)
        warnings.warn(f"{name}: repaired: {report}", MeshWarning, stacklevel=2)
    return Mesh(vertices, faces, name=name)


def _check_regular_file(path: Path, name: str) -> None:
    """A MeshError unless `path` is a regular file (never opens it: a FIFO would block)."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise MeshError(f"{name}: no such file") from None
    except OSError as exc:
        raise MeshError(f"{name}: cannot read the file ({exc.strerror or exc})") from None
    if stat.S_ISDIR(mode):
        raise MeshError(f"{name}: is a folder, not a mesh file; give the path of one file in it")
    if not stat.S_ISREG(mode):
        kind = (
            "a FIFO (named pipe)"
            if stat.S_ISFIFO(mode)
            else "a character device"
            if stat.S_ISCHR(mode)
            else "a block device"
            if stat.S_ISBLK(mode)
            else "a socket"
            if stat.S_ISSOCK(mode)
            else "not a regular file"
        )
        raise MeshError(
            f"{name}: is {kind}, not a regular file; give the path of a mesh file (a stream "
            "cannot be read: copy it to a file first)"
        )


def _file_type(path: Path, name: str) -> tuple[str, bool]:
    """The format (from the suffix, under a ``.gz``) and whether the data is compressed."""
    import trimesh

    suffixes = [s.lower() for s in path.suffixes]
    compressed = bool(suffixes) and suffixes[-1] == ".gz"
    format_suffixes = suffixes[:-1] if compressed else suffixes
    file_type = format_suffixes[-1].lstrip(".") if format_suffixes else ""
    if not file_type:
        raise MeshError(f"{name}: cannot tell the format without a file suffix (.off, .obj, ...)")
    formats = sorted(trimesh.exchange.load.mesh_formats() - _POINT_FORMATS)
    if file_type not in formats:
        raise MeshError(
            f"{name}: {file_type.upper()} is not a triangle-mesh format trimesh reads; convert the "
            f"file to one of {formats}"
        )
    return file_type, compressed


def _as_text(data: bytes, name: str, file_type: str) -> str:
    """The text of an OFF or OBJ file, or a MeshError for UTF-16 or binary data.

    UTF-8 is expected; bytes that are not UTF-8 (Latin-1 comments of old exporters) are read as
    Latin-1, which cannot change a number or a keyword (they are ASCII).
    """
    head = data[:4096]
    # UTF-16 text of ASCII characters has a NUL in every other byte (odd ones little-endian).
    wide = max(head[0::2].count(0), head[1::2].count(0)) > 0.3 * (len(head) // 2)
    if head[:2] in (b"\xff\xfe", b"\xfe\xff") or wide:
        raise MeshError(
            f"{name}: the data is UTF-16 text, not the ASCII an {file_type.upper()} file holds; "
            "save it as ASCII or UTF-8"
        )
    if b"\x00" in data:
        raise MeshError(
            f"{name}: the data is binary (it holds NUL bytes), not an ASCII {file_type.upper()} "
            "file"
        )
    if data[:3] == b"\xef\xbb\xbf":
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


# ---------------------------------------------------------------------------------------------
# OFF


def _read_off(text: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of an ASCII OFF file, every record checked against the counts.

    One record a line (blank lines and ``#`` comments aside). The tokens of the whole file are
    split at once and counted per line from the bytes, so that the check is vectorised; the
    lines are looked at one by one only to word an error message.
    """
    text = re.sub(r"#[^\n]*", "", text)
    if not text.isascii():
        # Python reads the digits of other scripts as numbers (float("\u0661") is 1.0): an OFF
        # file's records are ASCII, so any other character outside a comment is a defect.
        where = next(i for i, c in enumerate(text) if not c.isascii())
        raise MeshError(
            f"{name}: line {text.count(chr(10), 0, where) + 1}: the character {text[where]!r} "
            "is not ASCII; OFF records hold ASCII numbers only (comments may hold any text)"
        )
    codes = np.frombuffer(text.encode("ascii"), dtype=np.uint8)
    newline = codes == 10
    blank = np.isin(codes, (9, 10, 11, 12, 13, 32))
    starts_token = ~blank & np.concatenate([[True], blank[:-1]])
    line_of = np.cumsum(newline) - newline
    widths = np.bincount(line_of[starts_token], minlength=int(newline.sum()) + 1)
    record_lines = np.flatnonzero(widths)  # 0-based line of every record
    widths = widths[record_lines]
    tokens = text.split()
    if not tokens or not _OFF_KEYWORD.match(tokens[0]):
        first = tokens[0] if tokens else ""
        raise MeshError(
            f"{name}: not an OFF file: it must start with the keyword OFF (or COFF, NOFF, "
            f"STOFF, ...), got {first[:40]!r}"
        )
    if widths[0] > 1 and tokens[1].upper() == "BINARY":
        raise MeshError(f"{name}: binary OFF is not supported; export the mesh as ASCII OFF")
    # The counts follow the keyword on its line, or make the next record.
    if widths[0] > 1:
        counts_record, counts = 0, tokens[1 : widths[0]]
    elif widths.size > 1:
        counts_record, counts = 1, tokens[1 : 1 + widths[1]]
    else:
        raise MeshError(f"{name}: the OFF file ends before its counts line")
    counts_line = int(record_lines[counts_record]) + 1
    try:
        promised = [int(token) for token in counts]
    except ValueError:
        promised = []
    if len(promised) not in (2, 3) or min(promised) < 0:
        raise MeshError(
            f"{name}: line {counts_line}: the OFF counts line must be 'n_vertices n_faces "
            f"[n_edges]' (integers >= 0), got {' '.join(counts)!r}"
        )
    n_vertices, n_faces = promised[:2]
    body_widths = widths[counts_record + 1 :]
    body_lines = record_lines[counts_record + 1 :] + 1
    if body_widths.size != n_vertices + n_faces:
        found_vertices = min(body_widths.size, n_vertices)
        raise MeshError(
            f"{name}: the header (line {counts_line}) promises {n_vertices} vertices and "
            f"{n_faces} faces, i.e. {n_vertices + n_faces} records, but the file holds "
            f"{body_widths.size} ({found_vertices} vertices and "
            f"{body_widths.size - found_vertices} faces; a missing, extra or split line)"
        )
    first_token = int(widths[: counts_record + 1].sum())
    table = np.array(tokens[first_token:], dtype=object)
    record_start = np.concatenate([[0], np.cumsum(body_widths)[:-1]])

    vertex_widths, vertex_start = body_widths[:n_vertices], record_start[:n_vertices]
    short = np.flatnonzero(vertex_widths < 3)
    if short.size:
        raise MeshError(
            f"{name}: line {body_lines[short[0]]}: a vertex record needs x y z, got "
            f"{_record(table, vertex_start[short[0]], vertex_widths[short[0]])!r}"
        )
    try:
        vertices = table[vertex_start[:, None] + np.arange(3)].astype(np.float64)
    except ValueError:
        row = _first_failing(table[vertex_start[:, None] + np.arange(3)], np.float64)
        raise MeshError(
            f"{name}: line {body_lines[row]}: vertex coordinates must be numbers, got "
            f"{_record(table, vertex_start[row], vertex_widths[row])!r}"
        ) from None
    vertices = vertices.reshape(n_vertices, 3)

    face_widths, face_start = body_widths[n_vertices:], record_start[n_vertices:]
    face_lines = body_lines[n_vertices:]

    def defect(row):
        record = _record(table, face_start[row], face_widths[row])
        return MeshError(f"{name}: line {face_lines[row]}: {_face_defect(record.split())}")

    try:
        k = table[face_start].astype(np.int64)
    except ValueError:
        raise defect(_first_failing(table[face_start, None], np.int64)) from None
    # After the k indices a face may carry a colour: none, a colour-map index, RGB or RGBA.
    extra = face_widths - 1 - k
    bad = np.flatnonzero((k < 3) | (extra < 0) | (extra > 4) | (extra == 2))
    if bad.size:
        raise defect(bad[0])
    groups = {}
    for size in np.unique(k):  # a loop over polygon sizes, not over faces
        rows = np.flatnonzero(k == size)
        cells = table[face_start[rows, None] + 1 + np.arange(size)]
        try:
            groups[int(size)] = (rows, cells.astype(np.int64))
        except ValueError:
            raise defect(rows[_first_failing(cells, np.int64)]) from None
    return vertices, _triangulate(vertices, n_faces, groups, name)


def _record(table: np.ndarray, start: int, width: int) -> str:
    return " ".join(table[start : start + width])


def _first_failing(cells: np.ndarray, dtype) -> int:
    """The first row of a table of tokens that does not convert to `dtype`."""
    for row, tokens in enumerate(cells):
        try:
            tokens.astype(dtype)
        except ValueError:
            return row
    return 0


def _face_defect(tokens: list[str]) -> str:
    """What is wrong with the OFF face record `tokens`, for the message."""
    record = " ".join(tokens)
    try:
        k = int(tokens[0])
        [int(t) for t in tokens[1 : 1 + k]]
    except ValueError:
        return f"a face record is 'k i_1 ... i_k [colour]' with integer indices, got {record!r}"
    if k < 3:
        return f"a face needs at least 3 vertex indices, got {k} ({record!r})"
    return (
        f"the face count says {k} indices but the record holds {len(tokens) - 1} values "
        f"({record!r})"
    )


# ---------------------------------------------------------------------------------------------
# PLY


def _read_ply(data: bytes, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a PLY file (ASCII or binary, either endian) through plyfile."""
    import plyfile

    header_end = data.find(b"end_header")
    body = data[data.find(b"\n", header_end) + 1 :] if header_end >= 0 else b""
    declared = re.findall(rb"^element[ \t]+(\S+)[ \t]+(\d+)", data[:header_end], re.MULTILINE)
    counts = ", ".join(f"{int(n)} {e.decode('latin-1')}" for e, n in declared)
    total = sum(int(n) for _, n in declared)
    text = re.search(rb"^format[ \t]+ascii", data[:header_end], re.MULTILINE) is not None
    if header_end >= 0 and declared and text:
        # An ASCII PLY holds one record a line: count them against the header first.
        lines = sum(1 for line in body.splitlines() if line.strip())
        if lines != total:
            raise MeshError(
                f"{name}: the header declares {total} records ({counts}), but the file holds "
                f"{lines} data lines"
            )
    elif header_end >= 0 and declared:
        # A binary body needs at least its fixed-size fields: check before plyfile allocates
        # arrays of the declared sizes (a header promising 1e12 vertices would exhaust memory).
        needed = _ply_minimum_bytes(data[:header_end])
        if needed is not None and len(body) < needed:
            raise MeshError(
                f"{name}: the header declares {counts}, at least {needed:,} bytes of data, but "
                f"the file holds {len(body):,}"
            )
    try:
        ply = _read_ascii_ply(data[:header_end], body) if text and declared else None
        if ply is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # numpy's "no data" for empty lists
                ply = plyfile.PlyData.read(io.BytesIO(data), mmap=False)
    except (plyfile.PlyParseError, ValueError, TypeError, IndexError, EOFError, MemoryError) as exc:
        if header_end >= 0 and declared:
            raise MeshError(
                f"{name}: the header declares {counts}, but the data does not hold them "
                f"(plyfile: {exc})"
            ) from None
        raise MeshError(f"{name}: not a readable PLY mesh ({exc})") from None
    elements = {element.name: element for element in ply.elements}
    if "vertex" not in elements:
        raise MeshError(f"{name}: the PLY file has no 'vertex' element")
    vertex = elements["vertex"]
    missing = [axis for axis in "xyz" if axis not in vertex.data.dtype.names]
    if missing:
        raise MeshError(f"{name}: the PLY vertex element has no property {missing[0]!r}")
    if not ply.text:
        _check_ply_length(ply, body, name)
    vertices = np.column_stack([vertex.data[axis] for axis in "xyz"]).astype(np.float64)
    face = elements.get("face")
    if face is None or face.count == 0:
        raise MeshError(f"{name}: the file holds no triangles (no 'face' element)")
    lists = [p.name for p in face.properties if isinstance(p, plyfile.PlyListProperty)]
    key = next((k for k in ("vertex_indices", "vertex_index") if k in lists), None)
    if key is None:
        raise MeshError(
            f"{name}: the PLY face element has no 'vertex_indices' list (it has {lists})"
        )
    rows = face.data[key]
    lengths = np.fromiter((len(row) for row in rows), dtype=np.int64, count=len(rows))
    short = np.flatnonzero(lengths < 3)
    if short.size:
        raise MeshError(
            f"{name}: {short.size} faces have fewer than 3 vertex indices, at faces "
            f"{first_indices(short)} (first: {[int(i) for i in rows[short[0]]]}); the header "
            f"declares {counts}: a face record or a count is wrong"
        )
    if np.dtype(face.ply_property(key).val_dtype).kind not in "iu":
        raise MeshError(f"{name}: PLY face indices must be integers, got {rows[0].dtype}")
    groups = {}
    for size in np.unique(lengths):  # a loop over polygon sizes, not over faces
        which = np.flatnonzero(lengths == size)
        _add_group(groups, int(size), which, np.stack(rows[which]).astype(np.int64))
    return vertices, _triangulate(vertices, len(rows), groups, name)


#: The NumPy types of the PLY scalar types, by both of their names.
_PLY_TYPES = {
    **dict.fromkeys(("char", "int8"), "i1"),
    **dict.fromkeys(("uchar", "uint8"), "u1"),
    **dict.fromkeys(("short", "int16"), "i2"),
    **dict.fromkeys(("ushort", "uint16"), "u2"),
    **dict.fromkeys(("int", "int32"), "i4"),
    **dict.fromkeys(("uint", "uint32"), "u4"),
    **dict.fromkeys(("float", "float32"), "f4"),
    **dict.fromkeys(("double", "float64"), "f8"),
}
_PLY_INTEGER = rb"[-+]?[0-9]+"
_PLY_DECIMAL = rb"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"


def _read_ascii_ply(header: bytes, body: bytes):
    """The `plyfile.PlyData` of an ASCII PLY file, read a block at a time by NumPy, or None.

    plyfile reads ASCII one value at a time (seconds for a Stanford scan of 35,947 vertices).
    This reads the common layout into the same values: every element all scalar properties, or
    one list property of one length (triangles), the numbers plain decimals within their types
    (``np.float32(token)`` is the double nearest the token, rounded to float32, as here). Any
    other layout, and any defect, gives None: plyfile then reads the file and words the error.
    """
    import plyfile

    elements = []  # (name, count, [(property, type, list length type or None)])
    for line in header.decode("latin-1").splitlines()[1:]:
        words = line.split()
        if not words or words[0] in ("format", "comment", "obj_info"):
            continue
        if words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif elements and words[:1] == ["property"] and len(words) == 3:
            if words[1] not in _PLY_TYPES:
                return None
            elements[-1][2].append((words[2], _PLY_TYPES[words[1]], None))
        elif elements and words[:2] == ["property", "list"] and len(words) == 5:
            if not (words[2] in _PLY_TYPES and words[3] in _PLY_TYPES):
                return None
            if _PLY_TYPES[words[2]][0] not in "iu" or _PLY_TYPES[words[3]][0] not in "iu":
                return None
            elements[-1][2].append((words[4], _PLY_TYPES[words[3]], _PLY_TYPES[words[2]]))
        else:
            return None
    names = [name for name, _, _ in elements]
    if any(len({p[0] for p in props}) < len(props) for _, _, props in elements):
        return None  # a property named twice: plyfile words it
    lines = body.split(b"\n")
    if len(set(names)) < len(names) or not body.isascii():
        return None
    if len(lines) < sum(count for _, count, _ in elements):
        return None
    made, start = [], 0
    for name, count, properties in elements:
        block = b"\n".join(lines[start : start + count])
        start += count
        lists = [p for p in properties if p[2] is not None]
        if count == 0 or not properties or (lists and len(properties) > 1):
            return None
        if lists:
            (key, kind, length_kind), first = lists[0], block.split(maxsplit=1)[:1]
            n = int(first[0]) if first and first[0].isdigit() else 0
            if not 0 < n <= np.iinfo(length_kind).max:
                return None
            record = rb"[ \t]*%d(?:[ \t]+%s){%d}[ \t\r]*" % (n, _PLY_INTEGER, n)
            kinds = [kind] * n
        else:
            kinds = [kind for _, kind, _ in properties]
            numbers = [_PLY_DECIMAL if kind[0] == "f" else _PLY_INTEGER for kind in kinds]
            record = rb"[ \t]*" + rb"[ \t]+".join(numbers) + rb"[ \t\r]*"
        if re.fullmatch(rb"(?:%s\n)*%s" % (record, record), block) is None:
            return None
        table = np.array(block.split(), dtype=np.float64).reshape(count, -1)[:, -len(kinds) :]
        for column, kind in zip(table.T, kinds, strict=True):
            limits = np.finfo(kind) if kind[0] == "f" else np.iinfo(kind)
            if not (column.min() >= limits.min and column.max() <= limits.max):
                return None  # inf, or beyond its type: plyfile's answer
        if lists:
            data = np.empty(count, dtype=[(key, object)])
            data[key] = np.fromiter(table.astype(kind), dtype=object, count=count)
            types = {"len_types": {key: length_kind}, "val_types": {key: kind}}
            made.append(plyfile.PlyElement.describe(data, name, **types))
        else:
            data = np.empty(count, dtype=[(key, kind) for key, kind, _ in properties])
            for column, (key, kind, _) in zip(table.T, properties, strict=True):
                data[key] = column.astype(kind)
            made.append(plyfile.PlyElement.describe(data, name))
    return plyfile.PlyData(made, text=True)


#: Sizes of the PLY scalar types, by both of their names.
_PLY_SIZES = {
    **dict.fromkeys(("char", "uchar", "int8", "uint8"), 1),
    **dict.fromkeys(("short", "ushort", "int16", "uint16"), 2),
    **dict.fromkeys(("int", "uint", "int32", "uint32", "float", "float32"), 4),
    **dict.fromkeys(("double", "float64"), 8),
}


def _ply_minimum_bytes(header: bytes) -> int | None:
    """The fewest bytes a binary PLY body with this header can have (lists taken as empty).

    None when the header does not parse (plyfile then says why).
    """
    total, count = 0, 0
    for line in header.decode("latin-1").splitlines():
        words = line.split()
        if len(words) == 3 and words[0] == "element" and words[2].isdigit():
            total, count = total, int(words[2])
        elif len(words) >= 3 and words[0] == "property":
            size = _PLY_SIZES.get(words[2] if words[1] == "list" else words[1])
            if size is None:
                return None
            total += count * size
    return total


def _check_ply_length(ply, body: bytes, name: str) -> None:
    """A MeshError when binary PLY data goes on after the last element its header declares."""
    used = 0
    for element in ply.elements:
        for prop in element.properties:
            column = element.data[prop.name]
            if hasattr(prop, "len_dtype"):
                count_size = np.dtype(prop.len_dtype).itemsize
                value_size = np.dtype(prop.val_dtype).itemsize
                used += count_size * len(column) + value_size * sum(len(row) for row in column)
            else:
                used += column.dtype.itemsize * len(column)
    if used != len(body):
        raise MeshError(
            f"{name}: the header declares {_element_counts(ply)} in {used} bytes, but "
            f"{len(body) - used} more bytes follow them; the file is not the mesh its header "
            "describes"
        )


def _element_counts(ply) -> str:
    return ", ".join(f"{element.count} {element.name}" for element in ply.elements)


# ---------------------------------------------------------------------------------------------
# OBJ


def _read_obj(text: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (every ``v`` record, in order) and triangles of an OBJ file, through trimesh."""
    import trimesh

    data = text.encode("utf-8")
    # isascii is a scan in C; the pattern needs a byte above 0x7f, and costs a regex pass.
    match = None if data.isascii() else _OBJ_NON_ASCII_RECORD.search(data)
    if match:  # float("\u0661") is 1.0: only ASCII digits make a number of an OBJ record
        line = data.count(b"\n", 0, match.start()) + 1
        raise MeshError(
            f"{name}: line {line}: a {match.group(1).decode()!r} record holds a character that "
            "is not ASCII; OBJ coordinates and indices are ASCII numbers"
        )
    match = _OBJ_ZERO_INDEX.search(data)
    if match:
        line = data.count(b"\n", 0, match.start()) + 1
        raise MeshError(
            f"{name}: line {line} has a face with vertex index 0; OBJ indices count from 1 "
            "(or from -1 backwards, relative to the last vertex): fix the file's indices"
        )
    data = _absolute_obj_indices(data, name)
    match = _OBJ_SHORT_FACE.search(data)
    if match:  # trimesh drops these silently
        line = data.count(b"\n", 0, match.start()) + 1
        k = len(match.group().split()) - 1
        raise MeshError(
            f"{name}: line {line}: a face needs at least 3 vertex indices, got {k} "
            f"({match.group().decode('latin-1').strip()!r})"
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(
                io.BytesIO(data),
                file_type="obj",
                process=False,
                force="mesh",
                maintain_order=True,
                skip_materials=True,
            )
    except Exception as exc:  # trimesh raises many types for malformed files
        raise MeshError(f"{name}: not a readable OBJ mesh ({exc})") from None
    vertices = np.asarray(getattr(loaded, "vertices", np.empty((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", np.empty((0, 3))), dtype=np.int64)
    if faces.size == 0:
        raise MeshError(f"{name}: the file holds no triangles")
    n_records = len(_OBJ_VERTEX.findall(data))
    if vertices.shape[0] != n_records:
        raise MeshError(
            f"{name}: the file has {n_records} vertex records but {vertices.shape[0]} vertices "
            "were read (a malformed 'v' line?)"
        )
    _warn_folded_obj_polygons(vertices, data, name)
    return vertices, faces


def _absolute_obj_indices(data: bytes, name: str) -> bytes:
    """`data` with every relative (negative) OBJ index made absolute.

    OBJ's index -1 is the vertex (texture coordinate, normal) most recently defined *above the
    face*; trimesh counts it from the end of the file instead, which is wrong as soon as vertex
    records follow a face. Only files with relative indices take this pass over their lines.
    """
    if not _OBJ_RELATIVE.search(data):
        return data
    counts = {b"v": 0, b"vt": 0, b"vn": 0}
    lines = data.split(b"\n")
    for number, line in enumerate(lines):
        words = line.split()
        if not words:
            continue
        if words[0] in counts:
            counts[words[0]] += 1
        elif words[0] == b"f" and b"-" in line:
            corners = []
            for token in words[1:]:
                parts = token.split(b"/")
                for i, kind in enumerate((b"v", b"vt", b"vn")[: len(parts)]):
                    if parts[i].startswith(b"-"):
                        try:
                            absolute = counts[kind] + 1 + int(parts[i])
                        except ValueError:
                            absolute = 0
                        if absolute < 1:
                            raise MeshError(
                                f"{name}: line {number + 1}: the relative index "
                                f"{parts[i].decode('latin-1')} reaches before the first "
                                f"{kind.decode()} record ({counts[kind]} defined above the face)"
                            )
                        parts[i] = str(absolute).encode()
                corners.append(b"/".join(parts))
            lines[number] = b"f " + b" ".join(corners)
    return b"\n".join(lines)


def _warn_folded_obj_polygons(vertices: np.ndarray, data: bytes, name: str) -> None:
    """Check the fans of the OBJ polygons with four or more corners, as `_triangulate` does.

    Only the polygon lines are read (a triangle has no fan to fold): they are rare, and files
    of triangles never enter the loop.
    """
    lines, polygons = [], []
    for match in _OBJ_POLYGON.finditer(data):
        polygons.append([int(token.split(b"/")[0]) - 1 for token in match.group().split()[1:]])
        lines.append(data.count(b"\n", 0, match.start()) + 1)
    sizes = np.array([len(p) for p in polygons], dtype=np.int64)
    groups = {}
    for size in np.unique(sizes):
        which = np.flatnonzero(sizes == size)
        _add_group(groups, int(size), which, np.array([polygons[i] for i in which]))
    _triangulate(vertices, len(polygons), groups, name, labels=np.array(lines), unit="lines")


# ---------------------------------------------------------------------------------------------
# Everything else: trimesh


def _read_with_trimesh(data: bytes, name: str, file_type: str):
    import trimesh

    if file_type == "stl" and data[:84].lstrip().startswith(b"solid") and _stl_defect(data):
        _check_ascii_stl(data, name)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(
                io.BytesIO(data), file_type=file_type, process=False, force="mesh"
            )
    except Exception as exc:  # trimesh raises many types for malformed files
        if file_type == "stl":
            defect = _stl_defect(data) or f"not a readable STL mesh ({exc})"
            raise MeshError(f"{name}: {defect}") from None
        raise MeshError(f"{name}: not a readable {file_type.upper()} mesh ({exc})") from None
    vertices = np.asarray(getattr(loaded, "vertices", np.empty((0, 3))))
    faces = np.asarray(getattr(loaded, "faces", np.empty((0, 3))))
    if vertices.size == 0 or faces.size == 0:
        defect = _stl_defect(data) if file_type == "stl" else None
        raise MeshError(f"{name}: {defect or 'the file holds no triangles'}")
    if file_type == "stl" and not data[:84].lstrip().startswith(b"solid"):
        defect = _stl_defect(data)
        if defect:
            raise MeshError(f"{name}: {defect}")
    return vertices, faces


#: The keywords of an ASCII STL, one letter each: its grammar is then one regular expression.
_STL_KEYWORDS = re.compile(
    rb"^[ \t]*(endsolid|solid|endfacet|facet|outer|vertex|endloop)\b", re.MULTILINE
)
_STL_LETTERS = {b"solid": "S", b"facet": "f", b"outer": "o", b"vertex": "v", b"endloop": "l"}
_STL_LETTERS.update({b"endfacet": "e", b"endsolid": "E"})
_STL_PREFIX = re.compile(r"(?:S(?:fovvvle)*E)*S?(?:fovvvle)*")


def _check_ascii_stl(data: bytes, name: str) -> None:
    """A MeshError unless every facet of an ASCII STL has its loop of exactly three vertices.

    trimesh reads what it can of a malformed ASCII STL (a facet with a vertex line missing or
    doubled shifts every later corner); this checks the keyword sequence against the grammar
    ``(solid (facet outer vertex vertex vertex endloop endfacet)* endsolid)+`` first.
    """
    matches = list(_STL_KEYWORDS.finditer(data))
    letters = "".join(_STL_LETTERS[m.group(1)] for m in matches)
    if re.fullmatch(r"(?:S(?:fovvvle)*E)+", letters):
        return
    broken = _STL_PREFIX.match(letters).end()
    facets = letters[:broken].count("f")
    if broken < len(matches):
        line = data.count(b"\n", 0, matches[broken].start()) + 1
        defect = (
            f"the {matches[broken].group(1).decode()!r} at line {line} starts a record that is "
            "not 'facet normal', 'outer loop', three 'vertex x y z', 'endloop', 'endfacet' (a "
            "line missing or doubled)"
        )
    else:
        defect = "the file ends inside a facet or without 'endsolid' (it is cut)"
    raise MeshError(f"{name}: not a readable ASCII STL: after {facets} complete facets, {defect}")


def _stl_defect(data: bytes) -> str | None:
    """Why `data` is neither a binary nor an ASCII STL, for the error message.

    None when `data` is a well-formed binary STL (its size matches its header's triangle count).
    """
    if data[:84].lstrip().startswith(b"solid") and b"facet" in data:
        return (
            "not a readable ASCII STL mesh (expected 'solid', then 'facet normal', 'outer loop' "
            "and three 'vertex x y z' lines a triangle)"
        )
    if len(data) < 84:
        return f"not a readable STL mesh: {len(data)} bytes, shorter than the 84-byte binary header"
    announced = int.from_bytes(data[80:84], "little")
    if len(data) == 84 + 50 * announced:
        return None
    return (
        f"not a readable binary STL mesh: its header announces {announced} triangles, i.e. "
        f"{84 + 50 * announced} bytes, but the file has {len(data)}; the file is truncated or not "
        "an STL"
    )


# ---------------------------------------------------------------------------------------------
# Polygons


def _add_group(groups: dict, size: int, which: np.ndarray, corners: np.ndarray) -> None:
    """Add polygons of `size` corners (records `which`, corner table `corners`) to `groups`."""
    if size in groups:
        old_which, old_corners = groups[size]
        which = np.concatenate([old_which, which])
        corners = np.concatenate([old_corners, corners])
    groups[size] = (which, corners)


def _triangulate(
    vertices: np.ndarray,
    n_polygons: int,
    groups: dict,
    name: str,
    *,
    labels: np.ndarray | None = None,
    unit: str = "faces",
) -> np.ndarray:
    """Split each polygon into the fan of triangles from its first corner, in file order.

    `groups` maps a polygon size to the polygons of that size: their record numbers (0-based,
    in file order, together 0 .. n_polygons - 1) and their corner table. The fan of a convex
    planar polygon covers it exactly. A fan triangle turning against the polygon's Newell normal
    (Newell, 1972; Sutherland, Sproull and Schumacker, 1974) folds over its neighbours: the
    polygon is not convex (or too far from planar for its fan to be right), and a warning names
    it (by `labels` of the records in `unit`, default their 0-based face numbers).
    """
    if set(groups) == {3}:
        which, corners = groups[3]
        faces = np.empty((n_polygons, 3), dtype=np.int64)
        faces[which] = corners
        return faces
    sizes = np.zeros(n_polygons, dtype=np.int64)
    for size, (which, _) in groups.items():
        sizes[which] = size
    first_triangle = np.concatenate([[0], np.cumsum(sizes - 2)[:-1]])
    faces = np.empty((int((sizes - 2).sum()), 3), dtype=np.int64)
    folded = []
    n = vertices.shape[0]
    for size, (which, corners) in sorted(groups.items()):  # a loop over sizes, not polygons
        j = np.arange(1, size - 1)
        fan = np.stack(
            [np.repeat(corners[:, :1], size - 2, axis=1), corners[:, j], corners[:, j + 1]], axis=2
        )
        rows = first_triangle[which][:, None] + np.arange(size - 2)
        faces[rows.ravel()] = fan.reshape(-1, 3)
        if size > 3 and corners.size and corners.min() >= 0 and corners.max() < n:
            p = vertices[corners]
            newell = np.cross(p, np.roll(p, -1, axis=1)).sum(axis=1)
            q = vertices[fan]
            turn = np.cross(q[:, :, 1] - q[:, :, 0], q[:, :, 2] - q[:, :, 0])
            against = np.einsum("ptk,pk->pt", turn, newell) <= 0
            folded.append(which[against.any(axis=1)])
    folded = np.sort(np.concatenate(folded)) if folded else np.empty(0, dtype=np.int64)
    if folded.size:
        named = labels[folded] if labels is not None else folded
        warnings.warn(
            f"{name}: {folded.size} polygons are not convex (or not planar), at {unit} "
            f"{first_indices(named)}: their fans of triangles overlap; triangulate them in the "
            "exporting program",
            MeshWarning,
            stacklevel=4,
        )
    return faces
