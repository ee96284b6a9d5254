"""Hostile-input audit of nodalgraph's public entry points (issue 22).

One command generates about ``--n`` hostile and careless inputs, deterministically from ``--seed``,
runs each in a worker process and classifies what happened::

    python benchmarks/audit_inputs.py --n 2000 --out /work/audit/latest.md

writes the Markdown report (a table per category and the findings by owning module) and
``latest.json`` beside it (every case: its input, the outcome and the message). One case again,
in this process, with its traceback::

    python benchmarks/audit_inputs.py --n 2000 --case 123

Outcomes:

* **clear error**: an ``ng.NodalGraphError`` subclass whose message names the argument or file
  (for the read-only checks: numpy's "read-only" ``ValueError``, or a frozen dataclass refusing
  the assignment);
* **valid result**: a value that passes the case's check, which compares with an independent
  reference where one exists (a strict parse of the file written here, the unscaled problem, a
  brute-force metric, ``scipy.linalg.eigh``);
* **refused valid**: an ``ng`` error for an input that has a valid answer;
* **crash**: the worker process died by a signal (a worker runs one case at a time, so the case
  is known without re-running a batch);
* **hang**: the case did not finish within its timeout (the worker is killed and restarted);
* **leaked**: any other exception type, or an ``ng`` error whose message names none of the
  arguments or files involved, or says something false ("no such file" for a FIFO);
* **silently wrong**: a result that disagrees with the reference or an invariant, or an input
  accepted that has no valid answer.

Issue 23's API has six more categories, run after the issue-22 ones (whose cases and ids they leave
unchanged; they add about half again to ``--n``): ``graphs`` (decomposition graphs, sequences,
their JSON hand-edited and hostile, the picture; random functions on closed, open, two-component
and P2/P3 meshes against the partition of the area and the bipartite sign rule), ``critical``
(random functions with and without ties against Banchoff's identity, the renumbering and the
negation of f), ``descriptors`` (every kind's parameters, hand-edited ``to_dict`` data, distances,
and invariance to renumbering, rigid motion with scaling and eigenvector signs), ``retrieval``
(random distance matrices with ties, infinities, singletons and relabelled classes against a
brute-force evaluation of the PSB definitions), ``retrieval tools`` (evaluate, its plots and
report, build_index and Index on broken files) and ``read-only (issue 23)``.

Issue 24's API has four more, run last: ``retrieval query`` (``retrieval.query``, ``Searcher``
with every argument, ``Searcher.from_descriptors``, ``QueryResult.write_json``; oracles: a fusion of
one kind ranks as the kind, an indexed file is its own model at distance 0, ``include_query``,
``k`` beyond the collection returns every other model, approximate equals exact on six models),
``ann files`` (the graph and sidecar of ``<index>.ann/`` truncated, random, missing, a folder,
nested 100,000 deep, and replaced by a *consistent* crafted pair of other vectors, width, metric
or type, or a vector length of 2**50; a stale graph; two processes querying approximately while
the index is rebuilt; each against the result before the change), ``retrieval cli``
(``nodalgraph-retrieval`` and ``python -m retrieval`` in subprocesses: every subcommand with
missing, extra and invalid arguments, foreign and random files, file names and labels of SQL,
markup, quotes and line breaks; ``index`` interrupted by SIGINT at six moments and resumed
against an uninterrupted run; the same query, exact and approximate, in two processes to the
byte) and ``retrieval cluster`` (``build_index(scheduler=...)`` with bad addresses, a closed
``Client``, ``jobs`` beside it).

The thirteenth session's API has three more, after those: ``mutual proximity``
(``retrieval.mutual_proximity``, ``hubness.spread`` and ``mutual_proximity_distances`` on matrices
scaled by 1e300 to 5e-324, of every dtype, 0 x 0 to 40 x 40, equal, duplicate, NaN, infinite,
asymmetric by an ulp, masked, sparse, and a 2,500 x 2,500 one under ``tracemalloc``; oracle: the
definition in Python floats, ``math.erfc``, of the unscaled matrix), ``mutual proximity
queries`` (``Searcher``, ``query`` and ``from_descriptors`` with ``mutual_proximity``: a query by
id against the row of the definition over the index's matrix, weights of 1e300, 1e-300 and
1e308, collections of one to three models and identical descriptors, tiny candidate counts;
``query --mutual-proximity`` and ``evaluate --mutual-proximity`` under ``PYTHONWARNINGS=error``;
the same query in two processes) and ``graphs v2`` (the same-sign contacts of the Dirichlet
6 x 6 square's G_7 and G_8 in hostile JSON documents of versions 1 and 2, the picture and the
nodal descriptors of those graphs).

The references are deliberately independent of the library: the files are written here from known
arrays and parsed back by strict readers of exactly the subset written (``_ref_off``, ...), the
metrics are recomputed by brute force over all pairs of faces, the eigenvalues by dense LAPACK on
the operator's matrices. What a file or array *means* (is it a valid mesh?) is decided by building
``ng.Mesh`` from the reference arrays, so the file cases test the readers and the array cases test
the validation.
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import os
import re
import resource
import selectors
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
import zlib
from pathlib import Path

import numpy as np

#: Who fixes what (issue 22's helpers): category of a case -> owning module.
OWNERS = {
    "files": "mesh",
    "real files": "mesh",
    "mesh arrays": "mesh",
    "shapes and sizes": "mesh",
    "laplacian": "cli",
    "eigensolve": "eigen",
    "nodal": "nodal",
    "metrics": "studies",
    "render": "studies",
    "studies": "studies",
    "read-only": "by attribute",
    "command lines": "cli",
    "graphs": "graphs",
    "critical": "critical",
    "descriptors": "descriptors",
    "retrieval": "retrieval.metrics",
    "retrieval tools": "retrieval.index / evaluate",
    "read-only (issue 23)": "by attribute",
    "retrieval query": "retrieval.query",
    "ann files": "retrieval.query",
    "retrieval cli": "retrieval.cli",
    "retrieval cluster": "retrieval.index",
    "mutual proximity": "retrieval.hubness",
    "mutual proximity queries": "retrieval.query",
    "graphs v2": "graphs",
}

#: Share of the cases each category gets.
SHARES = {
    "files": 0.30,
    "real files": 0.04,
    "mesh arrays": 0.075,
    "shapes and sizes": 0.035,
    "laplacian": 0.07,
    "eigensolve": 0.15,
    "nodal": 0.15,
    "metrics": 0.10,
    "render": 0.028,
    "studies": 0.027,
    "read-only": 0.045,
    "command lines": 0.022,
    # Issue 23 (after "files", on top of --n: the issue-22 cases stay the same).
    "graphs": 0.15,
    "critical": 0.12,
    "descriptors": 0.09,
    "retrieval": 0.15,
    "retrieval tools": 0.06,
    "read-only (issue 23)": 0.03,
    # Issue 24 (last, on top of --n; at --n 2000 each takes its whole table).
    "retrieval query": 0.11,
    "ann files": 0.0125,
    "retrieval cli": 0.06,
    "retrieval cluster": 0.007,
    # The thirteenth session (last, on top of --n; at --n 2000 each takes its whole table).
    "mutual proximity": 0.045,
    "mutual proximity queries": 0.03,
    "graphs v2": 0.03,
}

RESULTS = ("error", "valid", "refused", "crash", "hang", "leaked", "wrong")
COLUMNS = {
    "error": "clear error",
    "valid": "valid result",
    "refused": "refused valid",
    "crash": "crash",
    "hang": "hang",
    "leaked": "leaked",
    "wrong": "silently wrong",
}

DEFAULT_TIMEOUT = 30.0
DEFAULT_MEMORY = 3 << 30

# =============================================================================================
# Evaluation helpers (used in the workers).


def _short(text, limit: int = 160) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _named(name: str, message: str) -> bool:
    """Whether `name` (or its singular or plural) occurs in `message` as a word."""
    forms = {name, name.removesuffix("s"), name + "s"} - {""}
    for form in forms:
        pattern = r"(?<![A-Za-z0-9_])" + re.escape(form) + r"(?![A-Za-z0-9_])"
        if re.search(pattern, message, re.IGNORECASE):
            return True
    return False


def _describe(value) -> str:
    name = type(value).__name__
    if isinstance(value, np.ndarray):
        return f"ndarray {value.dtype} {value.shape}"
    if isinstance(value, (float, int, np.number)):
        return f"{name} {value!r}"
    text = repr(value)
    return _short(text if len(text) < 100 else name, 100)


class Judge:
    """Runs one call and classifies it (the worker's view of a case)."""

    def __init__(self, ng):
        self.ng = ng

    def error_outcome(self, exc, names, expect, forbid=None, error_types=None):
        message = str(exc)
        kind = type(exc).__name__
        if error_types is not None:
            clear = isinstance(exc, error_types)
        else:
            clear = isinstance(exc, self.ng.NodalGraphError)
        if not clear:
            return "leaked", f"{kind}: {_short(message)}"
        if forbid and re.search(forbid, message, re.IGNORECASE):
            return "leaked", f"misleading {kind}: {_short(message)}"
        if names and not any(_named(n, message) for n in names):
            return "leaked", f"{kind} naming none of {list(names)}: {_short(message)}"
        if expect == "valid":
            return "refused", f"{kind}: {_short(message)}"
        return "error", f"{kind}: {_short(message)}"

    def __call__(self, fn, names=(), expect="either", check=None, forbid=None, error_types=None):
        """`expect`: "error" (no valid answer), "valid" (must return) or "either"."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                value = fn()
            except Exception as exc:  # noqa: BLE001 - classifying every exception is the point
                return self.error_outcome(exc, names, expect, forbid, error_types)
            except SystemExit as exc:
                return "leaked", f"SystemExit({exc.code!r}) from a library call"
        if expect == "error":
            return "wrong", f"accepted: returned {_describe(value)}"
        if check is not None:
            try:
                problem = check(value, caught)
            except Exception as exc:  # noqa: BLE001 - a result the check cannot even inspect
                problem = f"result unusable: {type(exc).__name__}: {_short(exc)}"
            if problem:
                return "wrong", problem
        return "valid", f"returned {_describe(value)}"


def _close(a, b, rtol=1e-9, atol=0.0) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= atol + rtol * np.abs(b)))


# =============================================================================================
# Base geometry, written here (independent of the library).


def _icosahedron():
    p = (1.0 + 5.0**0.5) / 2.0
    v = np.array(
        [
            [-1, p, 0],
            [1, p, 0],
            [-1, -p, 0],
            [1, -p, 0],
            [0, -1, p],
            [0, 1, p],
            [0, -1, -p],
            [0, 1, -p],
            [p, 0, -1],
            [p, 0, 1],
            [-p, 0, -1],
            [-p, 0, 1],
        ],
        dtype=float,
    )
    v /= np.linalg.norm(v, axis=1)[:, None]
    f = [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ]  # fmt: skip
    return v, [list(x) for x in f]


def _grid(n: int = 3):
    """An n x n square grid of the unit square, two triangles a cell: an open disk."""
    xs = np.linspace(0.0, 1.0, n + 1)
    v = np.array([[x, y, 0.0] for y in xs for x in xs])
    faces = []
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            b, c, d = a + 1, a + n + 1, a + n + 2
            faces += [[a, b, d], [a, d, c]]
    return v, faces


def _cube_quads():
    v = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        dtype=float,
    )
    quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return v, quads


def _l_polygon(start: int):
    """The L-shaped hexagon as one polygon, its corners rotated to start at corner `start`."""
    corners = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]
    v = np.array([[x, y, 0.0] for x, y in corners])
    order = [(start + i) % 6 for i in range(6)]
    return v, [order]


def _dart(start: int):
    """A non-convex quad (reflex corner 3) and two triangles closing it to a disk."""
    v = np.array([[0, 0, 0], [2, 1, 0], [0, 2, 0], [0.5, 1, 0], [3, 3, 0]], dtype=float)
    quad = [(start + i) % 4 for i in range(4)]
    return v, [quad, [1, 4, 2]]


BASES = {
    "ico": _icosahedron,
    "grid": _grid,
    "cube": _cube_quads,
}


def _fan(polys):
    return [[p[0], p[i], p[i + 1]] for p in polys for i in range(1, len(p) - 1)]


def _planar(v, p) -> bool:
    pts = v[p]
    normal = np.zeros(3)
    for i in range(len(p)):
        normal += np.cross(pts[i], pts[(i + 1) % len(p)])
    size = np.linalg.norm(normal)
    if size == 0:
        return False
    heights = (pts - pts[0]) @ (normal / size)
    return bool(np.abs(heights).max() <= 1e-9 * np.ptp(pts, axis=0).max())


def _polygon_area(v, p) -> float:
    pts = v[p]
    total = np.zeros(3)
    for i in range(len(p)):
        total += np.cross(pts[i], pts[(i + 1) % len(p)])
    return 0.5 * float(np.linalg.norm(total))


# =============================================================================================
# Writers of the subset of each format the audit uses.


def _num(x: float) -> str:
    return repr(float(x))


def write_off(v, polys, style) -> bytes:
    sep = "\t" if style.get("tabs") else " "
    trail = "  " if style.get("trailing") else ""
    lines = ["OFF"]
    if style.get("comments"):
        lines += ["# exported by the audit", "#"]
    lines.append(f"{len(v)} {len(polys)} 0")
    if style.get("blank"):
        lines.append("")
    lines += [sep.join(_num(x) for x in row) + trail for row in v]
    if style.get("blank"):
        lines.append("")
    lines += [sep.join(str(x) for x in [len(p), *p]) + trail for p in polys]
    if style.get("comments"):
        lines.append("# end")
    return _join(lines, style)


def _join(lines, style) -> bytes:
    newline = "\r\n" if style.get("crlf") else "\n"
    return (newline.join(lines) + newline).encode()


def write_obj(v, polys, style) -> bytes:
    lines = []
    if style.get("comments"):
        lines += ["# exported by the audit", "mtllib audit.mtl"]
    if style.get("groups"):
        lines += ["o part", "g part"]
    lines += ["v " + " ".join(_num(x) for x in row) for row in v]
    corner = "{0}"
    if style.get("normals"):
        lines += ["vn 0.0 0.0 1.0"] * len(v)
        corner = "{0}//{0}"
    if style.get("texcoords"):
        lines += ["vt 0.5 0.5"] * len(v)
        corner = "{0}/{0}/{0}" if style.get("normals") else "{0}/{0}"
    if style.get("groups"):
        lines += ["usemtl default", "s off"]
    n = len(v)
    for p in polys:
        ids = [i - n if style.get("negative") else i + 1 for i in p]
        lines.append("f " + " ".join(corner.format(i) for i in ids))
    if style.get("blank"):
        lines.insert(len(lines) // 2, "")
    return _join(lines, style)


def _ply_header(fmt, nv, nf, style, vertex_type="double"):
    lines = ["ply", f"format {fmt} 1.0"]
    if style.get("comments"):
        lines += ["comment exported by the audit", "obj_info audit"]
    lines += [f"element vertex {nv}"] + [f"property {vertex_type} {c}" for c in "xyz"]
    if style.get("extra_props"):
        lines += [f"property float n{c}" for c in "xyz"]
        lines += [f"property uchar {c}" for c in ("red", "green", "blue")]
    lines += [f"element face {nf}", "property list uchar int vertex_indices"]
    if style.get("extra_element"):
        lines += ["element material 1", "property uchar kind"]
    lines.append("end_header")
    return lines


def write_ply_ascii(v, polys, style) -> bytes:
    lines = _ply_header("ascii", len(v), len(polys), style)
    extra = " 0.0 0.0 1.0 200 100 50" if style.get("extra_props") else ""
    lines += [" ".join(_num(x) for x in row) + extra for row in v]
    lines += [" ".join(str(x) for x in [len(p), *p]) for p in polys]
    if style.get("extra_element"):
        lines.append("7")
    return _join(lines, style)


def write_ply_binary(v, polys, style, big: bool) -> bytes:
    fmt = "binary_big_endian" if big else "binary_little_endian"
    single = bool(style.get("float32"))
    header = _ply_header(fmt, len(v), len(polys), style, "float" if single else "double")
    order = ">" if big else "<"
    body = bytearray()
    for row in v:
        body += struct.pack(order + ("3f" if single else "3d"), *row)
        if style.get("extra_props"):
            body += struct.pack(order + "3f3B", 0.0, 0.0, 1.0, 200, 100, 50)
    for p in polys:
        body += struct.pack(order + "B" + "i" * len(p), len(p), *p)
    if style.get("extra_element"):
        body += struct.pack("B", 7)
    return ("\n".join(header) + "\n").encode() + bytes(body)


def write_stl_ascii(v, polys, style) -> bytes:
    lines = ["solid audit" if style.get("comments") else "solid"]
    for tri in _fan(polys):
        lines += ["facet normal 0 0 0", "  outer loop"]
        lines += ["    vertex " + " ".join(_num(x) for x in v[i]) for i in tri]
        lines += ["  endloop", "endfacet"]
    lines.append("endsolid audit" if style.get("comments") else "endsolid")
    return _join(lines, style)


def write_stl_binary(v, polys, style) -> bytes:
    tris = _fan(polys)
    data = bytearray(b"binary STL written by the audit".ljust(80, b" "))
    data += struct.pack("<I", len(tris))
    for tri in tris:
        data += struct.pack("<3f", 0.0, 0.0, 0.0)
        for i in tri:
            data += struct.pack("<3f", *v[i])
        data += struct.pack("<H", 0)
    return bytes(data)


FORMATS = {
    "off": (".off", write_off),
    "obj": (".obj", write_obj),
    "ply_ascii": (".ply", write_ply_ascii),
    "ply_le": (".ply", lambda v, p, s: write_ply_binary(v, p, s, big=False)),
    "ply_be": (".ply", lambda v, p, s: write_ply_binary(v, p, s, big=True)),
    "stl_ascii": (".stl", write_stl_ascii),
    "stl_bin": (".stl", write_stl_binary),
}
TEXT_FORMATS = ("off", "obj", "ply_ascii", "stl_ascii")

# =============================================================================================
# Strict reference readers of that subset. Each returns (vertices, polygons, lenient) or raises
# _RefError; `lenient` marks files a strict reader may refuse and a lenient one may read (then
# either a clear error or exactly the lenient reading is right).


class _RefError(Exception):
    pass


_FLOAT = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
_INT = re.compile(r"[+-]?\d+", re.ASCII)


def _float(token) -> float:
    if not _FLOAT.fullmatch(token):
        raise _RefError(f"not a number: {token!r}")
    return float(token)


def _int(token) -> int:
    if not _INT.fullmatch(token):
        raise _RefError(f"not an integer: {token!r}")
    return int(token)


def _text_lines(data: bytes):
    text = data.decode("utf-8", errors="surrogateescape")
    lenient = "\r" in text.replace("\r\n", "")
    return text.splitlines(), lenient


def _ref_off(data: bytes):
    raw, lenient = _text_lines(data)
    rows = [line.split("#", 1)[0].split() for line in raw]
    rows = [r for r in rows if r]
    if not rows or rows[0][0] != "OFF":
        raise _RefError("no OFF keyword")
    counts = rows[0][1:] or (rows[1] if len(rows) > 1 else [])
    body = rows[1:] if rows[0][1:] else rows[2:]
    if len(counts) != 3:
        raise _RefError("counts")
    nv, nf, _ = (_int(t) for t in counts)
    if nv < 0 or nf < 0 or len(body) != nv + nf:
        raise _RefError(f"{len(body)} records for {nv} + {nf}")
    v = []
    for r in body[:nv]:
        if len(r) < 3:
            raise _RefError("short vertex")
        if len(r) > 3:
            lenient = True
        v.append([_float(t) for t in r[:3]])
    polys = []
    for r in body[nv:]:
        c = _int(r[0])
        if c < 3 or len(r) < c + 1:
            raise _RefError("short face")
        if len(r) > c + 1:
            [_int(t) for t in r[c + 1 :]]  # colours: integers (or floats) after the indices
        p = [_int(t) for t in r[1 : c + 1]]
        if min(p) < 0 or max(p) >= nv:
            raise _RefError("index out of range")
        polys.append(p)
    return np.array(v, dtype=float).reshape(-1, 3), polys, lenient


_OBJ_IGNORED = {"vn", "vt", "o", "g", "s", "usemtl", "mtllib", "l", "vp"}


def _ref_obj(data: bytes):
    raw, lenient = _text_lines(data)
    v, polys = [], []
    for line in raw:
        r = line.split("#", 1)[0].split()
        if not r:
            continue
        key = r[0]
        if key == "v":
            if len(r) < 4:
                raise _RefError("short vertex")
            if len(r) > 4:
                lenient = True
            v.append([_float(t) for t in r[1:4]])
        elif key == "f":
            if len(r) < 4:
                raise _RefError("short face")
            p = []
            for corner in r[1:]:
                parts = corner.split("/")
                if len(parts) > 3 or (len(parts) > 1 and parts[0] == ""):
                    raise _RefError("bad corner")
                i = _int(parts[0])
                if i == 0:
                    raise _RefError("index 0")
                j = i - 1 if i > 0 else len(v) + i
                if j < 0:
                    raise _RefError("relative index before the first vertex")
                if j >= len(v):
                    lenient = True  # refers to a vertex defined later: readers differ
                p.append(j)
            polys.append(p)
        elif key in ("vn", "vt"):
            try:
                [_float(t) for t in r[1:]]
            except _RefError:
                lenient = True  # a malformed normal or texture coordinate: refusing it is fine
        elif key not in _OBJ_IGNORED:
            lenient = True  # an unknown statement: readers skip it or refuse it
    if not polys:
        raise _RefError("no faces")
    if max(max(p) for p in polys) >= len(v):
        raise _RefError("index out of range")
    return np.array(v, dtype=float).reshape(-1, 3), polys, lenient


_PLY_TYPES = {
    "char": "b",
    "int8": "b",
    "uchar": "B",
    "uint8": "B",
    "short": "h",
    "int16": "h",
    "ushort": "H",
    "uint16": "H",
    "int": "i",
    "int32": "i",
    "uint": "I",
    "uint32": "I",
    "float": "f",
    "float32": "f",
    "double": "d",
    "float64": "d",
}


def _ref_ply_header(data: bytes):
    end = data.find(b"end_header")
    if end < 0:
        raise _RefError("no end_header")
    stop = data.find(b"\n", end)
    if stop < 0:
        raise _RefError("header not terminated")
    head = data[:end].decode("ascii", errors="replace").replace("\r\n", "\n").split("\n")
    if data[end + 10 : stop].strip(b"\r"):
        raise _RefError("junk after end_header")
    if head[0].strip() != "ply":
        raise _RefError("no ply magic")
    fmt, elements = None, []
    for line in head[1:]:
        t = line.split()
        if not t or t[0] in ("comment", "obj_info"):
            continue
        if t[0] == "format":
            if len(t) != 3 or t[2] != "1.0":
                raise _RefError("format")
            fmt = t[1]
        elif t[0] == "element":
            if len(t) != 3:
                raise _RefError("element")
            count = _int(t[2])
            if count < 0:
                raise _RefError("negative count")
            elements.append((t[1], count, []))
        elif t[0] == "property":
            if not elements:
                raise _RefError("property before element")
            if len(t) == 3 and t[1] in _PLY_TYPES:
                elements[-1][2].append((t[2], None, _PLY_TYPES[t[1]]))
            elif len(t) == 5 and t[1] == "list" and t[2] in _PLY_TYPES and t[3] in _PLY_TYPES:
                elements[-1][2].append((t[4], _PLY_TYPES[t[2]], _PLY_TYPES[t[3]]))
            else:
                raise _RefError("property")
        else:
            raise _RefError(f"header line {line!r}")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise _RefError("format")
    return fmt, elements, stop + 1


def _ply_mesh(records):
    if "vertex" not in records or "face" not in records:
        raise _RefError("no vertex or face element")
    vert = records["vertex"]
    if not all(c in vert for c in "xyz"):
        raise _RefError("no x y z")
    v = np.column_stack([np.asarray(vert[c], dtype=float) for c in "xyz"]).reshape(-1, 3)
    face = records["face"]
    key = "vertex_indices" if "vertex_indices" in face else "vertex_index"
    if key not in face:
        raise _RefError("no vertex_indices")
    polys = [list(map(int, p)) for p in face[key]]
    for p in polys:
        if len(p) < 3:
            raise _RefError("short face")
        if min(p) < 0 or max(p) >= len(v):
            raise _RefError("index out of range")
    return v, polys


def _ref_ply(data: bytes):
    fmt, elements, start = _ref_ply_header(data)
    records, lenient = {}, False
    if fmt == "ascii":
        raw, lenient = _text_lines(data[start:])
        if any(not line.strip() for line in raw):
            lenient = True
        rows = [line.split() for line in raw if line.strip()]
        at = 0
        for name, count, props in elements:
            columns = {p[0]: [] for p in props}
            for _ in range(count):
                if at >= len(rows):
                    raise _RefError("missing records")
                row, pos = rows[at], 0
                at += 1
                for pname, count_type, item_type in props:
                    conv = _float if item_type in "fd" else _int
                    if pos >= len(row):
                        raise _RefError("short record")
                    if count_type is None:
                        columns[pname].append(conv(row[pos]))
                        pos += 1
                    else:
                        c = _int(row[pos])
                        if c < 0 or pos + 1 + c > len(row):
                            raise _RefError("short list")
                        columns[pname].append([conv(x) for x in row[pos + 1 : pos + 1 + c]])
                        pos += 1 + c
                if pos != len(row):
                    raise _RefError("long record")
            records[name] = columns
        if at != len(rows):
            raise _RefError("records after the last element")
    else:
        order = ">" if fmt == "binary_big_endian" else "<"
        at = start
        for name, count, props in elements:
            columns = {p[0]: [] for p in props}
            for _ in range(count):
                for pname, count_type, item_type in props:
                    if count_type is None:
                        size = struct.calcsize(item_type)
                        if at + size > len(data):
                            raise _RefError("truncated")
                        columns[pname].append(struct.unpack_from(order + item_type, data, at)[0])
                        at += size
                    else:
                        size = struct.calcsize(count_type)
                        if at + size > len(data):
                            raise _RefError("truncated")
                        c = struct.unpack_from(order + count_type, data, at)[0]
                        at += size
                        size = struct.calcsize(item_type) * c
                        if c < 0 or at + size > len(data):
                            raise _RefError("truncated list")
                        columns[pname].append(
                            list(struct.unpack_from(order + item_type * c, data, at))
                        )
                        at += size
            records[name] = columns
        if at != len(data):
            raise _RefError(f"{len(data) - at} bytes after the last element")
    v, polys = _ply_mesh(records)
    return v, polys, lenient


def _ref_stl_ascii(data: bytes):
    """Facets of exactly three vertex lines each; damage to the other keywords is lenient.

    A reader that takes every three ``vertex`` lines as a triangle reads the same triangles as
    this one whenever every facet has three, so a missing ``endloop`` or a bad normal (which
    no reader uses) makes the file "either"; a facet with two or four vertices is an error.
    """
    raw, lenient = _text_lines(data)
    rows = [line.split() for line in raw if line.strip()]
    if not rows or rows[0][0] != "solid":
        raise _RefError("no solid")
    corners, facet, ended, loops = [], None, False, 0
    for row in rows[1:]:
        key = row[0]
        if ended:
            lenient = True  # text after endsolid
            continue
        if key == "facet":
            if facet is not None:
                if len(facet) != 3:
                    raise _RefError(f"a facet with {len(facet)} vertices")
                corners += facet
                lenient = True  # no endfacet
            facet, loops = [], 0
            if len(row) != 5 or row[1] != "normal":
                lenient = True
            else:
                try:
                    [_float(t) for t in row[2:]]
                except _RefError:
                    lenient = True
        elif key == "vertex":
            if len(row) != 4:
                raise _RefError("vertex line without three coordinates")
            if facet is None:
                facet, lenient = [], True  # no facet line: the vertex lines still group by 3
            facet.append([_float(t) for t in row[1:]])
        elif key == "endfacet":
            if facet is None:
                lenient = True
                continue
            if len(facet) != 3:
                raise _RefError("a facet without three vertices")
            corners += facet
            facet = None
        elif key == "endsolid":
            ended = True
        elif row in (["outer", "loop"], ["endloop"]):
            loops += 1
            if facet is None or loops > 2:
                lenient = True  # a doubled or stray loop keyword: a strict reader may refuse it
        else:
            lenient = True
    if facet is not None:
        if len(facet) != 3:
            raise _RefError("truncated facet")
        corners += facet
        lenient = True
    if not ended:
        lenient = True
    if not corners:
        raise _RefError("no facets")
    v = np.array(corners, dtype=float)
    return v, [[3 * i, 3 * i + 1, 3 * i + 2] for i in range(len(v) // 3)], lenient


def _ref_stl_binary(data: bytes):
    if len(data) < 84:
        raise _RefError("short")
    if data[:5] == b"solid":
        raise _RefError("ambiguous: binary STL header starting with 'solid'")
    n = struct.unpack_from("<I", data, 80)[0]
    if len(data) != 84 + 50 * n:
        raise _RefError("size disagrees with the count")
    corners = []
    for i in range(n):
        values = struct.unpack_from("<12f", data, 84 + 50 * i)
        corners += [values[3:6], values[6:9], values[9:12]]
    if not corners:
        raise _RefError("no facets")
    v = np.array(corners, dtype=float)
    return v, [[3 * i, 3 * i + 1, 3 * i + 2] for i in range(n)], False


REF_READERS = {
    "off": _ref_off,
    "obj": _ref_obj,
    "ply_ascii": _ref_ply,
    "ply_le": _ref_ply,
    "ply_be": _ref_ply,
    "stl_ascii": _ref_stl_ascii,
    "stl_bin": _ref_stl_binary,
}


def _ref_repair(v, f):
    """Merge equal positions (first kept, order kept), drop duplicate faces, unused vertices."""
    v = np.asarray(v, dtype=float)
    f = np.asarray(f, dtype=np.int64)
    _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    keep = np.sort(first)
    rank = np.full(v.shape[0], -1)
    rank[keep] = np.arange(keep.size)
    f = rank[first[inverse]][f]
    v = v[keep]
    good = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
    f = f[good]
    _, first_face = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    f = f[np.sort(first_face)]
    used = np.zeros(v.shape[0], dtype=bool)
    used[f.ravel()] = True
    new = np.cumsum(used) - 1
    return v[used], new[f], new[rank[first[inverse]]]


# =============================================================================================
# Files: generation of the parameters (parent) and of the bytes and expectations (worker).

STYLES = {
    "off": ["comments", "blank", "crlf", "tabs", "trailing"],
    "obj": ["comments", "groups", "normals", "texcoords", "negative", "blank", "crlf"],
    "ply_ascii": ["comments", "extra_props", "extra_element", "crlf"],
    "ply_le": ["comments", "extra_props", "extra_element", "float32"],
    "ply_be": ["comments", "extra_props", "float32"],
    "stl_ascii": ["comments", "crlf"],
    "stl_bin": [],
}

TEXT_OPS = [
    "truncate",
    "delete_line",
    "duplicate_line",
    "swap_lines",
    "append_line",
    "insert_blank",
    "insert_comment",
    "token_replace",
    "token_replace",
    "count_pm1",
    "face_short",
    "face_count_disagree",
    "byte_flip",
    "random_text",
]
BINARY_OPS = ["truncate", "truncate", "byte_flip", "byte_flip", "append_bytes", "count_pm1"]
MODEL_OPS = ["unreferenced", "duplicate_face", "missing_face", "nonconvex", "dart"]

_TOKENS = [
    "0.5",
    "-1e-3",
    "1e5",
    "+2",
    ".25",
    "abc",
    "1.2.3",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "-1",
    "0",
    "99999999999999999999",
    "2.5",
    "",
    "3 3",
    "0x10",
    "1_0",
    "١",
    "NaN",
]


def gen_files(rng, count):
    cases = []
    formats = list(FORMATS)
    special = _special_file_cases()
    for name, params in special:
        cases.append(("special file: " + name, name, "special_file", params, 10.0))
    while len(cases) < count:
        fmt = formats[int(rng.integers(len(formats)))]
        base = ["ico", "grid", "cube"][int(rng.integers(3))]
        if fmt.startswith("stl") and base == "cube":
            base = "ico"
        style = {s: True for s in STYLES[fmt] if rng.random() < 0.3}
        roll = rng.random()
        if roll < 0.18:
            op, group = "none", f"{fmt}: valid file ({', '.join(sorted(style)) or 'plain'})"
        elif roll < 0.33:
            op = MODEL_OPS[int(rng.integers(len(MODEL_OPS)))]
            if op in ("nonconvex", "dart") and fmt.startswith("stl"):
                op = "unreferenced"
            group = f"{fmt}: {op.replace('_', ' ')}"
        else:
            ops = TEXT_OPS if fmt in TEXT_FORMATS else BINARY_OPS
            op = ops[int(rng.integers(len(ops)))]
            group = f"{fmt}: {op.replace('_', ' ')}"
        params = {
            "fmt": fmt,
            "base": base,
            "style": style,
            "op": op,
            "seed": int(rng.integers(2**31)),
            "gz": bool(rng.random() < 0.12),
            "repair": bool(op in ("unreferenced", "duplicate_face") and rng.random() < 0.4),
        }
        summary = f"{fmt} {base} {op}" + (" .gz" if params["gz"] else "")
        summary += " repair=True" if params["repair"] else ""
        summary += f" seed={params['seed']}"
        cases.append((group, summary, "file", params, 20.0))
    return cases[:count] if len(cases) > count else cases


REAL_OPS = [
    "none",
    "truncate",
    "delete_line",
    "count_pm1",
    "append_line",
    "token_replace",
    "face_short",
    "duplicate_line",
]


def _shared_data():
    root = os.environ.get("NODALGRAPH_SHARED")
    return Path(root) / "data" if root else None


def _real_files():
    """Small real meshes of the shared data, in a fixed order (empty when it is missing)."""
    root = _shared_data()
    if root is None or not root.is_dir():
        return []
    picks = []
    for folder in ("models/closed", "models/defective"):
        for path in sorted((root / folder).glob("*")):
            if (
                path.suffix.lower() in (".off", ".obj", ".ply", ".stl")
                and path.stat().st_size < 1_300_000
            ):
                picks.append(path)
    picks += sorted((root / "shrec07_watertight_dev" / "meshes").glob("*.off.gz"))[:12]
    for pose in ("sumner_cat", "tosca_centaur"):
        picks += sorted((root / "poses" / pose).glob("*.gz"))[:2]
    return [str(p.relative_to(root)) for p in picks]


def gen_real_files(rng, count):
    files = _real_files()
    cases = []
    for i in range(count if files else 0):
        rel = files[i % len(files)]
        op = "none" if i < len(files) else REAL_OPS[1 + int(rng.integers(len(REAL_OPS) - 1))]
        params = {"file": rel, "op": op, "seed": int(rng.integers(2**31))}
        group = f"real {Path(rel).name}: {op.replace('_', ' ')}"
        cases.append((group, f"{rel} {op} seed={params['seed']}", "real_file", params, 60.0))
    return cases


def _real_format(name: str, data: bytes) -> str:
    suffix = Path(name.lower().removesuffix(".gz")).suffix
    if suffix == ".ply":
        head = data[:200]
        if b"format ascii" in head:
            return "ply_ascii"
        return "ply_be" if b"binary_big_endian" in head else "ply_le"
    if suffix == ".stl":
        return (
            "stl_ascii"
            if data[:84].lstrip().startswith(b"solid") and b"facet" in data
            else "stl_bin"
        )
    return suffix[1:]


def run_real_file(ng, judge, params, work: Path):
    source = _shared_data() / params["file"]
    data = source.read_bytes()
    compressed = source.name.lower().endswith(".gz")
    if compressed:
        data = gzip.decompress(data)
    fmt = _real_format(source.name, data)
    rng = np.random.default_rng(params["seed"])
    if params["op"] != "none":
        if fmt in TEXT_FORMATS:
            data = _apply_text_op(params["op"], data, fmt, rng)
        else:
            op = params["op"] if params["op"] in BINARY_OPS else "truncate"
            data = _apply_binary_op(op, data, fmt, rng)
    path = work / ("real" + FORMATS[fmt][0] + (".gz" if compressed else ""))
    path.write_bytes(gzip.compress(data, mtime=0) if compressed else data)
    expected = file_expectation(ng, fmt, data, False)
    call = lambda: ng.load_mesh(path)  # noqa: E731
    if expected["expect"] == "error":
        result, detail = judge(call, [path.name], expect="error")
        if result == "wrong":
            detail += f" (strict reading: {expected['why']})"
        return result, detail
    check = _mesh_check(ng, expected["v"], expected["f"], expected["polys"])
    return judge(call, [path.name], expect=expected["expect"], check=check)


def _special_file_cases():
    names = [
        "dev_null",
        "dev_null_symlink.off",
        "fifo.off",
        "directory.off",
        "empty.off",
        "whitespace.off",
        "missing.off",
        "no_suffix",
        "points.xyz",
        "notes.txt",
        "upper.OFF",
        "gzip_inside.off",
        "utf16_inside.off",
        "utf8_bom.off",
        "not_gzip.off.gz",
        "double.off.gz.gz",
        "truncated_gzip.off.gz",
        "empty_gzip.off.gz",
        "nul_bytes.off",
        "long_line.off",
        "bytes_path.off",
        "int_path",
        "none_path",
        "pathlib.off",
        "repair_string.off",
        "repair_int.off",
        "repair_none.off",
        "symlink_loop.off",
        "unicode_näme.off",
        "under_a_file.off",
        "gzip_inside.obj",
        "utf16_inside.ply",
        "latin1_comment.obj",
    ]
    return [(n, {"name": n}) for n in names]


def _apply_model_op(op, v, polys, rng):
    v = np.array(v, dtype=float)
    polys = [list(p) for p in polys]
    if op == "unreferenced":
        k = int(rng.integers(v.shape[0] + 1))
        v = np.insert(v, k, [[7.0, 7.0, 7.0]], axis=0)
        polys = [[i + (i >= k) for i in p] for p in polys]
    elif op == "duplicate_face":
        j = int(rng.integers(len(polys)))
        copy = polys[j][::-1] if rng.random() < 0.5 else polys[j][1:] + polys[j][:1]
        polys.insert(int(rng.integers(len(polys) + 1)), copy)
    elif op == "missing_face":
        polys.pop(int(rng.integers(len(polys))))
    elif op == "nonconvex":
        v, polys = _l_polygon(int(rng.integers(6)))
    elif op == "dart":
        v, polys = _dart(int(rng.integers(4)))
    return v, polys


def _split_lines(data: bytes):
    text = data.decode("utf-8", errors="surrogateescape")
    newline = "\r\n" if "\r\n" in text else "\n"
    lines = text.split(newline)
    if lines and lines[-1] == "":
        lines.pop()
    return lines, newline


def _join_lines(lines, newline) -> bytes:
    return (newline.join(lines) + newline).encode("utf-8", errors="surrogateescape")


_KEYWORDS = {"v", "f", "vn", "vt", "facet", "normal", "outer", "loop", "vertex", "endloop"}


def _is_face_line(tokens) -> bool:
    return len(tokens) >= 4 and all(_INT.fullmatch(t) for t in tokens) and tokens[0] in "34"


def _apply_text_op(op, data, fmt, rng):
    lines, newline = _split_lines(data)
    pick = lambda n: int(rng.integers(n))  # noqa: E731
    if op == "truncate":
        return data[: pick(len(data))]
    if op == "byte_flip":
        out = bytearray(data)
        for _ in range(1 + pick(3)):
            out[pick(len(out))] = pick(256)
        return bytes(out)
    if op == "random_text":
        alphabet = list("0123456789 .-+eEfvn#\n\t") + ["OFF\n", "ply\n", "solid ", "facet "]
        return "".join(alphabet[pick(len(alphabet))] for _ in range(50 + pick(800))).encode()
    if op == "delete_line":
        del lines[pick(len(lines))]
    elif op == "duplicate_line":
        i = pick(len(lines))
        lines.insert(i, lines[i])
    elif op == "swap_lines":
        i, j = pick(len(lines)), pick(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif op == "append_line":
        extra = {
            "off": ["3 0 1 2", "0.0 0.0 0.0", "1 2 3"],
            "obj": ["f 1 2 3", "v 0.0 0.0 0.0", "f 1 2"],
            "ply_ascii": ["3 0 1 2", "0.0 0.0 0.0", "7"],
            "stl_ascii": ["facet normal 0 0 0", "endsolid", "vertex 0 0 0"],
        }[fmt]
        lines.append(extra[pick(len(extra))] if rng.random() < 0.7 else lines[pick(len(lines))])
    elif op == "insert_blank":
        lines.insert(1 + pick(len(lines)), "")
    elif op == "insert_comment":
        comment = {"ply_ascii": "comment inserted", "stl_ascii": "# inserted"}.get(fmt, "# x")
        lines.insert(1 + pick(len(lines)), comment)
    elif op == "token_replace":
        candidates = [i for i, line in enumerate(lines) if len(line.split()) > 1]
        i = candidates[pick(len(candidates))]
        tokens = lines[i].split()
        positions = [k for k, t in enumerate(tokens) if t not in _KEYWORDS] or [0]
        k = positions[pick(len(positions))]
        tokens[k] = _TOKENS[pick(len(_TOKENS))]
        lines[i] = " ".join(tokens)
    elif op == "count_pm1":
        delta = 1 if rng.random() < 0.5 else -1
        if fmt == "off":
            i = next(i for i, line in enumerate(lines) if len(line.split()) == 3 and i > 0)
            tokens = lines[i].split()
            which = pick(2)
            tokens[which] = str(int(tokens[which]) + delta)
            lines[i] = " ".join(tokens)
        elif fmt == "ply_ascii":
            ids = [i for i, line in enumerate(lines) if line.startswith("element ")]
            i = ids[pick(len(ids))]
            name, value = lines[i].rsplit(" ", 1)
            lines[i] = f"{name} {int(value) + delta}"
        elif fmt == "obj":
            del lines[pick(len(lines))]
        else:
            lines.insert(len(lines) - 1, lines[1 + pick(len(lines) - 2)])
    elif op in ("face_short", "face_count_disagree"):
        if fmt == "obj":
            ids = [i for i, line in enumerate(lines) if line.startswith("f ")]
            i = ids[pick(len(ids))]
            tokens = lines[i].split()
            lines[i] = " ".join(tokens[:3] if op == "face_short" else tokens + tokens[1:2])
        elif fmt == "stl_ascii":
            ids = [i for i, line in enumerate(lines) if line.strip().startswith("vertex")]
            del lines[ids[pick(len(ids))]]
        else:
            ids = [i for i, line in enumerate(lines) if _is_face_line(line.split())]
            i = ids[pick(len(ids))]
            tokens = lines[i].split()
            if op == "face_short":
                tokens = ["2", *tokens[1:3]] if rng.random() < 0.5 else tokens[:3]
            else:
                tokens = [str(int(tokens[0]) + (1 if rng.random() < 0.5 else -1)), *tokens[1:]]
            lines[i] = " ".join(tokens)
    return _join_lines(lines, newline)


def _apply_binary_op(op, data, fmt, rng):
    pick = lambda n: int(rng.integers(n))  # noqa: E731
    if op == "truncate":
        return data[: pick(len(data))]
    if op == "byte_flip":
        out = bytearray(data)
        start = 84 if fmt == "stl_bin" else data.find(b"end_header") + 11
        for _ in range(1 + pick(3)):
            out[start + pick(len(out) - start)] = pick(256)
        return bytes(out)
    if op == "append_bytes":
        return data + (
            b"\n" if rng.random() < 0.3 else bytes(pick(256) for _ in range(1 + pick(60)))
        )
    delta = 1 if rng.random() < 0.5 else -1
    if fmt == "stl_bin":
        n = struct.unpack_from("<I", data, 80)[0]
        return data[:80] + struct.pack("<I", max(n + delta, 0)) + data[84:]
    end = data.find(b"end_header")
    head = data[:end].decode().split("\n")
    ids = [i for i, line in enumerate(head) if line.startswith("element ")]
    i = ids[pick(len(ids))]
    name, value = head[i].rsplit(" ", 1)
    head[i] = f"{name} {int(value) + delta}"
    return "\n".join(head).encode() + data[end:]


def make_file(params):
    """The bytes of a file case (uncompressed) and its format."""
    rng = np.random.default_rng(params["seed"])
    v, polys = BASES[params["base"]]()
    fmt, op = params["fmt"], params["op"]
    if op in MODEL_OPS:
        v, polys = _apply_model_op(op, v, polys, rng)
    data = FORMATS[fmt][1](v, polys, params["style"])
    if op not in MODEL_OPS and op != "none":
        if fmt in TEXT_FORMATS:
            data = _apply_text_op(op, data, fmt, rng)
        else:
            data = _apply_binary_op(op, data, fmt, rng)
    return data


def file_expectation(ng, fmt, data, repair):
    """What a strict reader makes of `data`: ("error", why) or (kind, vertices, faces, polys)."""
    try:
        v, polys, lenient = REF_READERS[fmt](data)
    except (_RefError, ValueError, struct.error) as exc:
        return {"expect": "error", "why": f"reference reader: {exc}"}
    tris = np.array(_fan(polys), dtype=np.int64).reshape(-1, 3)
    if tris.shape[0] == 0:
        return {"expect": "error", "why": "reference reader: no faces"}
    if repair:
        if not np.isfinite(v).all():
            return {"expect": "error", "why": "non-finite coordinates"}
        v, tris, renumber = _ref_repair(v, tris)
        if any(len(p) > 3 for p in polys):
            polys = [[int(renumber[i]) for i in p] for p in polys]
        else:
            polys = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ng.Mesh(v, tris)
    except ng.MeshError as exc:
        return {"expect": "error", "why": f"reference arrays are no valid mesh: {_short(exc, 80)}"}
    return {"expect": "either" if lenient else "valid", "v": v, "f": tris, "polys": polys}


def _mesh_check(ng, v, f, polys):
    def check(mesh, caught):
        if not isinstance(mesh, ng.Mesh):
            return f"returned {type(mesh).__name__}, not a Mesh"
        if mesh.vertices.shape != v.shape:
            return f"{mesh.n_vertices} vertices loaded, the file has {v.shape[0]}"
        if not np.array_equal(mesh.vertices, v):
            bad = np.flatnonzero((mesh.vertices != v).any(axis=1))
            return f"vertices differ from the file's at rows {bad[:5].tolist()}"
        if polys is None or all(len(p) == 3 for p in polys):
            if not np.array_equal(mesh.faces, f):
                if mesh.faces.shape != f.shape:
                    return f"{mesh.n_faces} faces loaded, the file has {f.shape[0]}"
                bad = np.flatnonzero((mesh.faces != f).any(axis=1))
                return f"faces differ from the file's at rows {bad[:5].tolist()}"
            return None
        n_tris = sum(len(p) - 2 for p in polys)
        corners = [set(p) for p in polys]
        stray = [t for t in mesh.faces.tolist() if not any(set(t) <= c for c in corners)]
        if mesh.n_faces != n_tris or stray:
            return (
                f"{mesh.n_faces} triangles for polygons that make {n_tris}; "
                f"{len(stray)} join corners of different polygons"
            )
        if not all(_planar(v, p) for p in polys):
            return None  # a non-planar polygon has no one right triangulation
        want = sum(_polygon_area(v, p) for p in polys)
        if not math.isclose(mesh.area, want, rel_tol=1e-9):
            warned = [w for w in caught if issubclass(w.category, ng.MeshWarning)]
            if warned:
                return None
            return (
                f"polygons triangulated into {mesh.n_faces} triangles of total area "
                f"{mesh.area:.6g}, the polygons' area is {want:.6g} (overlapping triangles), "
                "no warning"
            )
        return None

    return check


def run_file(ng, judge, params, work: Path):
    data = make_file(params)
    suffix = FORMATS[params["fmt"]][0]
    path = work / f"case{suffix}"
    blob = data
    if params["gz"]:
        path = path.with_name(path.name + ".gz")
        blob = gzip.compress(data, mtime=0)
    path.write_bytes(blob)
    expected = file_expectation(ng, params["fmt"], data, params["repair"])
    names = [path.name]
    call = lambda: ng.load_mesh(path, repair=params["repair"])  # noqa: E731
    if expected["expect"] == "error":
        result, detail = judge(call, names, expect="error")
        if result == "wrong":
            detail += f" (strict reading: {expected['why']})"
        return result, detail
    check = _mesh_check(ng, expected["v"], expected["f"], expected["polys"])
    return judge(call, names, expect=expected["expect"], check=check)


def run_special_file(ng, judge, params, work: Path):
    name = params["name"]
    v, polys = _icosahedron()
    valid = write_off(v, polys, {})
    path = work / name
    forbid = None
    expect = "error"
    check = None
    arg = path
    kwargs = {}
    error_types = None
    if name == "dev_null":
        arg = Path("/dev/null")
        forbid = "no such file"
    elif name == "dev_null_symlink.off":
        path.symlink_to("/dev/null")
        forbid = "no such file"
    elif name == "fifo.off":
        os.mkfifo(path)
        forbid = "no such file"
    elif name == "directory.off":
        path.mkdir()
    elif name in ("empty.off",):
        path.write_bytes(b"")
    elif name == "whitespace.off":
        path.write_bytes(b" \n\t\r\n  \n")
    elif name == "missing.off":
        pass
    elif name in ("no_suffix", "points.xyz", "notes.txt"):
        path.write_bytes(valid)
    elif name == "upper.OFF":
        path.write_bytes(valid)
        expect = "valid"
    elif name in ("gzip_inside.off", "gzip_inside.obj"):
        body = valid if name.endswith(".off") else write_obj(v, polys, {})
        path.write_bytes(gzip.compress(body, mtime=0))
        expect, forbid = "either", "charset_normalizer|no module named"
    elif name in ("utf16_inside.off", "utf16_inside.ply"):
        body = valid if name.endswith(".off") else write_ply_ascii(v, polys, {})
        path.write_bytes(body.decode().encode("utf-16"))
        expect, forbid = "either", "charset_normalizer|no module named"
    elif name == "utf8_bom.off":
        path.write_bytes(b"\xef\xbb\xbf" + valid)
        expect, forbid = "either", "charset_normalizer|no module named"
    elif name == "latin1_comment.obj":
        path.write_bytes(b"# caf\xe9 cr\xe8me\n" + write_obj(v, polys, {}))
        expect, forbid = "valid", "charset_normalizer|no module named"
    elif name == "not_gzip.off.gz":
        path.write_bytes(valid)
    elif name == "double.off.gz.gz":
        path.write_bytes(gzip.compress(gzip.compress(valid, mtime=0), mtime=0))
        expect = "either"
    elif name == "truncated_gzip.off.gz":
        path.write_bytes(gzip.compress(valid, mtime=0)[:40])
    elif name == "empty_gzip.off.gz":
        path.write_bytes(gzip.compress(b"", mtime=0))
    elif name == "nul_bytes.off":
        path.write_bytes(valid[:30] + b"\x00" * 20 + valid[30:])
    elif name == "long_line.off":
        path.write_bytes(b"OFF\n3 1 0\n" + b"1" * 2_000_000 + b" 0 0\n0 1 0\n0 0 1\n3 0 1 2\n")
    elif name == "bytes_path.off":
        path.write_bytes(valid)
        arg, expect = os.fsencode(path), "either"
    elif name == "int_path":
        arg = 3
    elif name == "none_path":
        arg = None
    elif name == "pathlib.off":
        path.write_bytes(valid)
        expect = "valid"
    elif name in ("repair_string.off", "repair_int.off", "repair_none.off"):
        path.write_bytes(valid)
        kwargs = {"repair": {"repair_string.off": "yes", "repair_int.off": 1}.get(name)}
    elif name == "symlink_loop.off":
        path.symlink_to(path)
    elif name == "unicode_näme.off":
        path.write_bytes(valid)
        expect = "valid"
    elif name == "under_a_file.off":
        (work / "plain").write_bytes(valid)
        arg = work / "plain" / "x.off"
    names = [Path(os.fsdecode(arg)).name] if isinstance(arg, (str, bytes, Path)) else ["path"]
    if isinstance(arg, bytes):
        names.append("path")
    if name.startswith("repair_"):
        names = ["repair"]
    if expect in ("valid", "either"):
        check = _mesh_check(ng, v, np.array(polys), polys)
    return judge(lambda: ng.load_mesh(arg, **kwargs), names, expect, check, forbid, error_types)


# =============================================================================================
# Values written as Python expressions, so that the report shows exactly what was passed.

_EVAL_NAMES = {"np": np, "nan": math.nan, "inf": math.inf, "Path": Path}


def value(expr: str):
    """The value of one of the audit's own argument expressions."""
    return eval(expr, dict(_EVAL_NAMES))  # noqa: S307 - the expressions are written in this file


def _cycle(variants, rng, count):
    """`count` (variant, seed) pairs: every variant once (shuffled), then at random."""
    order = list(rng.permutation(len(variants)))
    picks = [variants[i] for i in order]
    while len(picks) < count:
        picks.append(variants[int(rng.integers(len(variants)))])
    return [(p, int(rng.integers(2**31))) for p in picks[:count]]


# =============================================================================================
# ng.Mesh arrays.

MESH_VARIANTS = {
    # name: expectation ("valid" = equal to the base mesh, "either", "error")
    "plain": "valid",
    "faces_str": "error",
    "faces_object_int": "either",
    "faces_object_none": "error",
    "faces_ragged": "error",
    "faces_complex": "error",
    "faces_bool": "error",
    "faces_float_integral": "either",
    "faces_float_half": "error",
    "faces_nan": "error",
    "faces_inf": "error",
    "faces_masked_some": "error",
    "faces_masked_none": "either",
    "vertices_masked_some": "error",
    "faces_2**62": "error",
    "faces_int64_max": "error",
    "faces_uint64_max": "error",
    "faces_1e20": "error",
    "faces_-1": "error",
    "faces_n": "error",
    "faces_-n": "error",
    "faces_uint8": "valid",
    "faces_uint16": "valid",
    "faces_int8": "valid",
    "faces_uint64": "valid",
    "faces_shape4": "error",
    "faces_shape2": "error",
    "faces_1d": "error",
    "faces_3d": "error",
    "faces_empty": "error",
    "faces_scalar": "error",
    "faces_none": "error",
    "faces_dict": "error",
    "vertices_shape2": "error",
    "vertices_shape4": "error",
    "vertices_1d": "error",
    "vertices_3d": "error",
    "vertices_empty": "error",
    "vertices_scalar": "error",
    "vertices_none": "error",
    "vertices_str_numbers": "either",
    "vertices_str_words": "error",
    "vertices_object_mixed": "error",
    "vertices_complex": "error",
    "vertices_bool": "error",
    "vertices_float16": "valid",
    "vertices_float32": "valid",
    "vertices_longdouble": "valid",
    "vertices_int": "valid",
    "vertices_nan": "error",
    "vertices_inf": "error",
    "vertices_-inf": "error",
    "vertices_np_scalars": "valid",
    "vertices_1e308": "either",
    "dup_pair_same": "error",
    "dup_pair_reversed": "error",
    "dup_pair_rotated": "error",
    "dup_in_mesh_same": "error",
    "dup_in_mesh_reversed": "error",
    "double_cover": "error",
    "degenerate_face": "error",
    "repeated_index": "error",
    "unreferenced_vertex": "error",
    "non_manifold_edge": "error",
    "bowtie_vertex": "error",
    "name_int": "either",
    "name_none": "either",
    "from_trimesh_none": "error",
    "from_trimesh_valid": "valid",
    "clean_option_string": "error",
    "clean_faces_str": "error",
    "clean_vertices_nan": "error",
    "clean_duplicates": "valid",
    "scale_1e80": "either",
    "scale_1e-60": "either",
    "scale_1e150": "either",
    "scale_1e-150": "either",
    "scale_1e200": "either",
    "scale_1e-200": "either",
    "scale_1e300": "either",
    "scale_1e-300": "either",
    "scale_1e6": "either",
    "scale_1e-6": "either",
    "offset_1e15": "either",
    "offset_1e300": "either",
}


def gen_mesh_arrays(rng, count):
    cases = []
    for variant, seed in _cycle(list(MESH_VARIANTS), rng, count):
        base = "grid" if rng.random() < 0.3 else "ico"
        group = f"Mesh: {variant.replace('_', ' ')}"
        params = {"variant": variant, "base": base, "seed": seed}
        cases.append((group, f"{variant} on {base} seed={seed}", "mesh_array", params, 20.0))
    return cases


def _mesh_inputs(variant, v, f, rng):
    """(callable building the mesh, names, expected vertices, expected faces)."""
    import nodalgraph as ng

    n = v.shape[0]
    vv, ff = v.copy(), np.array(f, dtype=np.int64)
    r, c = int(rng.integers(ff.shape[0])), int(rng.integers(3))
    vr = int(rng.integers(n))
    mk = lambda a, b, **kw: lambda: ng.Mesh(a, b, **kw)  # noqa: E731
    names = ["faces", "face"] if variant.startswith("faces") else ["vertices", "vertex"]
    if variant == "plain":
        return mk(vv, ff), names, v, ff
    if variant.startswith("faces_"):
        kind = variant[6:]
        faces = {
            "str": lambda: ff.astype(str),
            "object_int": lambda: ff.astype(object),
            "complex": lambda: ff + 0j,
            "bool": lambda: ff.astype(bool),
            "float_integral": lambda: ff.astype(float),
            "uint8": lambda: ff.astype(np.uint8),
            "uint16": lambda: ff.astype(np.uint16),
            "int8": lambda: ff.astype(np.int8),
            "uint64": lambda: ff.astype(np.uint64),
            "shape4": lambda: np.column_stack([ff, ff[:, :1]]),
            "shape2": lambda: ff[:, :2],
            "1d": lambda: ff.ravel(),
            "3d": lambda: ff[None],
            "empty": lambda: np.empty((0, 3), dtype=np.int64),
            "scalar": lambda: np.int64(3),
            "none": lambda: None,
            "dict": lambda: {"faces": ff},
        }
        if kind in faces:
            return mk(vv, faces[kind]()), names, v, ff
        if kind == "object_none":
            g = ff.astype(object)
            g[r, c] = None
            return mk(vv, g), names, v, ff
        if kind == "ragged":
            g = ff.tolist()
            g[r] = g[r][:2]
            return mk(vv, g), names, v, ff
        if kind in ("float_half", "nan", "inf", "1e20"):
            g = ff.astype(float)
            g[r, c] = {"float_half": g[r, c] + 0.5, "nan": np.nan, "inf": np.inf, "1e20": 1e20}[
                kind
            ]
            return mk(vv, g), names, v, ff
        if kind in ("masked_some", "masked_none"):
            mask = np.zeros(ff.shape, dtype=bool)
            if kind == "masked_some":
                mask[r, c] = True
            return mk(vv, np.ma.array(ff, mask=mask)), names + ["mask", "masked"], v, ff
        if kind in ("2**62", "int64_max", "-1", "n", "-n"):
            g = ff.copy()
            g[r, c] = {"2**62": 2**62, "int64_max": 2**63 - 1, "-1": -1, "n": n, "-n": -n}[kind]
            return mk(vv, g), names, v, ff
        if kind == "uint64_max":
            g = ff.astype(np.uint64)
            g[r, c] = np.uint64(2**64 - 1)
            return mk(vv, g), names, v, ff
    if variant == "vertices_masked_some":
        mask = np.zeros(vv.shape, dtype=bool)
        mask[vr, c] = True
        return mk(np.ma.array(vv, mask=mask), ff), names + ["mask", "masked"], v, ff
    if variant.startswith("vertices_"):
        kind = variant[9:]
        build = {
            "shape2": lambda: vv[:, :2],
            "shape4": lambda: np.column_stack([vv, vv[:, :1]]),
            "1d": lambda: vv.ravel(),
            "3d": lambda: vv[:, :, None],
            "empty": lambda: np.empty((0, 3)),
            "scalar": lambda: 1.0,
            "none": lambda: None,
            "str_numbers": lambda: np.array([[repr(x) for x in row] for row in vv]),
            "str_words": lambda: np.full(vv.shape, "abc"),
            "object_mixed": lambda: np.array([[1.0, "x", None]] * n, dtype=object),
            "complex": lambda: vv + 1j,
            "bool": lambda: vv > 0,
            "np_scalars": lambda: [[np.float32(x) for x in row] for row in vv],
        }
        if kind in build:
            want = vv
            if kind == "np_scalars":
                want = vv.astype(np.float32).astype(float)
            return mk(build[kind](), ff), names, want, ff
        if kind in ("float16", "float32", "longdouble"):
            dtype = {"float16": np.float16, "float32": np.float32, "longdouble": np.longdouble}
            arr = vv.astype(dtype[kind])
            return mk(arr, ff), names, arr.astype(float), ff
        if kind == "int":
            arr = np.round(vv * 4).astype(np.int64)
            return mk(arr, ff), names, arr.astype(float), ff
        if kind in ("nan", "inf", "-inf", "1e308"):
            arr = vv.copy()
            arr[vr, c] = {"nan": np.nan, "inf": np.inf, "-inf": -np.inf, "1e308": 1e308}[kind]
            return mk(arr, ff), names, arr, ff
    tri = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    if variant.startswith("dup_pair"):
        second = {"same": [0, 1, 2], "reversed": [0, 2, 1], "rotated": [1, 2, 0]}
        g = np.array([[0, 1, 2], second[variant.split("_")[-1]]])
        return mk(tri, g), ["faces", "duplicate", "duplicated"], tri, g
    if variant.startswith("dup_in_mesh"):
        extra = ff[r][::-1] if variant.endswith("reversed") else ff[r]
        g = np.insert(ff, int(rng.integers(ff.shape[0])), extra, axis=0)
        return mk(vv, g), ["faces", "duplicate", "duplicated"], v, g
    if variant == "double_cover":
        g = np.concatenate([ff, ff[:, ::-1]])
        return mk(vv, g), ["faces", "duplicate", "duplicated"], v, g
    if variant == "degenerate_face":
        arr = vv.copy()
        a, b, d = ff[r]
        arr[d] = 0.5 * (arr[a] + arr[b])
        return mk(arr, ff), ["faces", "area", "zero"], arr, ff
    if variant == "repeated_index":
        g = ff.copy()
        g[r, 1] = g[r, 0]
        return mk(vv, g), ["faces"], v, g
    if variant == "unreferenced_vertex":
        arr = np.vstack([vv, [[5.0, 5.0, 5.0]]])
        return mk(arr, ff), ["vertices", "unreferenced", "used"], arr, ff
    if variant == "non_manifold_edge":
        arr = np.vstack([tri, [[0.3, 0.3, 1.0]], [[0.3, 0.3, -1.0]]])
        g = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])
        return mk(arr, g), ["edges", "edge", "manifold"], arr, g
    if variant == "bowtie_vertex":
        arr = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]])
        g = np.array([[0, 1, 2], [0, 3, 4]])
        return mk(arr, g), ["vertices", "vertex", "manifold"], arr, g
    if variant in ("name_int", "name_none"):
        return mk(vv, ff, name=5 if variant == "name_int" else None), ["name"], v, ff
    if variant == "from_trimesh_none":
        return (lambda: ng.Mesh.from_trimesh(None)), ["mesh", "trimesh"], v, ff
    if variant == "from_trimesh_valid":
        import trimesh

        tm = trimesh.Trimesh(vv, ff, process=False)
        return (lambda: ng.Mesh.from_trimesh(tm)), ["mesh"], v, ff
    if variant.startswith("clean_"):
        if variant == "clean_option_string":
            return (
                (lambda: ng.clean_mesh(vv, ff, merge_duplicates="yes")),
                ["merge_duplicates"],
                v,
                ff,
            )
        if variant == "clean_faces_str":
            return (lambda: ng.clean_mesh(vv, ff.astype(str))), ["faces"], v, ff
        if variant == "clean_vertices_nan":
            arr = vv.copy()
            arr[vr] = np.nan
            return (lambda: ng.clean_mesh(arr, ff)), ["vertices", "coordinates"], v, ff
        g = np.concatenate([ff, ff[:2, ::-1]])
        return (lambda: ng.Mesh(*ng.clean_mesh(vv, g)[:2])), ["faces"], v, ff
    if variant.startswith("scale_") or variant.startswith("offset_"):
        s = float(variant.split("_")[1])
        arr = vv * s if variant.startswith("scale_") else vv + s
        return mk(arr, ff), ["vertices", "coordinates", "scale", "extent", "size"], arr, ff
    raise KeyError(variant)


def _mesh_invariants(mesh) -> str | None:
    for name in ("face_areas", "face_normals"):
        arr = getattr(mesh, name)
        if not np.isfinite(arr).all():
            return f"mesh.{name} has {int((~np.isfinite(arr)).sum())} NaN or infinite entries"
    if not (mesh.face_areas > 0).all():
        return f"mesh.face_areas has {int((mesh.face_areas <= 0).sum())} zero entries"
    for name in ("area", "mean_edge_length", "bounding_radius"):
        x = getattr(mesh, name)
        if not (math.isfinite(x) and x > 0):
            return f"mesh.{name} = {x!r}"
    if not np.allclose(np.linalg.norm(mesh.face_normals, axis=1), 1.0, rtol=1e-9):
        return "mesh.face_normals are not unit vectors"
    return None


def run_mesh_array(ng, judge, params, work):
    rng = np.random.default_rng(params["seed"])
    v, f = BASES[params["base"]]()
    variant = params["variant"]
    call, names, want_v, want_f = _mesh_inputs(variant, v, np.array(f), rng)
    expect = MESH_VARIANTS[variant]

    def check(mesh, caught):
        if variant.startswith("clean_option") or variant in (
            "clean_faces_str",
            "clean_vertices_nan",
        ):
            return None
        if not isinstance(mesh, ng.Mesh):
            return f"returned {type(mesh).__name__}"
        if variant.startswith(("scale_", "offset_")):
            if not np.array_equal(mesh.vertices, want_v):
                return "vertices changed"
            return _mesh_invariants(mesh)
        problem = _mesh_check(ng, np.asarray(want_v, dtype=float), np.asarray(want_f), None)(
            mesh, caught
        )
        return problem or _mesh_invariants(mesh)

    return judge(call, names, expect, check)


# =============================================================================================
# Shapes and size guards.

SHAPE_CASES = [
    # (expression, expectation, names, reference expression or None)
    ("ng.icosphere(np.int64(2))", "valid", ["subdivisions"], "ng.icosphere(2)"),
    ("ng.icosphere(np.uint8(2))", "valid", ["subdivisions"], "ng.icosphere(2)"),
    ("ng.icosphere(np.int8(2))", "valid", ["subdivisions"], "ng.icosphere(2)"),
    ("ng.icosphere(2.0)", "either", ["subdivisions"], "ng.icosphere(2)"),
    ("ng.icosphere('2')", "error", ["subdivisions"], None),
    ("ng.icosphere(True)", "error", ["subdivisions"], None),
    ("ng.icosphere(-1)", "error", ["subdivisions"], None),
    ("ng.icosphere(None)", "error", ["subdivisions"], None),
    ("ng.icosphere(2.5)", "error", ["subdivisions"], None),
    ("ng.icosphere(1, radius=0)", "error", ["radius"], None),
    ("ng.icosphere(1, radius=-1)", "error", ["radius"], None),
    ("ng.icosphere(1, radius=nan)", "error", ["radius"], None),
    ("ng.icosphere(1, radius=inf)", "error", ["radius"], None),
    ("ng.icosphere(1, radius=1e300)", "either", ["radius"], None),
    ("ng.icosphere(1, radius=1e-300)", "either", ["radius"], None),
    ("ng.icosphere(1, radius='1')", "error", ["radius"], None),
    ("ng.icosphere(1, radius=np.float32(2))", "valid", ["radius"], "ng.icosphere(1, radius=2.0)"),
    ("ng.icosphere(11)", "error", ["subdivisions"], None),
    ("ng.icosphere(12)", "error", ["subdivisions"], None),
    ("ng.icosphere(13)", "error", ["subdivisions"], None),
    ("ng.icosphere(20)", "error", ["subdivisions"], None),
    ("ng.icosphere(64)", "error", ["subdivisions"], None),
    ("ng.icosphere(10**6)", "error", ["subdivisions"], None),
    ("ng.icosphere(2**63)", "error", ["subdivisions"], None),
    ("ng.icosphere(np.uint64(2**63))", "error", ["subdivisions"], None),
    ("ng.rectangle(nx=10**5, ny=10**5)", "error", ["nx", "ny"], None),
    ("ng.rectangle(nx=10**9, ny=1)", "error", ["nx"], None),
    ("ng.rectangle(nx=np.int64(10**6), ny=10**6)", "error", ["nx", "ny"], None),
    ("ng.rectangle(nx=np.int8(4), ny=np.uint8(5))", "valid", ["nx"], "ng.rectangle(nx=4, ny=5)"),
    ("ng.rectangle(nx=0)", "error", ["nx"], None),
    ("ng.rectangle(nx=-1)", "error", ["nx"], None),
    ("ng.rectangle(nx=2.5)", "error", ["nx"], None),
    ("ng.rectangle(nx=True)", "error", ["nx"], None),
    ("ng.rectangle(a=0)", "error", ["a"], None),
    ("ng.rectangle(a=nan)", "error", ["a"], None),
    ("ng.rectangle(b=-2)", "error", ["b"], None),
    ("ng.rectangle(a=np.float32(1), b=2)", "valid", ["a"], "ng.rectangle(a=1.0, b=2)"),
    ("ng.rectangle(jitter=nan)", "error", ["jitter"], None),
    ("ng.rectangle(jitter=5.0)", "error", ["jitter"], None),
    ("ng.rectangle(jitter=-1)", "error", ["jitter"], None),
    ("ng.rectangle(grading=2.0)", "error", ["grading"], None),
    ("ng.rectangle(grading=nan)", "error", ["grading"], None),
    ("ng.rectangle(diagonals='x')", "error", ["diagonals"], None),
    ("ng.rectangle(diagonals=None)", "error", ["diagonals"], None),
    ("ng.rectangle(random_state='x', jitter=0.1)", "error", ["random_state"], None),
    ("ng.subdivide(ng.icosphere(1), 10**4)", "error", ["n"], None),
    ("ng.subdivide(ng.icosphere(1), 10**6)", "error", ["n"], None),
    (
        "ng.subdivide(ng.icosphere(1), np.uint8(2))",
        "valid",
        ["n"],
        "ng.subdivide(ng.icosphere(1), 2)",
    ),
    ("ng.subdivide(ng.icosphere(1), 0)", "error", ["n"], None),
    ("ng.subdivide(ng.icosphere(1), -1)", "error", ["n"], None),
    ("ng.subdivide(ng.icosphere(1), 2.0)", "either", ["n"], "ng.subdivide(ng.icosphere(1), 2)"),
    ("ng.subdivide(ng.icosphere(1), True)", "error", ["n"], None),
    ("ng.subdivide('mesh', 2)", "error", ["mesh"], None),
    ("ng.synthetic_shape('biped', resolution=10**9)", "error", ["resolution"], None),
    ("ng.synthetic_shape('biped', resolution=10**7)", "error", ["resolution"], None),
    ("ng.synthetic_shape('biped', resolution=0)", "error", ["resolution"], None),
    ("ng.synthetic_shape('biped', resolution=-5)", "error", ["resolution"], None),
    ("ng.synthetic_shape('biped', resolution='x')", "error", ["resolution"], None),
    ("ng.synthetic_shape('nope')", "error", ["class_name", "nope"], None),
    ("ng.synthetic_shape(None)", "error", ["class_name"], None),
    ("ng.synthetic_shape('torus', random_state='x')", "error", ["random_state"], None),
    ("ng.synthetic_shape('torus', index=-1)", "error", ["index"], None),
    ("ng.synthetic_shape('torus', index=1.5)", "error", ["index"], None),
    ("ng.synthetic_collection(n_per_class=10**7)", "error", ["n_per_class"], None),
    ("ng.synthetic_collection(n_per_class=0)", "error", ["n_per_class"], None),
    ("ng.synthetic_collection(n_per_class=-1)", "error", ["n_per_class"], None),
    ("ng.synthetic_collection(classes=['nope'])", "error", ["classes", "nope"], None),
    ("ng.synthetic_collection(classes='torus')", "either", ["classes"], None),
]


def gen_shapes(rng, count):
    cases = []
    table = SHAPE_CASES
    if count < len(table):
        table = [table[i] for i in sorted(rng.choice(len(table), count, replace=False))]
    for expr, expect, names, ref in table:
        params = {"expr": expr, "expect": expect, "names": names, "ref": ref}
        big = (
            "10**" in expr or "2**63" in expr or any(f"({s})" in expr for s in (11, 12, 13, 20, 64))
        )
        params["memory"] = (2 << 30) if big else DEFAULT_MEMORY
        group = f"shapes: {expr}"
        cases.append((group, expr, "expr_case", params, 25.0 if big else 60.0))
    return cases


def run_expr_case(ng, judge, params, work):
    names = dict(_EVAL_NAMES, ng=ng)
    call = lambda: eval(params["expr"], names)  # noqa: E731, S307 - the audit's own expressions

    def check(result, caught):
        if params.get("ref"):
            ref = eval(params["ref"], names)  # noqa: S307
            if isinstance(ref, ng.Mesh):
                if not (
                    np.array_equal(result.vertices, ref.vertices)
                    and np.array_equal(result.faces, ref.faces)
                ):
                    return f"differs from {params['ref']}"
        if isinstance(result, ng.Mesh):
            return _mesh_invariants(result)
        return None

    return judge(call, params["names"], params["expect"], check)


# =============================================================================================
# Shared objects of the workers (built once a worker; read-only cases build their own).

_ENV: dict = {}

KINDS = [
    "graph",
    "pinkall_polthier",
    "desbrun",
    "meyer",
    "levy",
    "levy_vallet",
    "belkin",
    "fem_linear",
    "fem_linear_lumped",
    "fem_quadratic",
    "fem_cubic",
    "fem_cubic_lumped",
]
#: Eigenvalues of the mesh scaled by s are those of the mesh times s**-p.
SCALE_POWER = {k: (0 if k in ("graph", "pinkall_polthier") else 2) for k in KINDS}


def env(ng):
    """The objects the expressions of the table-driven cases refer to."""
    if _ENV:
        return _ENV
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m1, m2, m3 = ng.icosphere(1), ng.icosphere(2), ng.icosphere(3)
        r = ng.rectangle(1.0, 1.0, 6, 6)
        o1, o2 = ng.laplacian(m1, "fem_linear"), ng.laplacian(m2, "fem_linear")
        o3 = ng.laplacian(m3, "fem_linear")
        oq = ng.laplacian(m1, "fem_quadratic")
        o_dirichlet = ng.laplacian(r, "fem_linear", boundary="dirichlet")
        o_levy = ng.laplacian(m2, "levy")
        s_dirichlet = ng.eigensolve(o_dirichlet, 8)
        s = ng.eigensolve(o2, 10)
        sq = ng.eigensolve(oq, 10)
        d = ng.nodal_domains(s, 4)
        g = ng.nodal_segmentation(s, 4)
        g1 = ng.nodal_segmentation(ng.eigensolve(o1, 6), 3)
        labels_rng = np.random.default_rng(7)
        a = labels_rng.integers(0, 4, m2.n_faces)
        b = labels_rng.integers(0, 5, m2.n_faces)
        functions = np.column_stack([m2.vertices[:, 0], m2.vertices[:, 1] - 0.2])
    _ENV.update(
        ng=ng,
        np=np,
        nan=math.nan,
        inf=math.inf,
        Path=Path,
        M1=m1,
        M2=m2,
        M3=m3,
        R=r,
        O1=o1,
        O2=o2,
        O3=o3,
        OQ=oq,
        OD=o_dirichlet,
        OL=o_levy,
        SD=s_dirichlet,
        S=s,
        SQ=sq,
        D=d,
        G=g,
        G1=g1,
        A=a,
        B=b,
        Wt=np.array(m2.face_areas),
        F=functions,
    )
    return _ENV


_REFS: dict = {}


def dense_reference(key, k, names):
    """The k lowest eigenvalues of an operator by dense LAPACK on its free DOFs.

    `key` names the operator: an environment name ("O3") or ("laplacian", mesh name, kind).
    """
    import scipy.linalg

    if (key, k) not in _REFS:
        if isinstance(key, tuple):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                op = names["ng"].laplacian(names[key[1]], key[2])
        else:
            op = names[key]
        free = op.free_dofs
        a = op.stiffness[free][:, free].toarray()
        b = op.mass[free][:, free].toarray()
        _REFS[(key, k)] = scipy.linalg.eigh(a, b, eigvals_only=True, subset_by_index=(0, k - 1))
    return _REFS[(key, k)]


def _scaled_mesh(ng, mesh, s):
    return ng.Mesh(mesh.vertices * s, mesh.faces, name=f"{mesh.name} scaled by {s:g}")


# =============================================================================================
# laplacian.


def _operator_problem(op, ng) -> str | None:
    import scipy.sparse as sp

    if not isinstance(op, ng.Operator):
        return f"returned {type(op).__name__}"
    for name in ("stiffness", "mass"):
        m = sp.csr_matrix(getattr(op, name))
        if not np.isfinite(m.data).all():
            return f"operator.{name} has {int((~np.isfinite(m.data)).sum())} NaN or inf entries"
        scale = abs(m).max()
        if abs(m - m.T).max() > 1e-10 * scale:
            return f"operator.{name} is not symmetric"
    if not (op.mass.diagonal() > 0).all():
        return "operator.mass has a non-positive diagonal entry"
    if op.kind not in ("levy", "levy_vallet"):
        residual = np.abs(op.stiffness @ np.ones(op.n_dofs)).max()
        if residual > 1e-8 * abs(op.stiffness).max():
            return f"constants are not in the null space of the stiffness ({residual:.2e})"
    return None


def gen_laplacian(rng, count):
    table = []
    for kind in KINDS:
        table.append((f"ng.laplacian(M1, {kind!r})", "valid", ["kind"], "operator", None))
        expect = "error" if kind == "belkin" else "either"
        table.append(
            (
                f"ng.laplacian(R, {kind!r}, boundary='dirichlet')",
                expect,
                ["kind", "boundary", "closed"],
                "operator",
                None,
            )
        )
        table.append((f"ng.laplacian(M1, {kind!r}, foo=1)", "error", ["foo"], None, None))
        if kind != "belkin":
            table.append((f"ng.laplacian(M1, {kind!r}, t=0.1)", "error", ["t"], None, None))
        for s in ("1e80", "1e-60", "1e150", "1e-150", "1e6", "2.0**-100"):
            table.append(
                (
                    f"ng.laplacian(scaled(M1, {s}), {kind!r})",
                    "either",
                    ["mesh", "vertices", "scale", "coordinates", "extent", "size", "area"],
                    "operator_scaled",
                    (kind, s),
                )
            )
    for expr in ("'x'", "None", "1", "'FEM_LINEAR'", "' fem_linear'", "['graph']"):
        table.append((f"ng.laplacian(M1, {expr})", "error", ["kind"], None, None))
    for expr in ("'x'", "None", "'Dirichlet'", "1", "''"):
        table.append(
            (f"ng.laplacian(R, 'fem_linear', boundary={expr})", "error", ["boundary"], None, None)
        )
    for expr, expect in [
        ("1e300", "error"),
        ("'x'", "error"),
        ("-1", "error"),
        ("nan", "error"),
        ("inf", "error"),
        ("0", "error"),
        ("True", "error"),
        ("1e-300", "either"),
        ("np.float32(0.01)", "valid"),
        ("0.01", "valid"),
        ("None", "valid"),
        ("10**400", "error"),
        ("[0.1]", "error"),
        ("np.array(0.01)", "either"),
        ("1e6", "either"),
        ("-0.0", "error"),
    ]:
        table.append((f"ng.laplacian(M1, 'belkin', t={expr})", expect, ["t"], "operator", None))
    for expr, expect in [
        ("0", "error"),
        ("1", "error"),
        ("2", "error"),
        ("-1", "error"),
        ("nan", "error"),
        ("'x'", "error"),
        ("1e-300", "either"),
        ("0.5", "valid"),
        ("True", "error"),
    ]:
        table.append(
            (f"ng.laplacian(M1, 'belkin', cutoff={expr})", expect, ["cutoff"], "operator", None)
        )
    for expr in ("None", "'mesh'", "(M1.vertices, M1.faces)", "M1.to_trimesh()", "O1"):
        table.append((f"ng.laplacian({expr}, 'fem_linear')", "error", ["mesh"], None, None))
    table.append(("ng.operator_kinds()", "valid", [], None, None))
    return _table_cases("laplacian", table, rng, count)


def _table_cases(category, table, rng, count):
    picks = (
        table
        if count >= len(table)
        else [table[i] for i in sorted(rng.choice(len(table), count, replace=False))]
    )
    cases = []
    for entry in picks:
        expr, expect, names, check = entry[:4]
        extra = entry[4] if len(entry) > 4 else None
        params = {"expr": expr, "expect": expect, "names": names, "check": check, "extra": extra}
        group = f"{category}: {_group_of(expr)}"
        timeout = 90.0 if category in ("render", "studies") else 45.0
        cases.append((group, expr, "env_expr", params, timeout))
    return cases


def _group_of(expr: str) -> str:
    """A short name of what an expression exercises, for grouping findings."""
    head = re.sub(r"scaled\(M\d, ([^)]*)\)", r"mesh scaled by \1", expr)
    return _short(head, 90)


# =============================================================================================
# eigensolve.


def gen_eigensolve(rng, count):
    table = []
    ks_valid = [
        "3",
        "np.int64(3)",
        "np.uint8(3)",
        "np.int8(3)",
        "np.int16(3)",
        "np.uint16(3)",
        "np.uint32(3)",
        "np.uint64(3)",
        "np.int32(3)",
    ]
    ks_bad = [
        "True",
        "False",
        "3.0",
        "np.float64(3)",
        "'3'",
        "10**30",
        "2**63",
        "np.uint64(2**63)",
        "-1",
        "0",
        "np.int8(-3)",
        "None",
        "[3]",
        "np.array([3])",
        "nan",
        "3+0j",
        "np.uint8(255)",
        "np.uint64(2**64 - 1)",
        "np.int64(-2**63)",
    ]
    solvers = ["'auto'", "'dense'", "'block'", "'arpack'", "'cholespy'", "'superlu'"]
    for solver in solvers:
        mesh = "O1" if solver in ("'auto'", "'dense'") else "O3"
        for k in ks_valid:
            table.append(
                (
                    f"ng.eigensolve({mesh}, {k}, solver={solver})",
                    "valid",
                    ["k"],
                    "spectrum",
                    (mesh, 3),
                )
            )
        for k in ks_bad:
            expr = f"ng.eigensolve({mesh}, {k}, solver={solver})"
            if k == "np.uint8(255)" and mesh == "O3":
                table.append((expr, "valid", ["k"], "spectrum", (mesh, 255)))
                continue
            table.append((expr, "error", ["k"], None, None))
        table.append(
            (
                f"ng.eigensolve({mesh}, np.array(3), solver={solver})",
                "either",
                ["k"],
                "spectrum",
                (mesh, 3),
            )
        )
    for expr in ("'nope'", "None", "1", "'Block'"):
        table.append((f"ng.eigensolve(O1, 3, solver={expr})", "error", ["solver"], None, None))
    for expr in ("'nope'", "None", "1"):
        table.append(
            (
                f"ng.eigensolve(O3, 3, solver='arpack', factorization={expr})",
                "error",
                ["factorization"],
                None,
                None,
            )
        )
    sigmas = [
        ("None", "valid"),
        ("-0.01", "valid"),
        ("-1.0", "valid"),
        ("np.float32(-0.5)", "valid"),
        ("'x'", "error"),
        ("'-1'", "error"),
        ("-1e300", "either"),
        ("1e300", "error"),
        ("nan", "error"),
        ("inf", "error"),
        ("-inf", "error"),
        ("True", "error"),
        ("[1.0]", "error"),
        ("np.array([-1.0])", "error"),
        ("1+1j", "error"),
        ("0.0", "either"),
        ("5.0", "either"),
        ("-1e-300", "either"),
        ("np.array(-0.5)", "either"),
    ]
    for solver in ("'block'", "'arpack'", "'auto'"):
        for expr, expect in sigmas:
            check = "spectrum" if expect != "error" else None
            table.append(
                (
                    f"ng.eigensolve(O3, 6, sigma={expr}, solver={solver})",
                    expect,
                    ["sigma"],
                    check,
                    ("O3", 6),
                )
            )
    tols = [
        ("'x'", "error"),
        ("-1", "error"),
        ("nan", "error"),
        ("inf", "error"),
        ("-0.0", "valid"),
        ("1e-12", "valid"),
        ("1e300", "either"),
        ("True", "error"),
        ("None", "error"),
        ("[0]", "error"),
        ("np.float32(1e-10)", "valid"),
    ]
    for solver in ("'block'", "'arpack'", "'dense'"):
        for expr, expect in tols:
            loose = expr == "1e300"
            check = ("spectrum_loose" if loose else "spectrum") if expect != "error" else None
            op = "O1" if solver == "'dense'" else "O3"
            table.append(
                (
                    f"ng.eigensolve({op}, 6, tol={expr}, solver={solver})",
                    expect,
                    ["tol"],
                    check,
                    (op, 6),
                )
            )
    for expr, expect in [
        ("0", "error"),
        ("-1", "error"),
        ("1.5", "error"),
        ("'8'", "error"),
        ("np.uint8(8)", "valid"),
        ("10**9", "either"),
        ("True", "error"),
        ("1", "valid"),
        ("np.int8(4)", "valid"),
        ("2**63", "error"),
        ("np.uint64(2**64 - 1)", "error"),
    ]:
        check = "spectrum" if expect != "error" else None
        table.append(
            (
                f"ng.eigensolve(O3, 6, solver='block', block_size={expr})",
                expect,
                ["block_size"],
                check,
                ("O3", 6),
            )
        )
    for solver in ("'block'", "'arpack'"):
        for expr, expect in [
            ("0", "error"),
            ("-1", "error"),
            ("1", "either"),
            ("10**12", "either"),
            ("np.int8(5)", "either"),
            ("'10'", "error"),
            ("1.5", "error"),
            ("True", "error"),
            ("np.uint8(200)", "either"),
            ("2**63", "either"),
        ]:
            check = "spectrum" if expect != "error" else None
            table.append(
                (
                    f"ng.eigensolve(O3, 6, solver={solver}, maxiter={expr})",
                    expect,
                    ["maxiter"],
                    check,
                    ("O3", 6),
                )
            )
    for expr in ("ng.eigensolve(OD, 10**3)", "ng.eigensolve(OD, 25)", "ng.eigensolve(OD, 26)"):
        expect = "valid" if expr.endswith("25)") else "error"
        table.append((expr, expect, ["k"], "spectrum" if expect == "valid" else None, ("OD", 25)))
    for expr in ("None", "M1", "'op'", "S"):
        table.append((f"ng.eigensolve({expr}, 3)", "error", ["operator"], None, None))
    scaled_names = ["mesh", "vertices", "scale", "coordinates", "extent", "size", "area", "sigma"]
    for op, k in (("O1", 3), ("O2", 6), ("O2", 20), ("O3", 6), ("OD", 6), ("OL", 6), ("OQ", 6)):
        for solver in ("'block'", "'arpack'", "'dense'", "'auto'"):
            expr = f"ng.eigensolve({op}, {k}, solver={solver})"
            expect = "either" if op in ("O1", "OD") and solver == "'block'" else "valid"
            table.append((expr, expect, ["k", "solver"], "spectrum", (op, k)))
    kinds = ("fem_linear", "desbrun", "graph", "fem_quadratic", "belkin", "levy_vallet", "meyer")
    for kind in kinds:
        for s in ("1e80", "1e-60", "1e40", "1e-40", "1e150", "1e-150", "1e6", "1e-6", "2.0**200"):
            for solver in ("'auto'", "'dense'", "'block'", "'arpack'"):
                iterative = solver in ("'block'", "'arpack'") and kind != "fem_quadratic"
                mesh = "M3" if iterative else "M2"
                op = f"ng.laplacian(scaled({mesh}, {s}), {kind!r})"
                expr = f"ng.eigensolve({op}, 6, solver={solver})"
                expect = "valid" if s in ("1e6", "1e-6") else "either"
                table.append((expr, expect, scaled_names, "spectrum_scaled", (kind, s, mesh)))
    return _table_cases("eigensolve", table, rng, count)


# =============================================================================================
# nodal_domains, nodal_set, nodal_segmentation and the rest of the nodal API.

NODAL_VALUE_VARIANTS = {
    "plain": "valid",
    "negate": "valid",
    "scale:1e-200": "valid",
    "scale:1e-100": "valid",
    "scale:1e100": "valid",
    "scale:1e160": "valid",
    "scale:1e200": "valid",
    "scale:1e300": "valid",
    "scale:1e-300": "valid",
    "scale:2.0**-1000": "valid",
    "scale:1e-8": "valid",
    "nan": "error",
    "inf": "error",
    "-inf": "error",
    "complex": "error",
    "complex_zero_imag": "either",
    "str": "error",
    "str_numbers": "either",
    "object": "either",
    "object_none": "error",
    "masked_some": "error",
    "masked_none": "either",
    "sparse": "error",
    "zeros": "error",
    "neg_zeros": "error",
    "short": "error",
    "long": "error",
    "column": "either",
    "row": "either",
    "list": "valid",
    "int_values": "valid",
    "bool": "either",
    "float32": "valid",
    "float16": "valid",
    "one_nonzero": "valid",
    "huge_int": "valid",
    "none": "error",
    "scalar": "error",
    "longdouble": "valid",
}


def gen_nodal(rng, count):
    cases = []
    funcs = ["nodal_domains", "nodal_set", "nodal_segmentation"]
    # Eigenfunction indices.
    index_variants = [
        ("2", "valid"),
        ("np.int64(3)", "valid"),
        ("np.uint8(3)", "valid"),
        ("np.int8(3)", "valid"),
        ("np.uint64(3)", "valid"),
        ("3.0", "error"),
        ("'3'", "error"),
        ("True", "error"),
        ("0", "error"),
        ("11", "error"),
        ("-1", "error"),
        ("10**20", "error"),
        ("None", "error"),
        ("[3]", "error"),
        ("np.array(3)", "either"),
        ("np.uint64(2**64 - 1)", "error"),
        ("np.int8(-1)", "error"),
        ("np.float64(3)", "error"),
        ("np.array([3])", "error"),
    ]
    table = []
    for func in funcs:
        for source in ("spec", "spec_p2", "spec_dirichlet"):
            for expr, expect in index_variants:
                table.append(("index", func, source, expr, expect))
        for source in ("mesh", "op", "grid"):
            for variant, expect in NODAL_VALUE_VARIANTS.items():
                table.append(("values", func, source, variant, expect))
    for kind, func, source, variant, expect in table:
        params = {
            "kind": kind,
            "func": func,
            "source": source,
            "variant": variant,
            "expect": expect,
            "seed": int(rng.integers(2**31)),
        }
        group = f"{func}({source}, {variant if kind == 'index' else 'values: ' + variant})"
        cases.append((group, f"{group} seed={params['seed']}", "nodal_values", params, 30.0))
    api = [
        ("D.domain_at_face(np.uint8(3))", "valid", ["face"], None),
        ("D.domain_at_face(3.0)", "error", ["face"], None),
        ("D.domain_at_face(-1)", "error", ["face"], None),
        ("D.domain_at_face(10**9)", "error", ["face"], None),
        ("D.domain_at_face('3')", "error", ["face"], None),
        ("D.domain_at_face(True)", "error", ["face"], None),
        ("ng.compose_segmentation(S, [(4, 0), (5, 1)])", "valid", ["picks"], "segmentation"),
        ("ng.compose_segmentation(S, [(4, 99)])", "error", ["picks", "domain", "k"], None),
        ("ng.compose_segmentation(S, [(99, 0)])", "error", ["picks", "i", "index"], None),
        ("ng.compose_segmentation(S, [(4.0, 0)])", "error", ["picks", "i", "index"], None),
        ("ng.compose_segmentation(S, [('4', 0)])", "error", ["picks", "i", "index"], None),
        ("ng.compose_segmentation(S, [(4, 0)], by='x')", "error", ["by"], None),
        ("ng.compose_segmentation(S, [(4, 0)], rest='x')", "error", ["rest"], None),
        ("ng.compose_segmentation(S, [(4,)])", "error", ["picks"], None),
        ("ng.compose_segmentation(S, 'ab')", "error", ["picks"], None),
        ("ng.compose_segmentation(S, None)", "error", ["picks"], None),
        (
            "ng.compose_segmentation(S, [(np.uint8(4), np.int8(0))])",
            "valid",
            ["picks"],
            "segmentation",
        ),
        (
            "ng.compose_segmentation(S, [(4, 10**6)], by='face')",
            "error",
            ["picks", "face", "k"],
            None,
        ),
        ("ng.compose_segmentation(S, [(4, -1)], by='face')", "error", ["picks", "face", "k"], None),
        ("ng.compose_segmentation(M1, [(4, 0)])", "error", ["spectrum"], None),
        ("ng.compose_segmentation(S, [])", "either", ["picks"], "segmentation"),
        ("ng.overlay_segmentations([])", "error", ["segmentations"], None),
        ("ng.overlay_segmentations([G, 'x'])", "error", ["segmentations"], None),
        ("ng.overlay_segmentations([G, G1])", "error", ["segmentations", "mesh"], None),
        ("ng.overlay_segmentations([G, G])", "valid", ["segmentations"], "segmentation"),
        ("ng.overlay_segmentations(G)", "error", ["segmentations"], None),
        ("ng.overlay_segmentations([G], connected='yes')", "error", ["connected"], None),
        ("ng.cut_along_nodal_lines(None)", "error", ["decomposition"], None),
        ("ng.cut_along_nodal_lines(S)", "error", ["decomposition"], None),
        ("ng.cut_along_nodal_lines(D)", "valid", [], None),
        ("ng.courant_report(S, rtol=nan)", "error", ["rtol"], None),
        ("ng.courant_report(S, rtol=-1)", "error", ["rtol"], None),
        ("ng.courant_report(S, rtol='x')", "error", ["rtol"], None),
        ("ng.courant_report(S, rtol=inf)", "error", ["rtol"], None),
        ("ng.courant_report(S, rtol=True)", "error", ["rtol"], None),
        ("ng.courant_report(S, rtol=np.float32(1e-6))", "valid", ["rtol"], None),
        ("ng.courant_report(D)", "error", ["spectrum"], None),
        (
            "ng.Segmentation(M2, A.astype(float))",
            "either",
            ["face_labels", "labels"],
            "segmentation",
        ),
        ("ng.Segmentation(M2, A + 0.5)", "error", ["face_labels", "labels"], None),
        ("ng.Segmentation(M2, A - 3)", "error", ["face_labels", "labels"], None),
        ("ng.Segmentation(M2, A[:-1])", "error", ["face_labels", "labels"], None),
        (
            "ng.Segmentation(M2, np.ma.array(A, mask=A == 0))",
            "error",
            ["face_labels", "labels", "mask", "masked"],
            None,
        ),
        (
            "ng.Segmentation(M2, A.astype(bool))",
            "either",
            ["face_labels", "labels"],
            "segmentation",
        ),
        ("ng.Segmentation(M2, A.astype(str))", "error", ["face_labels", "labels"], None),
        (
            "ng.Segmentation(M2, A.astype(np.uint64) + np.uint64(2**63))",
            "either",
            ["face_labels", "labels"],
            "segmentation",
        ),
        ("ng.Segmentation(M2, A, signs=[2])", "error", ["signs"], None),
        ("ng.Segmentation(M2, A, signs='x')", "error", ["signs"], None),
        ("ng.Segmentation(M2, A, signs=[1.5, 1, 1, 1])", "error", ["signs"], None),
        ("ng.Segmentation('mesh', A)", "error", ["mesh"], None),
        ("ng.write_ply(G, W / 'seg.ply')", "valid", ["path"], "file:seg.ply"),
        ("ng.write_ply(G, '')", "error", ["path"], None),
        ("ng.write_ply(G, W)", "error", ["path"], None),
        ("ng.write_ply(G, W / 'plain' / 'x.ply')", "error", ["path", "plain"], None),
        ("ng.write_ply(G, W / 'x.txt')", "error", ["path", "suffix"], None),
        ("ng.write_ply(G, W / 'new' / 'x.ply', colors='nope')", "error", ["colors"], None),
        ("ng.write_ply(None, W / 'x.ply')", "error", ["segmentation"], None),
        ("ng.write_ply(G, 123)", "error", ["path"], None),
        ("ng.write_ply(G, Path('/proc/audit/x.ply'))", "error", ["path", "audit"], None),
    ]
    api_cases = _table_cases("nodal", [(e, x, n, c, None) for e, x, n, c in api], rng, len(api))
    for case in api_cases:
        case[3]["env"] = "nodal"
    cases += api_cases
    if len(cases) > count:
        keep = sorted(rng.choice(len(cases), count, replace=False))
        cases = [cases[i] for i in keep]
    return cases


def _nodal_source(ng, source, seed):
    e = env(ng)
    rng = np.random.default_rng(seed)
    if source in ("spec", "spec_p2", "spec_dirichlet"):
        return {"spec": e["S"], "spec_p2": e["SQ"], "spec_dirichlet": e["SD"]}[source], None
    if source == "mesh":
        obj, pos = e["M2"], e["M2"].vertices
    elif source == "grid":
        obj, pos = e["R"], e["R"].vertices
    else:
        obj, pos = e["OQ"], e["OQ"].dof_positions
    a, b, c = rng.normal(size=3)
    values = a * pos[:, 0] + b * pos[:, 1] + c * pos[:, 2] ** 2 - 0.1 * c
    return obj, values


def _values_variant(variant, values, rng):
    """(the values to pass, the float64 values they mean or None)."""
    n = values.size
    i = int(rng.integers(n))
    if variant == "plain":
        return values, values
    if variant == "negate":
        return -values, values
    if variant.startswith("scale:"):
        c = value(variant[6:])
        return values * c, values
    if variant in ("nan", "inf", "-inf"):
        out = values.copy()
        out[i] = float(variant)
        return out, None
    simple = {
        "complex": lambda: values + 1j,
        "complex_zero_imag": lambda: values + 0j,
        "str": lambda: np.full(n, "abc"),
        "str_numbers": lambda: np.array([repr(x) for x in values]),
        "object": lambda: values.astype(object),
        "sparse": lambda: __import__("scipy.sparse").sparse.csr_matrix(values[None]),
        "zeros": lambda: np.zeros(n),
        "neg_zeros": lambda: -np.zeros(n),
        "short": lambda: values[:-1],
        "long": lambda: np.append(values, 1.0),
        "column": lambda: values[:, None],
        "row": lambda: values[None, :],
        "list": lambda: values.tolist(),
        "none": lambda: None,
        "scalar": lambda: 1.0,
    }
    if variant in simple:
        return simple[variant](), values
    if variant == "object_none":
        out = values.astype(object)
        out[i] = None
        return out, None
    if variant in ("masked_some", "masked_none"):
        mask = np.zeros(n, dtype=bool)
        if variant == "masked_some":
            mask[i] = True
        return np.ma.array(values, mask=mask), values
    if variant == "int_values":
        out = np.round(values * 10).astype(np.int64)
        out[i] = 3
        return out, out.astype(float)
    if variant == "bool":
        return values > 0, (values > 0).astype(float)
    if variant in ("float32", "float16", "longdouble"):
        dtype = {"float32": np.float32, "float16": np.float16, "longdouble": np.longdouble}[variant]
        out = values.astype(dtype)
        return out, out.astype(float)
    if variant == "one_nonzero":
        out = -np.ones(n)
        out[i] = 1.0
        return out, out
    if variant == "huge_int":
        out = np.round(values * 2**60).astype(np.int64)
        return out, out.astype(float)
    raise KeyError(variant)


def _decomposition_problem(dec, values) -> str | None:
    arrays = ("areas", "boundary_lengths", "nodal_boundary_lengths", "adjacency_lengths")
    for name in arrays:
        arr = np.asarray(getattr(dec, name), dtype=float)
        if not np.isfinite(arr).all():
            return f"decomposition.{name} has NaN or infinite entries"
    if not math.isfinite(dec.nodal_area):
        return f"decomposition.nodal_area = {dec.nodal_area!r}"
    total = float(np.sum(dec.areas)) + dec.nodal_area
    if not math.isclose(total, dec.pl_mesh.area, rel_tol=1e-9):
        return f"domain areas sum to {total:.12g}, the surface has {dec.pl_mesh.area:.12g}"
    labels = np.asarray(dec.dof_labels)
    if values is not None:
        on = labels >= 0
        if not np.array_equal(on, values != 0):
            return "dof_labels are -1 exactly where the values are not zero"
        if not np.array_equal(np.sign(values[on]), dec.signs[labels[on]]):
            return "the sign of a domain disagrees with the values in it"
    return None


def _compare_decompositions(a, b, signs=1) -> str | None:
    for name in ("dof_labels", "face_labels", "pl_face_labels", "n_boundary_loops", "adjacency"):
        if not np.array_equal(getattr(a, name), getattr(b, name)):
            return f"{name} differ from the unscaled function's"
    if not np.array_equal(a.signs, signs * b.signs):
        return "signs differ from the unscaled function's"
    for name in ("areas", "boundary_lengths", "nodal_boundary_lengths", "adjacency_lengths"):
        if not _close(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-13):
            x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
            return f"{name} differ from the unscaled function's: {x[:3]} vs {y[:3]}"
    return None


def run_nodal_values(ng, judge, params, work):
    func = getattr(ng, params["func"])
    source, values = _nodal_source(ng, params["source"], params["seed"])
    rng = np.random.default_rng(params["seed"] + 1)
    if params["kind"] == "index":
        which = value(params["variant"])
        meant = None
        try:
            meant = (
                int(which)
                if isinstance(which, (int, np.integer)) and not isinstance(which, bool)
                else None
            )
        except (TypeError, ValueError):
            meant = None
        names = ["i", "index", "which", "eigenfunction"]
        reference = (
            (lambda: func(source, meant)) if meant is not None and 1 <= meant <= source.k else None
        )
        ref_values = None
    else:
        which, ref_values = _values_variant(params["variant"], values, rng)
        names = ["values", "function", "which"]
        if params["variant"].startswith("masked"):
            names += ["mask", "masked"]
        reference = (lambda: func(source, values=ref_values)) if ref_values is not None else None

    def check(result, caught):
        ref = None
        if reference is not None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = reference()
        sign = -1 if params["variant"] == "negate" else 1
        if params["func"] == "nodal_domains":
            dof_values = ref_values
            if dof_values is not None and params["variant"] == "negate":
                dof_values = -ref_values
            if params["kind"] == "values" and dof_values is not None:
                problem = _decomposition_problem(result, dof_values)
            else:
                problem = _decomposition_problem(result, None)
            if problem:
                return problem
            return _compare_decompositions(result, ref, sign) if ref is not None else None
        if params["func"] == "nodal_segmentation":
            if ref is not None:
                if not np.array_equal(result.face_labels, ref.face_labels):
                    return "face_labels differ from the unscaled function's"
                if not np.array_equal(result.signs, sign * ref.signs):
                    return "signs differ from the unscaled function's"
            return None
        if not math.isfinite(result.length) or not np.isfinite(result.points).all():
            return "the nodal set has NaN or infinite points or length"
        if ref is not None:
            if not math.isclose(result.length, ref.length, rel_tol=1e-9, abs_tol=1e-13):
                return f"nodal set length {result.length!r}, unscaled {ref.length!r}"
            if not np.array_equal(result.segments, ref.segments):
                return "nodal set segments differ from the unscaled function's"
        return None

    if params["kind"] == "values":
        return judge(lambda: func(source, values=which), names, params["expect"], check)
    return judge(lambda: func(source, which), names, params["expect"], check)


# =============================================================================================
# The env_expr cases (laplacian, eigensolve, nodal API, render, studies).


def run_env_expr(ng, judge, params, work: Path):
    names = dict(env(ng))
    names["W"] = work
    names["scaled"] = lambda mesh, s: _scaled_mesh(ng, mesh, s)
    if params.get("env23"):
        _env23_names(ng, names)
    (work / "plain").write_bytes(b"a regular file\n")
    if params.get("setup"):
        _setup(params["setup"], work, names)
    if params.get("audit13"):
        _names13(ng, names, work)
    before = {p for p in work.rglob("*")}
    call = lambda: eval(params["expr"], names)  # noqa: E731, S307 - the audit's own expressions
    check = _checks(ng, params, names, work)
    result, detail = judge(call, params["names"], params["expect"], check)
    if result in ("error", "leaked") and "W" in params["expr"]:
        # An index opened by the expression keeps SQLite's -wal and -shm files beside it
        # until it is garbage-collected: those are not something the error left behind.
        left = sorted(
            str(p.relative_to(work))
            for p in set(work.rglob("*")) - before
            if not p.name.endswith(("-wal", "-shm"))
        )
        if left:
            return "wrong", f"{detail}; but left {left[:3]} behind"
    return result, detail


def _checks(ng, params, names, work):
    kind = params.get("check")
    extra = params.get("extra")
    if kind is None:
        return None
    if params.get("audit13") and _checks13(ng, kind, names) is not None:
        return _checks13(ng, kind, names)
    if params.get("env24"):
        return _checks24(ng, kind, names)
    if params.get("env23") and _checks23(ng, kind, names) is not None:
        return _checks23(ng, kind, names)
    if kind == "operator":
        return lambda op, caught: _operator_problem(op, ng)
    if kind == "operator_scaled":

        def check(op, caught):
            problem = _operator_problem(op, ng)
            if problem:
                return problem
            op_kind, s = extra[0], value(extra[1])
            if op_kind in ("levy", "levy_vallet"):
                return None
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = ng.laplacian(names["M1"], op_kind)
            mass_power = 0 if op_kind in ("graph", "pinkall_polthier") else 2
            a, b = op.stiffness.toarray(), op.mass.toarray() / s**mass_power
            ra, rb = ref.stiffness.toarray(), ref.mass.toarray()
            if np.abs(a - ra).max() > 1e-8 * np.abs(ra).max():
                return (
                    "stiffness of the scaled mesh differs from the unscaled one's (scale-invariant)"
                )
            if np.abs(b - rb).max() > 1e-8 * np.abs(rb).max():
                return f"mass / s^{mass_power} of the scaled mesh differs from the unscaled one's"
            return None

        return check
    if kind in ("spectrum", "spectrum_loose", "spectrum_scaled"):

        def check(spec, caught):
            if not isinstance(spec, ng.Spectrum):
                return f"returned {type(spec).__name__}"
            vals = np.asarray(spec.eigenvalues, dtype=float)
            if not (np.isfinite(vals).all() and np.isfinite(spec.eigenvectors).all()):
                return "NaN or infinite eigenpairs"
            if kind == "spectrum_scaled":
                op_kind, s, mesh = extra
                s = value(s)
                ref = dense_reference(("laplacian", mesh, op_kind), vals.size, names)
                got = vals * s ** SCALE_POWER[op_kind] if SCALE_POWER[op_kind] else vals
                if SCALE_POWER[op_kind]:
                    got = vals * s * s
                what = f"eigenvalues x s^{SCALE_POWER[op_kind]}"
            else:
                op_name, k = extra
                ref = dense_reference(op_name, k, names)
                got, what = vals, "eigenvalues"
                if vals.size != k:
                    return f"{vals.size} eigenvalues, {k} asked"
            if kind == "spectrum_loose":
                return None
            scale = max(np.abs(ref).max(), 1e-300)
            err = np.abs(got - ref).max() / scale
            if not err <= 1e-6:
                return (
                    f"{what} differ from dense LAPACK's by {err:.2e} of the largest: "
                    f"{got[:4]} vs {ref[:4]}"
                )
            return None

        return check
    if kind == "segmentation":
        return lambda seg, caught: (
            None if isinstance(seg, ng.Segmentation) else f"returned {type(seg).__name__}"
        )
    if kind == "png":
        return lambda path, caught: _png_problem(path)
    if kind.startswith("file:"):
        target = work / kind[5:]
        return lambda path, caught: (
            None if target.is_file() and target.stat().st_size else "no file written"
        )
    if kind == "mesh":
        return lambda mesh, caught: _mesh_invariants(mesh)
    if kind == "same_twice":
        expr = params["expr"]

        def check(result, caught):
            again = eval(expr, names)  # noqa: S307
            if isinstance(result, ng.Mesh):
                if not np.array_equal(result.vertices, again.vertices):
                    return "two calls with the same seed differ"
                return _mesh_invariants(result)
            return None

        return check
    if kind.startswith("labels:"):
        want = np.asarray(eval(kind[7:], names))  # noqa: S307

        def check(result, caught):
            if not np.array_equal(np.asarray(result), want):
                return "labels read differ from the labels written"
            return None

        return check
    raise KeyError(kind)


def _png_problem(path) -> str | None:
    path = Path(path)
    if not path.is_file():
        return f"returned {path} but wrote no file there"
    if not path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n":
        return f"{path.name} is not a PNG"
    return None


def _setup(kind, work: Path, names):
    if kind == "query":
        _setup24(names["ng"], work, names)
        return
    if kind == "index":
        _setup_index(work, names)
        return
    if kind == "segs":
        n = names["M1"].n_faces
        labels = np.arange(n) % 4
        (work / "good.seg").write_text("\n".join(map(str, labels)) + "\n")
        (work / "floats.seg").write_text("\n".join(f"{x}.5" for x in labels) + "\n")
        (work / "negative.seg").write_text("\n".join(str(-x - 2) for x in labels) + "\n")
        (work / "short.seg").write_text("\n".join(map(str, labels[:-1])) + "\n")
        (work / "empty.seg").write_text("")
        (work / "garbage.seg").write_bytes(bytes(range(256)) * 3)
        (work / "huge.seg").write_text("\n".join("1e30" for _ in labels) + "\n")
        (work / "big_int.seg").write_text("\n".join(str(2**70) for _ in labels) + "\n")
        (work / "good.seg.gz").write_bytes(gzip.compress((work / "good.seg").read_bytes(), mtime=0))
        (work / "two_columns.seg").write_text("\n".join(f"{x} {x}" for x in labels) + "\n")


# =============================================================================================
# Metrics: brute force over all pairs of faces as the reference.

LABEL_VARIANTS = [
    ("A", "valid"),
    ("A.astype(np.int32)", "valid"),
    ("A.astype(np.uint8)", "valid"),
    ("A.astype(float)", "valid"),
    ("A + 0.5", "either"),
    ("np.where(A == 0, inf, A)", "either"),
    ("np.where(A == 0, 1e300, np.where(A == 1, 2e300, A))", "either"),
    ("np.where(A == 0, -1e300, A * 1.0)", "either"),
    ("np.where(A == 0, nan, A)", "error"),
    ("A.astype(bool)", "either"),
    ("A.astype(str)", "either"),
    ("A.astype(object)", "either"),
    ("A[None]", "error"),
    ("A[:0]", "error"),
    ("A[:-1]", "error"),
    ("np.ma.array(A, mask=A == 0)", "error"),
    ("np.ma.array(A)", "either"),
    ("A + 0j", "error"),
    ("None", "error"),
    ("3", "error"),
    ("list(A)", "valid"),
    ("A * 2**61", "valid"),
    ("-A", "valid"),
    ("A.astype(np.uint64) + np.uint64(2**63)", "either"),
    ("A.astype(np.float16)", "valid"),
    ("np.where(A == 0, 2.0**70, A * 1.0)", "either"),
    ("np.where(A == 0, 2.0**63, np.where(A == 1, -(2.0**63), A * 1.0))", "either"),
]
WEIGHT_VARIANTS = [
    ("None", "valid"),
    ("Wt", "valid"),
    ("Wt * 1e200", "valid"),
    ("Wt * 1e-200", "valid"),
    ("Wt * 1e300", "valid"),
    ("Wt * 1e-300", "valid"),
    ("np.ones(len(A))", "valid"),
    ("-Wt", "error"),
    ("Wt * nan", "error"),
    ("np.where(A == 0, inf, Wt)", "error"),
    ("np.zeros(len(A))", "error"),
    ("Wt[:-1]", "error"),
    ("Wt.astype(str)", "either"),
    ("Wt > 0.001", "either"),
    ("np.ma.array(Wt, mask=A == 0)", "error"),
    ("Wt[None]", "error"),
    ("np.ones(len(A), dtype=int)", "valid"),
    ("Wt.tolist()", "valid"),
    ("Wt + 0j", "error"),
    ("np.where(A == 0, 0.0, Wt)", "valid"),
    ("np.full(len(A), 1e308)", "valid"),
]
METRICS = ["rand_index", "consistency_errors", "segmentation_errors", "cut_discrepancy"]


def gen_metrics(rng, count):
    table = []
    for func in METRICS:
        for expr, expect in LABEL_VARIANTS:
            table.append((func, expr, "B", "None", expect, "first"))
            if func in ("rand_index", "cut_discrepancy"):
                table.append((func, "A", expr, "None", expect, "second"))
        if func != "cut_discrepancy":
            for expr, expect in WEIGHT_VARIANTS:
                table.append((func, "A", "B", expr, expect, "weights"))
    for s in ("1e80", "1e-60", "1e150", "1e6"):
        table.append(("cut_discrepancy_scaled", "A", "B", s, "either", "mesh"))
    if count < len(table):
        table = [table[i] for i in sorted(rng.choice(len(table), count, replace=False))]
    cases = []
    for func, first, second, weights, expect, role in table:
        params = {
            "func": func,
            "first": first,
            "second": second,
            "weights": weights,
            "expect": expect,
            "role": role,
        }
        if func == "cut_discrepancy_scaled":
            summary = f"ng.cut_discrepancy(A, B, mesh=M2 scaled by {weights})"
        else:
            w = "" if weights == "None" else f", weights={weights}"
            mesh = ", mesh=M2" if func in ("cut_discrepancy", "segmentation_errors") else ""
            summary = f"ng.{func}({first}, {second}{mesh}{w})"
        cases.append((f"metrics: {summary}", summary, "metric", params, 30.0))
    return cases


def _as_names(x):
    """Labels as names: equal values are one segment (the meaning a label array has)."""
    if np.ma.isMaskedArray(x):
        if np.ma.getmaskarray(x).any():
            return None
        x = np.ma.getdata(x)
    arr = np.asarray(x)
    if arr.ndim != 1:
        return None
    return np.unique(arr, return_inverse=True)[1].ravel()


def _brute(a, b, w):
    """Rand index and consistency errors from every pair of faces (the definitions)."""
    same_a = a[:, None] == a[None, :]
    same_b = b[:, None] == b[None, :]
    pair = w[:, None] * w[None, :]
    np.fill_diagonal(pair, 0.0)
    agree = (same_a == same_b) & (pair > 0)
    ri = float((pair * agree).sum() / pair.sum()) if pair.sum() > 0 else 1.0
    size_a = same_a @ w
    size_b = same_b @ w
    with np.errstate(invalid="ignore", divide="ignore"):
        # A face of weight 0 in a segment of weight 0 adds 0 * E, whatever E is.
        e12 = np.where(w > 0, ((same_a & ~same_b) @ w) / size_a, 0.0)
        e21 = np.where(w > 0, ((same_b & ~same_a) @ w) / size_b, 0.0)
    total = w.sum()
    gce = float(min(w @ e12, w @ e21) / total)
    lce = float(w @ np.minimum(e12, e21) / total)
    return ri, (gce, lce)


def run_metric(ng, judge, params, work):
    e = env(ng)
    names = dict(e)
    func = params["func"]
    if func == "cut_discrepancy_scaled":
        s = value(params["weights"])
        call = lambda: ng.cut_discrepancy(e["A"], e["B"], mesh=_scaled_mesh(ng, e["M2"], s))  # noqa: E731
        ref = ng.cut_discrepancy(e["A"], e["B"], mesh=e["M2"])

        def check(result, caught):
            if not math.isclose(result, ref, rel_tol=1e-9):
                return f"cut discrepancy {result!r} on the scaled mesh, {ref!r} unscaled"
            return None

        return judge(call, ["mesh", "vertices", "scale", "coordinates"], "either", check)
    first = eval(params["first"], names)  # noqa: S307
    second = eval(params["second"], names)  # noqa: S307
    weights = eval(params["weights"], names)  # noqa: S307
    role = params["role"]
    names_of = {
        "first": ["first", "labels"],
        "second": ["second", "labels"],
        "weights": ["weights"],
    }
    call_names = names_of[role]
    if func == "cut_discrepancy":
        call = lambda: ng.cut_discrepancy(first, second, mesh=e["M2"])  # noqa: E731
    elif func == "segmentation_errors":
        call = lambda: ng.segmentation_errors(first, second, mesh=e["M2"], weights=weights)  # noqa: E731
    else:
        call = lambda: getattr(ng, func)(first, second, weights=weights)  # noqa: E731
    a, b = _as_names(first), _as_names(second)
    if weights is None:
        w = np.ones(e["A"].size)
    else:
        try:
            w = np.asarray(weights, dtype=float)
            w = w / w.max() if w.ndim == 1 and np.isfinite(w).all() and w.max() > 0 else None
        except (TypeError, ValueError):
            w = None
    if params["weights"] == "Wt * 1e-300":
        w = e["Wt"] / e["Wt"].max()

    def check(result, caught):
        if a is None or b is None or w is None or a.size != b.size or a.size != e["A"].size:
            return f"returned {_describe(result)} for labels that have no valid meaning"
        ri, (gce, lce) = _brute(a, b, w)
        if func == "rand_index":
            got, want = [result], [ri]
        elif func == "consistency_errors":
            got, want = list(result), [gce, lce]
        elif func == "cut_discrepancy":
            got = [result]
            want = [ng.cut_discrepancy(a, b, mesh=e["M2"])]
        else:
            if hasattr(result, "to_dict"):
                result = result.to_dict()
            if not isinstance(result, dict):
                return f"returned {type(result).__name__}, not a dict"
            expected = {"rand_index": 1.0 - ri, "gce": gce, "lce": lce}
            keys = [key for key in expected if key in result]
            got = [result[key] for key in keys]
            want = [expected[key] for key in keys]
        for g, x in zip(got, want, strict=True):
            if x is None:
                continue
            if not (isinstance(g, (float, np.floating)) and math.isfinite(g)):
                return f"returned {g!r}"
            if not math.isclose(g, x, rel_tol=1e-9, abs_tol=1e-12):
                return f"returned {g!r}, the pairwise definition gives {x!r}"
        return None

    return judge(call, call_names, params["expect"], check)


# =============================================================================================
# Render and studies (env_expr tables).


def gen_render(rng, count):
    png = "png"
    table = [
        ("ng.render_functions(M2, F, W / 'f.png')", "valid", ["path"], png),
        ("ng.render_functions(M2, F, W / 'new' / 'sub' / 'f.png')", "valid", ["path"], png),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', view=(nan, 0))", "error", ["view"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', view='x')", "error", ["view"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', view=(1,))", "error", ["view"], None),
        (
            "ng.render_functions(M2, F, W / 'new' / 'f.png', view=(1, 2, 3))",
            "error",
            ["view"],
            None,
        ),
        ("ng.render_functions(M2, F, W / 'f.png', view=None)", "either", ["view"], png),
        (
            "ng.render_functions(M2, F, W / 'new' / 'f.png', view=(1e300, 0))",
            "either",
            ["view"],
            png,
        ),
        (
            "ng.render_functions(M2, F, W / 'new' / 'f.png', view=('a', 'b'))",
            "error",
            ["view"],
            None,
        ),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', view=(inf, 0))", "error", ["view"], None),
        (
            "ng.render_functions(M2, F, W / 'f.png', view=(np.float32(20), np.int8(-60)))",
            "valid",
            ["view"],
            png,
        ),
        ("ng.render_functions(M2, F, '')", "error", ["path"], None),
        ("ng.render_functions(M2, F, W)", "error", ["path"], None),
        ("ng.render_functions(M2, F, W / 'noext')", "error", ["path", "suffix"], None),
        ("ng.render_functions(M2, F, W / 'x.jpg')", "either", ["path", "suffix"], "file:x.jpg"),
        ("ng.render_functions(M2, F, W / 'plain' / 'x.png')", "error", ["path", "plain"], None),
        ("ng.render_functions(M2, F, Path('/proc/audit/x.png'))", "error", ["path", "audit"], None),
        ("ng.render_functions(M2, F, 123)", "error", ["path"], None),
        ("ng.render_functions(M2, F, None)", "error", ["path"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', cmap='nope')", "error", ["cmap"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', cmap=5)", "error", ["cmap"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', columns=0)", "error", ["columns"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', columns=-1)", "error", ["columns"], None),
        (
            "ng.render_functions(M2, F, W / 'new' / 'f.png', columns=1.5)",
            "error",
            ["columns"],
            None,
        ),
        (
            "ng.render_functions(M2, F, W / 'new' / 'f.png', columns=True)",
            "error",
            ["columns"],
            None,
        ),
        ("ng.render_functions(M2, F, W / 'f.png', columns=np.int8(2))", "valid", ["columns"], png),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', size=0)", "error", ["size"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', size=-1)", "error", ["size"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', size=nan)", "error", ["size"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', size=inf)", "error", ["size"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', size=1e6)", "error", ["size"], None),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', size='3')", "error", ["size"], None),
        (
            "ng.render_functions(M2, F, W / 'new' / 'f.png', titles=['a'])",
            "error",
            ["titles"],
            None,
        ),
        ("ng.render_functions(M2, F, W / 'new' / 'f.png', titles='ab')", "either", ["titles"], png),
        ("ng.render_functions(M2, F[:-1], W / 'new' / 'f.png')", "error", ["functions"], None),
        ("ng.render_functions(M2, F * nan, W / 'new' / 'f.png')", "error", ["functions"], None),
        ("ng.render_functions(M2, F + 1j, W / 'new' / 'f.png')", "error", ["functions"], None),
        (
            "ng.render_functions(M2, np.zeros((M2.n_vertices, 0)), W / 'new' / 'f.png')",
            "error",
            ["functions"],
            None,
        ),
        ("ng.render_functions(M2, F * 1e300, W / 'f.png')", "either", ["functions"], png),
        ("ng.render_functions(M2, F[:, 0], W / 'f.png')", "either", ["functions"], png),
        ("ng.render_functions(None, F, W / 'new' / 'f.png')", "error", ["mesh"], None),
        (
            "ng.render_nodal_domains(S, W / 'new' / 'n.png', indices=[0])",
            "error",
            ["indices"],
            None,
        ),
        (
            "ng.render_nodal_domains(S, W / 'new' / 'n.png', indices=[99])",
            "error",
            ["indices"],
            None,
        ),
        (
            "ng.render_nodal_domains(S, W / 'new' / 'n.png', indices=['x'])",
            "error",
            ["indices"],
            None,
        ),
        (
            "ng.render_nodal_domains(S, W / 'new' / 'n.png', indices=[2.0])",
            "error",
            ["indices"],
            None,
        ),
        (
            "ng.render_nodal_domains(S, W / 'new' / 'n.png', indices=[True])",
            "error",
            ["indices"],
            None,
        ),
        ("ng.render_nodal_domains(S, W / 'new' / 'n.png', indices=[])", "error", ["indices"], None),
        (
            "ng.render_nodal_domains(S, W / 'n.png', indices=[np.uint8(3)])",
            "valid",
            ["indices"],
            png,
        ),
        (
            "ng.render_nodal_domains(S, W / 'new' / 'n.png', colors='nope')",
            "error",
            ["colors"],
            None,
        ),
        ("ng.render_eigenfunctions(S, W / 'new' / 'e.png', foo=1)", "error", ["foo"], None),
        (
            "ng.render_eigenfunctions(S, W / 'e.png', indices=range(2, 4))",
            "valid",
            ["indices"],
            png,
        ),
        ("ng.render_eigenfunctions(M2, W / 'new' / 'e.png')", "error", ["spectrum"], None),
        ("ng.render_segmentations([], W / 'new' / 's.png')", "error", ["segmentations"], None),
        ("ng.render_segmentations(['x'], W / 'new' / 's.png')", "error", ["segmentations"], None),
        (
            "ng.render_segmentations([G], W / 'new' / 's.png', colors='nope')",
            "error",
            ["colors"],
            None,
        ),
        ("ng.render_segmentations([G, D], W / 's.png')", "valid", ["segmentations"], png),
    ]
    return _table_cases("render", table, rng, count)


def gen_studies(rng, count):
    table = [
        ("ng.add_noise(M2, sigma_fraction=nan)", "error", ["sigma_fraction"], None),
        ("ng.add_noise(M2, sigma_fraction=-1)", "error", ["sigma_fraction"], None),
        ("ng.add_noise(M2, sigma_fraction='x')", "error", ["sigma_fraction"], None),
        ("ng.add_noise(M2, sigma_fraction=1e300)", "either", ["sigma_fraction"], "mesh"),
        ("ng.add_noise(M2, sigma_fraction=inf)", "error", ["sigma_fraction"], None),
        (
            "ng.add_noise(M2, sigma_fraction=np.float32(0.01), random_state=3)",
            "valid",
            [],
            "same_twice",
        ),
        ("ng.add_noise(M2, 0.01, random_state='x')", "error", ["random_state"], None),
        ("ng.add_noise(M2, 0.01, random_state=-1)", "error", ["random_state"], None),
        ("ng.add_noise(M2, 0.01, random_state=1.5)", "error", ["random_state"], None),
        ("ng.add_noise('mesh', 0.01)", "error", ["mesh"], None),
        ("ng.simplify(M3, n_vertices=0)", "error", ["n_vertices"], None),
        ("ng.simplify(M3, n_vertices=-1)", "error", ["n_vertices"], None),
        ("ng.simplify(M3, n_vertices='x')", "error", ["n_vertices"], None),
        ("ng.simplify(M3, n_vertices=300.5)", "error", ["n_vertices"], None),
        ("ng.simplify(M3, n_vertices=np.uint16(300))", "valid", ["n_vertices"], "mesh"),
        ("ng.simplify(M3, n_vertices=10**9)", "either", ["n_vertices"], "mesh"),
        ("ng.simplify(M3, n_vertices=300, aggressiveness=nan)", "error", ["aggressiveness"], None),
        ("ng.simplify(M3, n_vertices=300, aggressiveness=-1)", "error", ["aggressiveness"], None),
        ("ng.simplify(M3, n_vertices=np.int8(3))", "error", ["n_vertices"], None),
        ("ng.match_labels(A, B, weights=-Wt)", "error", ["weights"], None),
        ("ng.match_labels(A, B, weights=Wt * nan)", "error", ["weights"], None),
        ("ng.match_labels(A, B[:-1])", "error", ["first", "second", "labels"], None),
        ("ng.match_labels(A + 0.5, B)", "error", ["reference", "labels"], None),
        ("ng.match_labels(A, B, weights=Wt * 1e200)", "valid", [], None),
        ("ng.transfer_face_labels(M2, A, M3)", "valid", [], None),
        ("ng.transfer_face_labels(M2, A[:-1], M3)", "error", ["labels"], None),
        ("ng.transfer_face_labels(M2, A, None)", "error", ["target"], None),
        ("ng.transfer_face_labels(M2, A + 0.5, M3)", "error", ["labels"], None),
        (
            "ng.studies.psb.read_segmentation(W / 'good.seg', n_faces=M1.n_faces)",
            "valid",
            [],
            "labels:np.arange(M1.n_faces) % 4",
        ),
        (
            "ng.studies.psb.read_segmentation(W / 'good.seg.gz', n_faces=M1.n_faces)",
            "valid",
            [],
            "labels:np.arange(M1.n_faces) % 4",
        ),
        (
            "ng.studies.psb.read_segmentation(W / 'good.seg', n_faces=M1.n_faces + 1)",
            "error",
            ["good.seg"],
            None,
        ),
        (
            "ng.studies.psb.read_segmentation(W / 'good.seg', n_faces='x')",
            "error",
            ["n_faces"],
            None,
        ),
        (
            "ng.studies.psb.read_segmentation(W / 'good.seg', n_faces=np.uint8(80))",
            "valid",
            [],
            "labels:np.arange(M1.n_faces) % 4",
        ),
        ("ng.studies.psb.read_segmentation(W / 'floats.seg')", "error", ["floats.seg"], None),
        ("ng.studies.psb.read_segmentation(W / 'negative.seg')", "either", ["negative.seg"], None),
        (
            "ng.studies.psb.read_segmentation(W / 'short.seg', n_faces=M1.n_faces)",
            "error",
            ["short.seg"],
            None,
        ),
        ("ng.studies.psb.read_segmentation(W / 'empty.seg')", "error", ["empty.seg"], None),
        ("ng.studies.psb.read_segmentation(W / 'garbage.seg')", "error", ["garbage.seg"], None),
        ("ng.studies.psb.read_segmentation(W / 'huge.seg')", "error", ["huge.seg"], None),
        ("ng.studies.psb.read_segmentation(W / 'big_int.seg')", "error", ["big_int.seg"], None),
        (
            "ng.studies.psb.read_segmentation(W / 'two_columns.seg')",
            "error",
            ["two_columns.seg"],
            None,
        ),
        ("ng.studies.psb.read_segmentation(W / 'missing.seg')", "error", ["missing.seg"], None),
        ("ng.studies.psb.read_segmentation(W)", "error", ["path", "nodalgraph-audit"], None),
        ("ng.studies.psb.read_segmentation(None)", "error", ["path"], None),
        ("ng.studies.nodal_counts.closed_model('nope')", "error", ["nope", "name"], None),
        (
            "ng.studies.make_figures(W / 'plain' / 'out', small=True, only=['counts'])",
            "error",
            ["out", "plain"],
            None,
        ),
        (
            "ng.studies.make_figures(W / 'figs', small=True, only=['nope'])",
            "error",
            ["only", "nope"],
            None,
        ),
        (
            "ng.studies.make_figures(W / 'figs', small=True, only='counts')",
            "either",
            ["only"],
            None,
        ),
        (
            "ng.studies.make_figures(W / 'figs', small='yes', only=['counts'])",
            "error",
            ["small"],
            None,
        ),
        (
            "ng.studies.make_figures(W / 'figs', small=True, data='/nonexistent/audit', "
            "only=['counts'])",
            "error",
            ["data", "/nonexistent/audit"],
            None,
        ),
        ("ng.validation.run_study([], ['graph'], 5)", "either", ["cases"], None),
        (
            "ng.validation.run_study(ng.validation.study_cases(60), ['nope'], 5)",
            "error",
            ["kinds", "nope"],
            None,
        ),
        (
            "ng.validation.run_study(ng.validation.study_cases(60), ['graph'], 0)",
            "error",
            ["k"],
            None,
        ),
    ]
    cases = _table_cases("studies", table, rng, count)
    for case in cases:
        case[3]["setup"] = "segs" if "seg" in case[1] else None
    return cases


# =============================================================================================
# Read-only values.

READONLY_OBJECTS = {
    # name: (expression building a fresh object, owner)
    "Mesh": ("ng.icosphere(1)", "mesh"),
    "Mesh(open)": ("ng.rectangle(1.0, 1.0, 4, 4)", "mesh"),
    "Operator": (
        "ng.laplacian(ng.rectangle(1.0, 1.0, 4, 4), 'fem_linear', boundary='dirichlet')",
        "cli",
    ),
    "Operator(levy_vallet)": ("ng.laplacian(ng.icosphere(1), 'levy_vallet')", "cli"),
    "Operator(fem_quadratic)": ("ng.laplacian(ng.icosphere(1), 'fem_quadratic')", "cli"),
    "Spectrum": ("ng.eigensolve(ng.laplacian(ng.icosphere(1)), 6)", "eigen"),
    "NodalDecomposition": (
        "ng.nodal_domains(ng.eigensolve(ng.laplacian(ng.icosphere(1)), 6), 3)",
        "nodal",
    ),
    "NodalSet": ("ng.nodal_set(ng.eigensolve(ng.laplacian(ng.icosphere(1)), 6), 3)", "nodal"),
    "Segmentation": (
        "ng.nodal_segmentation(ng.eigensolve(ng.laplacian(ng.icosphere(1)), 6), 3)",
        "nodal",
    ),
    "CutMesh": (
        "ng.cut_along_nodal_lines(ng.nodal_domains(ng.eigensolve(ng.laplacian(ng.icosphere(1)), 6),"
        " 3))",
        "nodal",
    ),
}
READONLY_ATTRS = {
    "Mesh": [
        "vertices",
        "faces",
        "edges",
        "face_edges",
        "edge_face_counts",
        "boundary_edges",
        "boundary_vertices",
        "vertex_components",
        "face_areas",
        "face_normals",
        "misoriented_edges",
    ],
    "Mesh(open)": ["boundary_edges", "boundary_vertices", "boundary_loops[0]", "face_areas"],
    "Operator": [
        "stiffness.data",
        "stiffness.indices",
        "stiffness.indptr",
        "mass.data",
        "dof_positions",
        "element_dofs",
        "boundary_dofs",
        "free_dofs",
        "function_mass.data",
        "mesh.face_areas",
    ],
    "Operator(levy_vallet)": [
        "eigenvector_scaling",
        "stiffness.data",
        "mass.data",
        "function_mass.data",
    ],
    "Operator(fem_quadratic)": ["dof_positions", "element_dofs", "stiffness.data"],
    "Spectrum": ["eigenvalues", "eigenvectors", "residuals"],
    "NodalDecomposition": [
        "values",
        "signs",
        "areas",
        "dof_labels",
        "face_labels",
        "boundary_lengths",
        "nodal_boundary_lengths",
        "n_boundary_loops",
        "adjacency",
        "adjacency_lengths",
        "pl_face_labels",
        "parent_face",
        "vertex_labels",
        "nodal_set.points",
        "nodal_set.segments",
    ],
    "NodalSet": [
        "points",
        "point_vertex",
        "point_edge",
        "segments",
        "segment_faces",
        "segment_lengths",
        "isolated_vertices",
        "zero_faces",
    ],
    "Segmentation": ["face_labels", "signs", "segment_areas"],
    "CutMesh": ["face_labels", "parent_face", "values", "signs", "snapped", "mesh.vertices"],
}
REBIND = {
    "Mesh": "vertices",
    "Mesh(open)": "face_areas",
    "Operator": "stiffness",
    "Spectrum": "eigenvalues",
    "NodalDecomposition": "areas",
    "Segmentation": "face_labels",
}
ALIASING = [
    "Mesh(vertices)",
    "Mesh(faces)",
    "Segmentation(face_labels)",
    "nodal_domains(values)",
    "Mesh.from_trimesh",
    "Mesh.to_trimesh",
    "clean_mesh(vertices)",
]


_SPEC23 = "ng.eigensolve(ng.laplacian(ng.icosphere(2)), 12)"
_RM23 = "retrieval.retrieval_measures(np.random.default_rng(0).random((6, 6)), [0, 0, 1, 1, 2, 2])"
#: The values of issue 23's API (their own category; the issue-22 read-only cases unchanged).
READONLY_OBJECTS23 = {
    "GraphSequence": (f"ng.graph_sequence({_SPEC23})", "graphs"),
    "CriticalPoints": (f"ng.critical_points({_SPEC23}, 5)", "critical"),
    "CriticalCounts": (f"ng.critical_counts({_SPEC23})", "critical"),
    "Descriptor": (f"ng.describe({_SPEC23}, 'nodal_graph', k=10, bands=3)", "descriptors"),
    "Descriptor(fusion)": (
        "ng.describe(ng.eigensolve(ng.laplacian(ng.icosphere(3)), 101), 'fusion', "
        "kinds=['shape_dna', 'critical_counts'])",
        "descriptors",
    ),
    "RetrievalMeasures": (_RM23, "retrieval.metrics"),
    "Evaluation": (
        "retrieval.evaluate({'a': np.random.default_rng(0).random((6, 6))}, [0, 0, 1, 1, 2, 2])",
        "retrieval.index / evaluate",
    ),
}
READONLY_ATTRS23 = {
    "GraphSequence": ["indices", "eigenvalues", "n_domains", "n_edges", "n_positive"],
    "CriticalPoints": ["minima", "maxima", "saddles", "saddle_multiplicities"],
    "CriticalCounts": ["indices", "eigenvalues", "n_minima", "n_saddles", "n_critical"],
    "Descriptor": ["arrays['bands']", "arrays['n_domains']", "arrays['scaled_eigenvalues']"],
    "Descriptor(fusion)": ["members[0].arrays['values']", "members[1].arrays['bands']"],
    "RetrievalMeasures": [
        "queries.indices",
        "queries.first_tier",
        "queries.precision_recall",
        "overall.precision_recall",
        "class_average.precision_recall",
        "excluded_queries",
        "recall_levels",
    ],
    "Evaluation": ["labels", "queries", "distances['a']", "measures['a'].overall.precision_recall"],
}
REBIND23 = {
    "GraphSequence": "indices",
    "CriticalPoints": "minima",
    "Descriptor": "arrays",
    "RetrievalMeasures": "overall",
    "Evaluation": "measures",
}


def gen_readonly23(rng, count):
    cases = []
    for obj, attrs in READONLY_ATTRS23.items():
        owner = READONLY_OBJECTS23[obj][1]
        for attr in attrs + ["*"]:
            params = {"obj": obj, "attr": attr, "owner": owner}
            what = (
                f"{obj}: write every array attribute" if attr == "*" else f"{obj}.{attr}[...] = x"
            )
            cases.append((f"read-only: {what}", what, "readonly", params, 30.0))
        if obj in REBIND23:
            params = {"obj": obj, "attr": REBIND23[obj], "owner": owner, "rebind": True}
            what = f"{obj}.{REBIND23[obj]} = x"
            cases.append((f"read-only: {what}", what, "readonly", params, 30.0))
    return cases[:count]


def gen_readonly(rng, count):
    cases = []
    for obj, attrs in READONLY_ATTRS.items():
        owner = READONLY_OBJECTS[obj][1]
        for attr in attrs + ["*"]:
            params = {"obj": obj, "attr": attr, "owner": owner}
            what = (
                f"{obj}: write every array attribute" if attr == "*" else f"{obj}.{attr}[...] = x"
            )
            cases.append((f"read-only: {what}", what, "readonly", params, 30.0))
        if obj in REBIND:
            params = {"obj": obj, "attr": REBIND[obj], "owner": owner, "rebind": True}
            what = f"{obj}.{REBIND[obj]} = x"
            cases.append((f"read-only: {what}", what, "readonly", params, 30.0))
    for name in ALIASING:
        owner = "nodal" if "Segmentation" in name or "nodal" in name else "mesh"
        params = {"obj": name, "attr": "alias", "owner": owner}
        what = f"{name}: the caller's array changed afterwards"
        if name == "Mesh.to_trimesh":
            what = "Mesh.to_trimesh(): the trimesh returned can be edited without changing the mesh"
        cases.append((f"read-only: {what}", what, "readonly", params, 30.0))
    return cases[:count]


def _get(obj, path):
    for part in re.findall(r"[A-Za-z_]+|\[\d+\]|\['\w+'\]", path):
        if part.startswith("['"):
            obj = obj[part[2:-2]]
        elif part.startswith("["):
            obj = obj[int(part[1:-1])]
        else:
            obj = getattr(obj, part)
    return obj


def _try_write(obj, path, label):
    import scipy.sparse as sp

    arr = _get(obj, path)
    if sp.issparse(arr):
        arr = arr.data
    if not isinstance(arr, np.ndarray):
        return "valid", f"{label}.{path} is {type(arr).__name__}, not an array"
    if arr.size == 0:
        return "valid", f"{label}.{path} is empty"
    old = arr.flat[0].copy()
    new = (not old) if arr.dtype == bool else old + 1
    try:
        arr.flat[0] = new
    except ValueError as exc:
        if "read-only" in str(exc):
            return "error", f"ValueError: {exc}"
        return "leaked", f"ValueError: {_short(exc)}"
    again = _get(obj, path)
    again = again.data if sp.issparse(again) else again
    if np.asarray(again).flat[0] != old:
        return "wrong", f"{label}.{path}[0] = {new!r} succeeded and the value keeps the change"
    return "valid", f"{label}.{path} is a fresh array each time (writing it changes nothing)"


def run_readonly(ng, judge, params, work):
    import dataclasses

    obj_name, attr = params["obj"], params["attr"]
    names = dict(_EVAL_NAMES, ng=ng)
    if obj_name in READONLY_OBJECTS23:
        import retrieval

        names["retrieval"] = retrieval
    if attr == "alias":
        return _run_aliasing(ng, obj_name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        obj = eval({**READONLY_OBJECTS, **READONLY_OBJECTS23}[obj_name][0], names)  # noqa: S307
    if params.get("rebind"):
        try:
            setattr(obj, attr, None)
        except dataclasses.FrozenInstanceError as exc:
            return "error", f"FrozenInstanceError: {exc}"
        except Exception as exc:  # noqa: BLE001
            return "leaked", f"{type(exc).__name__}: {_short(exc)}"
        return "wrong", f"{obj_name}.{attr} = None succeeded"
    if attr != "*":
        return _try_write(obj, attr, obj_name)
    writable = []
    for name in sorted(dir(obj)):
        if name.startswith("_"):
            continue
        try:
            member = getattr(obj, name)
        except Exception:  # noqa: BLE001 - a property that needs arguments or fails: not an array
            continue
        paths = []
        import scipy.sparse as sp

        if isinstance(member, np.ndarray) or sp.issparse(member):
            paths = [name]
        elif isinstance(member, (list, tuple)) and member and isinstance(member[0], np.ndarray):
            paths = [f"{name}[0]"]
        for path in paths:
            result, _ = _try_write(obj, path, obj_name)
            if result == "wrong":
                writable.append(path)
    if writable:
        return "wrong", f"writable and kept: {', '.join(writable)}"
    return "error", "every array attribute refuses writes or is a fresh copy"


def _run_aliasing(ng, name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = ng.icosphere(1)
        v, f = np.array(base.vertices), np.array(base.faces)
        if name == "Mesh(vertices)":
            m = ng.Mesh(v, f)
            v[:] = 0.0
            changed = not np.array_equal(m.vertices, base.vertices)
        elif name == "Mesh(faces)":
            m = ng.Mesh(v, f)
            f[:] = f[:, ::-1]
            changed = not np.array_equal(m.faces, base.faces)
        elif name == "Segmentation(face_labels)":
            labels = np.arange(base.n_faces) % 3
            seg = ng.Segmentation(base, labels)
            labels[:] = 0
            changed = seg.face_labels.max() == 0
        elif name == "nodal_domains(values)":
            values = base.vertices[:, 0] - 0.1
            dec = ng.nodal_domains(base, values=values)
            values *= -1
            changed = not np.array_equal(dec.values, -values)
        elif name == "Mesh.from_trimesh":
            import trimesh

            tm = trimesh.Trimesh(v.copy(), f.copy(), process=False)
            m = ng.Mesh.from_trimesh(tm)
            tm.vertices[:] = 0.0
            changed = not np.array_equal(m.vertices, base.vertices)
        elif name == "Mesh.to_trimesh":
            tm = base.to_trimesh()
            try:
                tm.vertices[0] = tm.vertices[0] + 1.0
            except ValueError as exc:
                return "refused", f"the trimesh of to_trimesh() cannot be edited ({exc})"
            changed = not np.array_equal(base.vertices, v)
        else:
            out = ng.clean_mesh(v, f)[0]
            out[:] = 0.0
            changed = not np.array_equal(v, base.vertices)
    if changed:
        return "wrong", f"{name}: changing the caller's array afterwards changed the value"
    return "valid", f"{name}: the value holds its own copy"


# =============================================================================================
# Command lines (subprocesses in a fresh folder).

PROGRAMS = {
    "demo": ("nodalgraph-demo", "nodalgraph.demo"),
    "validation": ("nodalgraph-validation", "nodalgraph.validation"),
    "studies": ("nodalgraph-studies", "nodalgraph.studies"),
}
_DEMO_OK = ["eigenfunctions.png", "nodal_domains.png", "segmentation.ply", "eigenvalues.txt"]
CLI_CASES = [
    ("demo", ["--k", "100000", "--out", "o"], "usage", ["--k"], []),
    ("demo", ["--k", "0", "--out", "o"], "usage", ["--k"], []),
    ("demo", ["--k", "1", "--out", "o"], "usage", ["--k"], []),
    ("demo", ["--k", "-3", "--out", "o"], "usage", ["--k"], []),
    ("demo", ["--k", "x"], "usage", ["--k"], []),
    ("demo", ["--k", "2.5"], "usage", ["--k"], []),
    ("demo", ["--k", "99999999999999999999999", "--out", "o"], "usage", ["--k"], []),
    ("demo", ["--shape", "nope"], "usage", ["--shape"], []),
    ("demo", ["--kind", "nope"], "usage", ["--kind"], []),
    ("demo", ["--seed", "x"], "usage", ["--seed"], []),
    ("demo", ["--seed", "-1", "--out", "o"], "usage", ["--seed"], []),
    ("demo", ["--out", "plain"], "usage", ["--out", "plain"], []),
    ("demo", ["--out", ""], "usage", ["--out"], []),
    ("demo", ["--out", "plain/sub"], "usage", ["--out", "plain", "plain/sub"], []),
    ("demo", ["--out", "/proc/audit"], "usage", ["--out", "/proc/audit"], []),
    ("demo", ["--bogus"], "usage", ["--bogus"], []),
    (
        "demo",
        ["--shape", "sphere", "--kind", "graph", "--k", "3", "--out", "o"],
        "ok",
        [],
        _DEMO_OK,
    ),
    (
        "validation",
        ["--k", "100000", "--kinds", "graph", "--vertices", "60", "--quiet", "--out", "o"],
        "fail",
        ["--k", "k"],
        [],
    ),
    ("validation", ["--kinds", "nope", "--out", "o"], "usage", ["--kinds", "nope"], []),
    ("validation", ["--k", "0", "--out", "o"], "usage", ["--k"], []),
    ("validation", ["--k", "-1", "--out", "o"], "usage", ["--k"], []),
    ("validation", ["--vertices", "0", "--out", "o"], "usage", ["--vertices"], []),
    ("validation", ["--vertices", "-5", "--out", "o"], "usage", ["--vertices"], []),
    ("validation", ["--vertices", "1000000000000", "--out", "o"], "usage", ["--vertices"], []),
    ("validation", ["--boundary", "x"], "usage", ["--boundary"], []),
    ("validation", ["--out", "plain"], "usage", ["--out", "plain"], []),
    ("validation", ["--out", ""], "usage", ["--out"], []),
    ("validation", ["--out", "plain/sub"], "usage", ["--out", "plain", "plain/sub"], []),
    ("validation", ["--out", "/proc/audit"], "usage", ["--out", "/proc/audit"], []),
    ("validation", ["--bogus"], "usage", ["--bogus"], []),
    (
        "validation",
        ["--k", "4", "--kinds", "graph", "--vertices", "60", "--quiet", "--out", "o"],
        "ok",
        [],
        ["table.md", "errors.csv"],
    ),
    ("studies", [], "usage", ["--out"], []),
    ("studies", ["--out", "o", "--only", "nope"], "usage", ["--only", "nope"], []),
    ("studies", ["--out", "o", "--only", ""], "usage", ["--only"], []),
    ("studies", ["--out", "o", "--only", "lengths,nope"], "usage", ["--only", "nope"], []),
    ("studies", ["--out", "plain", "--small", "--only", "counts"], "usage", ["--out", "plain"], []),
    ("studies", ["--out", "", "--small", "--only", "counts"], "usage", ["--out"], []),
    (
        "studies",
        ["--out", "plain/sub", "--small", "--only", "counts"],
        "usage",
        ["--out", "plain", "plain/sub"],
        [],
    ),
    (
        "studies",
        ["--out", "o", "--data", "/nonexistent/audit", "--small", "--only", "counts"],
        "usage",
        ["--data", "/nonexistent/audit"],
        [],
    ),
    (
        "studies",
        ["--out", "o", "--cache", "plain/x", "--small", "--only", "counts"],
        "usage",
        ["--cache", "plain", "plain/x"],
        [],
    ),
    (
        "studies",
        ["--out", "/proc/audit", "--small", "--only", "counts"],
        "usage",
        ["--out", "/proc/audit"],
        [],
    ),
    ("studies", ["--bogus", "--out", "o"], "usage", ["--bogus"], []),
    ("studies", ["--out", "o", "--small", "--only", "counts"], "ok", [], []),
]


CHEAP_FLAGS = {
    "demo": [("--shape", ["sphere"]), ("--kind", ["graph"]), ("--k", ["3"])],
    "validation": [("--k", ["4"]), ("--kinds", ["graph"]), ("--vertices", ["60"]), ("--quiet", [])],
    "studies": [("--small", [])],
}


def gen_cli(rng, count):
    cases = []
    table = CLI_CASES
    if count < len(table):
        table = [table[i] for i in sorted(rng.choice(len(table), count, replace=False))]
    for prog, args, expect, names, files in table:
        if expect != "ok":
            # Cheap values for the flags a case does not test, so that a run that should have
            # been refused and is not ends in seconds (and is reported), not at the timeout.
            for flag, default in CHEAP_FLAGS[prog]:
                if flag not in args:
                    args = [*args, flag, *default]
        form = "script" if rng.random() < 0.5 else "module"
        shown = PROGRAMS[prog][0] if form == "script" else f"python -m {PROGRAMS[prog][1]}"
        summary = shown + " " + " ".join(repr(a) if a == "" or " " in a else a for a in args)
        params = {
            "prog": prog,
            "args": args,
            "expect": expect,
            "names": names,
            "files": files,
            "form": form,
            "memory": 6 << 30,
        }
        timeout = 240.0 if expect in ("ok", "fail") else 120.0
        group = f"{prog} {' '.join(repr(a) if a == '' else a for a in args)}"
        cases.append((f"command lines: {group}", summary, "cli", params, timeout))
    return cases


def run_cli(ng, judge, params, work: Path):
    script, module = PROGRAMS[params["prog"]]
    if params["form"] == "script":
        exe = shutil.which(script) or str(Path(sys.executable).with_name(script))
        cmd = [exe, *params["args"]]
    else:
        cmd = [sys.executable, "-m", module, *params["args"]]
    (work / "plain").write_bytes(b"a regular file\n")
    environ = dict(os.environ, MPLBACKEND="Agg")
    try:
        proc = subprocess.run(
            cmd, cwd=work, env=environ, capture_output=True, text=True, timeout=params["timeout"]
        )
    except subprocess.TimeoutExpired:
        return "hang", f"no exit within {params['timeout']:.0f} s"
    rc, err = proc.returncode, proc.stderr
    left = sorted(str(p.relative_to(work)) for p in work.rglob("*") if p.name != "plain")
    if rc < 0:
        return "crash", f"killed by {signal.Signals(-rc).name}"
    tail = _short(err.strip().splitlines()[-1] if err.strip() else "", 140)
    if "Traceback" in err:
        return "leaked", f"exit {rc} with a traceback: {tail}"
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
    expect = params["expect"]
    if expect == "ok":
        missing = [f for f in params["files"] if not (work / "o" / f).is_file()]
        if rc != 0:
            return "refused", f"exit {rc}: {tail}"
        if missing:
            return "wrong", f"exit 0 but {missing} not written"
        return "valid", f"exit 0, wrote {len(left)} files"
    if rc == 0:
        return "wrong", f"exit 0 for a run that should fail (stderr: {tail!r}; left {left[:3]})"
    if expect == "usage" and rc != 2:
        return "leaked", f"exit {rc}, not 2: {tail}"
    if len(lines) != 1:
        return "leaked", f"exit {rc} with {len(lines)} message lines on stderr: {tail}"
    if params["names"] and not any(n.lower() in lines[0].lower() for n in params["names"]):
        return "leaked", f"exit {rc}, message names none of {params['names']}: {tail}"
    if expect == "usage" and left:
        return "wrong", f"exit {rc} ({tail}) but left {left[:4]} behind"
    return "error", f"exit {rc}: {tail}"


# =============================================================================================
# Issue 23's API: decomposition graphs, critical points, descriptors, retrieval measures.
# (The 2026-12-21 audit2 run; these categories come after "files", so the case ids of the
# issue-22 categories are unchanged by them.)

_ENV23: dict = {}


def env23(ng):
    """The objects of the issue-23 expressions (built once a worker, on top of `env`)."""
    if _ENV23:
        return _ENV23
    base = env(ng)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m1, m3 = base["M1"], base["M3"]
        # Two closed components, far apart (one sphere moved by 5 along x).
        far = np.vstack([m1.vertices, m1.vertices * 0.7 + [5.0, 0.0, 0.0]])
        two = ng.Mesh(far, np.vstack([m1.faces, m1.faces + m1.n_vertices]), name="two spheres")
        s_two = ng.eigensolve(ng.laplacian(two, "fem_linear"), 10)
        # An open surface under Neumann conditions, a P2 and a P3 spectrum.
        r = base["R"]
        s_open = ng.eigensolve(ng.laplacian(r, "fem_linear"), 8)
        s_cubic = ng.eigensolve(ng.laplacian(m1, "fem_cubic"), 10)
        # An ellipsoid and the sphere at 642 vertices, k = 31: descriptors with k <= 30.
        ell = ng.Mesh(m3.vertices * [1.0, 1.3, 0.8], m3.faces, name="ellipsoid")
        sk = ng.eigensolve(base["O3"], 31)
        se = ng.eigensolve(ng.laplacian(ell, "fem_linear"), 31)
        small = {"k": 20, "bands": 4}
        da = ng.describe(sk, "nodal_graph", **small)
        db = ng.describe(se, "nodal_graph", **small)
        dna = ng.describe(sk, "shape_dna", n_eigenvalues=20)
        dnb = ng.describe(se, "shape_dna", n_eigenvalues=20)
        hka = ng.describe(sk, "hks", k=20)
        seq = ng.graph_sequence(base["S"])
        rng = np.random.default_rng(23)
        pts = rng.normal(size=(8, 3))
        dm = np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1))
    _ENV23.update(
        TWO=two,
        STWO=s_two,
        SOPEN=s_open,
        SCUB=s_cubic,
        ELL=ell,
        SK=sk,
        SE=se,
        DA=da,
        DB=db,
        DNA=dna,
        DNB=dnb,
        HKA=hka,
        GS=seq,
        JS=seq.to_json(),
        DM=dm,
        L8=np.array(["a", "a", "b", "b", "b", "c", "c", "a"]),
        I8=np.array([0, 0, 1, 1, 1, 2, 2, 0]),
        json=json,
    )
    return _ENV23


def _json_edit(text: str, path: str, new) -> str:
    """The JSON text with the value at `path` (keys and indices joined by '/') replaced; a
    `new` of the string ``"<delete>"`` removes it."""
    document = json.loads(text)
    *parents, last = [int(p) if p.lstrip("-").isdigit() else p for p in path.split("/")]
    node = document
    for key in parents:
        node = node[key]
    if new == "<delete>":
        del node[last]
    else:
        node[last] = new
    return json.dumps(document)


def _dict_edit(data: dict, path: str, new) -> dict:
    data = json.loads(json.dumps(data))
    *parents, last = [int(p) if p.lstrip("-").isdigit() else p for p in path.split("/")]
    node = data
    for key in parents:
        node = node[key]
    if new == "<delete>":
        del node[last]
    else:
        node[last] = new
    return data


def _sequence_problem(seq, ng) -> str | None:
    """Invariants of a GraphSequence: the node areas and the nodal area make the surface area,
    each G_i of an eigenfunction is bipartite by sign, the index and eigenvalue agree."""
    import networkx as nx

    if not isinstance(seq, ng.GraphSequence):
        return f"returned {type(seq).__name__}"
    for i, lam, g in zip(seq.indices.tolist(), seq.eigenvalues.tolist(), seq.graphs, strict=True):
        if g.graph["index"] != i or g.graph["eigenvalue"] != lam:
            return f"G_{i}'s index/eigenvalue attributes disagree with the sequence's"
        areas = sum(a for _, a in g.nodes(data="area")) + g.graph["nodal_area"]
        if not abs(areas - seq.area) <= 1e-9 * seq.area:
            return f"G_{i}: node areas + nodal_area = {areas!r}, surface area {seq.area!r}"
        if any(a <= 0 for _, a in g.nodes(data="area")):
            return f"G_{i}: a node of area <= 0"
        if any(g.nodes[d]["sign"] == g.nodes[e]["sign"] for d, e in g.edges()):
            return f"G_{i}: adjacent domains of the same sign (an eigenfunction's graph)"
        if not (1 <= i):
            return f"index {i} is not 1-based"
        if g.number_of_nodes() and not nx.is_bipartite(g):
            return f"G_{i} is not bipartite"
    return None


def _critical_problem(cp, ng) -> str | None:
    """Banchoff's identity: n_max - n_sad + n_min = chi under "sublevel" (every mesh)."""
    if not isinstance(cp, ng.CriticalPoints):
        return f"returned {type(cp).__name__}"
    chi = cp.mesh.euler_characteristic
    if cp.euler_characteristic != chi:
        return f"euler_characteristic {cp.euler_characteristic} but the mesh's chi is {chi}"
    if cp.boundary == "sublevel" and cp.n_maxima - cp.n_saddles + cp.n_minima != chi:
        return f"n_max - n_sad + n_min = {cp.n_maxima - cp.n_saddles + cp.n_minima}, chi = {chi}"
    for name in ("minima", "maxima", "saddles"):
        ids = getattr(cp, name)
        if ids.size and (ids.min() < 0 or ids.max() >= cp.mesh.n_vertices):
            return f"{name} holds ids outside the mesh"
    if np.intersect1d(cp.minima, cp.maxima).size and cp.mesh.n_vertices > 1:
        return "a vertex both a minimum and a maximum"
    return None


def _counts_problem(cc, ng) -> str | None:
    if not isinstance(cc, ng.CriticalCounts):
        return f"returned {type(cc).__name__}"
    implied = cc.n_maxima - cc.n_saddles + cc.n_minima
    if (
        cc.boundary == "sublevel"
        and cc.indices.size
        and not (implied == cc.euler_characteristic).all()
    ):
        return f"n_max - n_sad + n_min {implied.tolist()} != chi {cc.euler_characteristic}"
    return None


def _descriptor_problem(d, ng) -> str | None:
    if not isinstance(d, ng.Descriptor):
        return f"returned {type(d).__name__}"
    for m in (d, *d.members):
        for name, array in m.arrays.items():
            if not np.isfinite(array).all():
                return f"{m.kind} array {name!r} holds NaN or infinite values"
    try:
        zero = ng.descriptor_distance(d, d)
    except ng.NodalGraphError as exc:
        return f"descriptor_distance(d, d) refused: {_short(exc)}"
    if not zero == 0.0:
        return f"descriptor_distance(d, d) = {zero!r}, not 0"
    return None


def _checks23(ng, kind, names):
    """The check functions of the issue-23 expressions (`_checks` asks here first)."""
    if kind == "sequence":
        return lambda seq, caught: _sequence_problem(seq, ng)
    if kind == "sequence_roundtrip":

        def check(seq, caught):
            problem = _sequence_problem(seq, ng)
            if problem:
                return problem
            back = ng.GraphSequence.from_json(seq.to_json())
            if back.to_json() != seq.to_json():
                return "from_json(to_json()) differs"
            return None

        return check
    if kind == "graph":

        def check(g, caught):
            import networkx as nx

            if not isinstance(g, nx.Graph):
                return f"returned {type(g).__name__}"
            areas = sum(a for _, a in g.nodes(data="area")) + g.graph["nodal_area"]
            if not abs(areas - g.graph["area"]) <= 1e-9 * g.graph["area"]:
                return f"node areas + nodal_area = {areas!r}, surface area {g.graph['area']!r}"
            return None

        return check
    if kind == "critical":
        return lambda cp, caught: _critical_problem(cp, ng)
    if kind == "counts":
        return lambda cc, caught: _counts_problem(cc, ng)
    if kind == "descriptor":
        return lambda d, caught: _descriptor_problem(d, ng)
    if kind == "finite":
        return lambda x, caught: (
            None if np.isfinite(np.asarray(x, dtype=float)).all() else f"non-finite: {x!r}"
        )
    if kind == "html_escaped":

        def check(path, caught):
            text = Path(path).read_text(encoding="utf-8")
            if "<script>alert(1)</script>" in text:
                return "a model name reached the HTML unescaped (script injection)"
            return None

        return check
    if kind == "zero":
        return lambda x, caught: None if abs(float(x)) <= 1e-12 else f"{x!r}, not 0"
    if kind == "small":
        # Invariances "to the solver's tolerance": 1e-6 of the distance between two shapes.
        return lambda x, caught: (
            None if abs(float(x)) <= 1e-6 else f"{x!r} of a between-shape distance"
        )
    if kind == "true":
        return lambda x, caught: None if x is True else str(x)
    if kind == "json":
        return lambda x, caught: json.dumps(x, allow_nan=False) and None
    if kind == "metric_matrix":

        def check(m, caught):
            m = np.asarray(m)
            if m.ndim != 2 or m.shape[0] != m.shape[1]:
                return f"shape {m.shape}"
            if not np.isfinite(m).all() or (m < 0).any():
                return "non-finite or negative distances"
            if not np.allclose(m, m.T, rtol=1e-12, atol=0):
                return "not symmetric"
            if np.abs(np.diag(m)).max() > 1e-12 * max(m.max(), 1e-300):
                return "non-zero diagonal"
            return None

        return check
    if kind == "retrieval":

        def check(r, caught):
            import retrieval

            if not isinstance(r, retrieval.RetrievalMeasures):
                return f"returned {type(r).__name__}"
            for field in ("nearest_neighbor", "first_tier", "second_tier", "dcg"):
                v = getattr(r.overall, field)
                if not 0 <= v <= 1:
                    return f"overall.{field} = {v!r} outside [0, 1]"
            return None

        return check
    return None


def _brute_measures(d, labels):
    """Per query: NN, FT, ST, E(32), DCG, AP by the PSB definitions, by a plain sort."""
    n = len(labels)
    out = []
    for q in range(n):
        others = [j for j in range(n) if j != q]
        order = sorted(others, key=lambda j: (d[q][j], j))
        rel = [1 if labels[j] == labels[q] else 0 for j in order]
        r = sum(rel)
        if r == 0:
            out.append(None)
            continue
        m = min(32, n - 1)
        hits_m = sum(rel[:m])
        dcg = rel[0] + sum(rel[i] / math.log2(i + 1) for i in range(1, len(rel)))
        ideal = 1 + sum(1 / math.log2(j) for j in range(2, r + 1))
        found, precisions = 0, []
        for rank, g in enumerate(rel, 1):
            if g:
                found += 1
                precisions.append(found / rank)
        out.append(
            (
                rel[0],
                sum(rel[:r]) / r,
                sum(rel[: 2 * r]) / r,
                2 * hits_m / (m + r),
                dcg / ideal,
                sum(precisions) / r,
            )
        )
    return out


RETRIEVAL_VARIANTS = ["ties", "floats", "asymmetric", "singletons", "inf", "relabel", "int_str"]


def gen_retrieval_random(rng, count):
    cases = []
    for n in range(count):
        variant = RETRIEVAL_VARIANTS[n % len(RETRIEVAL_VARIANTS)]
        size = int(rng.integers(2, 40))
        params = {"variant": variant, "n": size, "seed": int(rng.integers(2**31))}
        cases.append(
            (f"retrieval: random matrices, {variant}", f"{variant} n={size}", "retrieval_random",
             params, 45.0)
        )  # fmt: skip
    return cases


def run_retrieval_random(ng, judge, params, work):
    import retrieval

    rng = np.random.default_rng(params["seed"])
    n, variant = params["n"], params["variant"]
    n_classes = int(rng.integers(1, max(2, n // 2) + 1))
    labels = rng.integers(0, n_classes, n)
    if variant == "singletons":
        labels = np.arange(n)
        labels[: max(2, n // 3)] = 0
    if variant in ("ties", "singletons", "relabel", "int_str"):
        d = rng.integers(0, 4, (n, n)).astype(float)
    else:
        d = rng.random((n, n))
    if variant != "asymmetric":
        d = np.triu(d, 1) + np.triu(d, 1).T
    if variant == "inf":
        d[rng.random((n, n)) < 0.2] = np.inf
    given = labels
    if variant == "relabel":
        given = np.array([f"class-{x:03d}" for x in labels])
    elif variant == "int_str":
        given = labels.astype(object)
    ref = _brute_measures(d.tolist(), labels.tolist())
    names = ["nearest_neighbor", "first_tier", "second_tier", "e_measure", "dcg",
             "average_precision"]  # fmt: skip

    def check(r, caught):
        evaluated = [q for q in range(n) if ref[q] is not None]
        if r.queries.indices.tolist() != evaluated:
            return f"evaluated queries {r.queries.indices.tolist()} vs {evaluated}"
        for column, name in enumerate(names):
            got = np.asarray(getattr(r.queries, name))
            want = np.array([ref[q][column] for q in evaluated])
            if not _close(got, want, rtol=1e-12, atol=1e-12):
                bad = int(np.flatnonzero(~np.isclose(got, want, rtol=1e-12, atol=1e-12))[0])
                return f"{name} of query {evaluated[bad]}: {got[bad]!r}, brute force {want[bad]!r}"
        return None

    expect = "either" if all(x is None for x in ref) else "valid"
    return judge(lambda: retrieval.retrieval_measures(d, given), ["labels"], expect, check)


CRITICAL_MESHES = ["sphere", "rectangle", "two", "cubic_sphere", "quadratic_sphere"]
CRITICAL_VALUES = ["normal", "rounded", "constant", "integers", "big_ints", "float32", "bool"]


def gen_critical_random(rng, count):
    cases = []
    for n in range(count):
        mesh = CRITICAL_MESHES[n % len(CRITICAL_MESHES)]
        values = CRITICAL_VALUES[(n // len(CRITICAL_MESHES)) % len(CRITICAL_VALUES)]
        boundary = "double" if rng.random() < 0.3 else "sublevel"
        params = {"mesh": mesh, "values": values, "boundary": boundary,
                  "seed": int(rng.integers(2**31))}  # fmt: skip
        cases.append(
            (f"critical: random functions on {mesh}", f"{mesh} {values} {boundary}",
             "critical_random", params, 45.0)
        )  # fmt: skip
    return cases


def _critical_source(ng, name):
    e, e23 = env(ng), env23(ng)
    return {
        "sphere": e["M2"],
        "rectangle": e["R"],
        "two": e23["TWO"],
        "cubic_sphere": e23["SCUB"].operator,
        "quadratic_sphere": e["OQ"],
    }[name]


def run_critical_random(ng, judge, params, work):
    rng = np.random.default_rng(params["seed"])
    source = _critical_source(ng, params["mesh"])
    n = source.n_vertices if isinstance(source, ng.Mesh) else source.n_dofs
    kind = params["values"]
    f = rng.normal(size=n)
    if kind == "rounded":
        f = np.round(f, 1)
    elif kind == "constant":
        f = np.full(n, 2.5)
    elif kind == "integers":
        f = rng.integers(-3, 4, n)
    elif kind == "big_ints":
        f = rng.integers(2**62, 2**62 + 4, n, dtype=np.int64)
    elif kind == "float32":
        f = f.astype(np.float32)
    elif kind == "bool":
        f = rng.random(n) < 0.5
    boundary = params["boundary"]
    untied = kind in ("normal", "float32") and np.unique(f).size == n

    def check(cp, caught):
        problem = _critical_problem(cp, ng)
        if problem:
            return problem
        if boundary == "double":
            on = np.zeros(cp.mesh.n_vertices, dtype=bool)
            on[cp.mesh.boundary_vertices] = True
            w = np.where(on, 1, 2)
            total = (
                w[cp.maxima].sum() - (w[cp.saddles] * cp.saddle_multiplicities).sum()
                + w[cp.minima].sum()
            )  # fmt: skip
            if total != 2 * cp.mesh.euler_characteristic:
                return f"double: weighted sum {total} != 2 chi {2 * cp.mesh.euler_characteristic}"
        if not untied:
            return None
        if isinstance(source, ng.Mesh):
            # Renumbering: the same critical vertices, renamed (no ties: SoS plays no part).
            perm = rng.permutation(n)
            inverse = np.argsort(perm)
            moved = ng.Mesh(source.vertices[perm], inverse[source.faces])
            again = ng.critical_points(moved, f[perm], boundary=boundary)
            for name in ("minima", "maxima", "saddles"):
                if not np.array_equal(np.sort(perm[getattr(again, name)]), getattr(cp, name)):
                    return f"{name} change under a renumbering of the vertices"
        if cp.mesh.is_closed or boundary == "double":
            flipped = ng.critical_points(source, -f, boundary=boundary)
            if not (
                np.array_equal(flipped.minima, cp.maxima)
                and np.array_equal(flipped.maxima, cp.minima)
                and np.array_equal(flipped.saddles, cp.saddles)
            ):
                return "critical points of -f are not those of f with minima and maxima swapped"
        return None

    call = lambda: ng.critical_points(source, f, boundary=boundary)  # noqa: E731
    return judge(call, ["values"], "valid", check)


GRAPH_MESHES = ["sphere", "rectangle", "two", "cubic_sphere", "quadratic_sphere", "dirichlet"]
GRAPH_VALUES = ["normal", "smooth", "zeros", "tiny", "huge", "one_sign"]


def gen_graph_random(rng, count):
    cases = []
    for n in range(count):
        mesh = GRAPH_MESHES[n % len(GRAPH_MESHES)]
        values = GRAPH_VALUES[(n // len(GRAPH_MESHES)) % len(GRAPH_VALUES)]
        params = {"mesh": mesh, "values": values, "seed": int(rng.integers(2**31))}
        cases.append(
            (f"graphs: random functions on {mesh}", f"{mesh} {values}", "graph_random", params,
             45.0)
        )  # fmt: skip
    return cases


def run_graph_random(ng, judge, params, work):
    import networkx as nx

    rng = np.random.default_rng(params["seed"])
    e = env(ng)
    source = _critical_source(ng, params["mesh"]) if params["mesh"] != "dirichlet" else e["OD"]
    op = source if isinstance(source, ng.Operator) else ng.laplacian(source, "fem_linear")
    n = op.n_dofs
    dofs = ng.dof_mesh(op)[0].vertices if op.order > 1 else op.mesh.vertices
    kind = params["values"]
    f = rng.normal(size=n)
    if kind == "smooth":
        a = rng.normal(size=3)
        f = np.sin(3 * dofs @ a) + 0.1
    elif kind == "zeros":
        f = np.round(rng.normal(size=n))
    elif kind == "tiny":
        f = f * 1e-200
    elif kind == "huge":
        f = f * 1e200
    elif kind == "one_sign":
        f = np.abs(f) + 1
    if op.boundary == "dirichlet":
        f[op.boundary_dofs] = 0.0

    def check(g, caught):
        if not isinstance(g, nx.Graph):
            return f"returned {type(g).__name__}"
        total = sum(a for _, a in g.nodes(data="area")) + g.graph["nodal_area"]
        if not abs(total - op.mesh.area) <= 1e-9 * op.mesh.area:
            return f"node areas + nodal_area = {total!r}, mesh area {op.mesh.area!r}"
        if kind in ("tiny", "huge"):
            ref = ng.decomposition_graph(ng.nodal_domains(op, values=f / abs(f).max()))
            if not nx.utils.graphs_equal(nx.Graph(ref.edges()), nx.Graph(g.edges())) or [
                s for _, s in ref.nodes(data="sign")
            ] != [s for _, s in g.nodes(data="sign")]:
                return "the graph of c*f differs from that of f"
        if kind != "zeros" and not (f == 0).any():
            if any(g.nodes[a]["sign"] == g.nodes[b]["sign"] for a, b in g.edges()):
                return "adjacent domains of the same sign for a function without zeros"
        return None

    call = lambda: ng.decomposition_graph(ng.nodal_domains(op, values=f))  # noqa: E731
    return judge(call, [], "valid", check)


def _same_graph_counts(ng, mesh, k=21):
    """True when graph_sequence gives the same domain and edge counts on `mesh` and on a
    renumbering of it (the eigenvectors agree to rounding), else what differs."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        first = ng.graph_sequence(ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k))
        moved = _renumbered(ng, mesh)
        second = ng.graph_sequence(ng.eigensolve(ng.laplacian(moved, "fem_linear"), k))
    differ = np.flatnonzero(
        (first.n_domains != second.n_domains) | (first.n_edges != second.n_edges)
    )
    if differ.size == 0:
        return True
    i = differ[0]
    return (
        f"{differ.size} of {len(first)} G_i change under a renumbering of the vertices, e.g. "
        f"G_{first.indices[i]}: {first.n_domains[i]} vs {second.n_domains[i]} domains"
    )


def _renumbered(ng, mesh, seed=1):
    rng = np.random.default_rng(seed)
    perm = rng.permutation(mesh.n_vertices)
    inverse = np.argsort(perm)
    faces = inverse[mesh.faces][rng.permutation(mesh.n_faces)]
    return ng.Mesh(mesh.vertices[perm], faces, name=f"{mesh.name} renumbered")


def _rotated(ng, mesh, s=1.0):
    c, t = math.cos(0.7), math.sin(0.7)
    rot = np.array([[c, -t, 0], [t, c, 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, c, t], [0, -t, c]]
    )
    return ng.Mesh(mesh.vertices @ rot.T * s + [3.0, -2.0, 1.0], mesh.faces, name="moved")


def _flipped(ng, spec, columns):
    """The spectrum with the eigenvectors of `columns` (0-based) negated."""
    v = np.array(spec.eigenvectors)
    v[:, columns] *= -1
    return ng.Spectrum(
        operator=spec.operator, eigenvalues=spec.eigenvalues, eigenvectors=v,
        residuals=spec.residuals, method=spec.method,
    )  # fmt: skip


GRAPHS_TABLE = [
    # decomposition_graph
    ("ng.decomposition_graph(D)", "valid", [], "graph"),
    ("ng.decomposition_graph(None)", "error", ["decomposition"], None),
    ("ng.decomposition_graph(S)", "error", ["decomposition"], None),
    ("ng.decomposition_graph(ng.nodal_domains(SQ, 5))", "valid", [], "graph"),
    ("ng.decomposition_graph(ng.nodal_domains(SCUB, 5))", "valid", [], "graph"),
    ("ng.decomposition_graph(ng.nodal_domains(SD, 1))", "valid", [], "graph"),
    ("ng.decomposition_graph(ng.nodal_domains(STWO, 3))", "valid", [], "graph"),
    ("ng.decomposition_graph(ng.nodal_domains(O2, values=np.ones(162)))", "valid", [], "graph"),
    (
        "ng.decomposition_graph(ng.nodal_domains(O2, values=np.zeros(162)))",
        "either",
        ["values"],
        "graph",
    ),
    # graph_sequence
    ("ng.graph_sequence(S)", "valid", [], "sequence_roundtrip"),
    ("ng.graph_sequence(SQ)", "valid", [], "sequence_roundtrip"),
    ("ng.graph_sequence(SCUB)", "valid", [], "sequence_roundtrip"),
    ("ng.graph_sequence(SD)", "valid", [], "sequence_roundtrip"),
    ("ng.graph_sequence(SOPEN)", "valid", [], "sequence_roundtrip"),
    ("ng.graph_sequence(STWO)", "valid", [], "sequence_roundtrip"),
    ("ng.graph_sequence(S, indices=[2, 3])", "valid", [], "sequence"),
    ("ng.graph_sequence(S, indices=np.array([2, 3], dtype=np.uint8))", "valid", [], "sequence"),
    ("ng.graph_sequence(S, indices=(np.int16(4),))", "valid", [], "sequence"),
    ("ng.graph_sequence(S, indices=range(2, 5))", "valid", [], "sequence"),
    ("ng.graph_sequence(S, indices=[])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[0])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[-1])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[11])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[2**70])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[2, 2])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[2.0])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[True])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=[nan])", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices='23')", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=3)", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=np.int64(3))", "error", ["indices"], None),
    ("ng.graph_sequence(S, indices=np.array([[2, 3]]))", "either", ["indices"], "sequence"),
    ("ng.graph_sequence(S, indices={2, 3})", "either", ["indices"], "sequence"),
    ("ng.graph_sequence(S, indices=np.array([2, 3], dtype=np.uint64))", "valid", [], "sequence"),
    ("ng.graph_sequence(S, indices=[np.uint64(2**63)])", "error", ["indices"], None),
    ("ng.graph_sequence(M2)", "error", ["spectrum"], None),
    ("ng.graph_sequence(None)", "error", ["spectrum"], None),
    ("ng.graph_sequence(ng.eigensolve(O2, 1))", "error", ["k", "indices"], None),
    ("ng.graphs.default_indices(STWO)", "valid", [], None),
    ("same_graph_counts(ELL)", "valid", [], "true"),
    ("same_graph_counts(moved(ELL, 2.0))", "valid", [], "true"),
    # GraphSequence JSON: hand-edited, truncated, hostile.
    ("ng.GraphSequence.from_json(JS)", "valid", [], "sequence"),
    ("ng.GraphSequence.from_json(JS.encode())", "valid", [], "sequence"),
    ("ng.GraphSequence.from_json(JS[: len(JS) // 2])", "error", ["JSON"], None),
    ("ng.GraphSequence.from_json(JS[:-1])", "error", ["JSON"], None),
    ("ng.GraphSequence.from_json('')", "error", ["JSON"], None),
    ("ng.GraphSequence.from_json(None)", "error", ["text"], None),
    ("ng.GraphSequence.from_json(3)", "error", ["text"], None),
    ("ng.GraphSequence.from_json(b'\\xff\\xfe')", "error", ["UTF-8", "text"], None),
    ("ng.GraphSequence.from_json('[' * 100000 + ']' * 100000)", "error", ["JSON", "text"], None),
    (
        "ng.GraphSequence.from_json('{\"a\":' * 100000 + '1' + '}' * 100000)",
        "error",
        ["JSON", "text"],
        None,
    ),
    ("ng.GraphSequence.from_json('[]')", "error", ["document"], None),
    ("ng.GraphSequence.from_json('NaN')", "error", ["document"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'area', 'NaN'))", "error", ["area"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'area', -1.0))", "error", ["area"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'area', '4.0'))", "error", ["area"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'area', '<delete>'))", "error", ["area"], None),
    (
        "ng.GraphSequence.from_json(JS.replace('\"area\": ', '\"area\": 1e999 * 0 + ', 1))",
        "error",
        ["JSON"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit_raw(JS, 'area', 'NaN'))", "error", ["area"], None),
    ("ng.GraphSequence.from_json(edit_raw(JS, 'area', 'Infinity'))", "error", ["area"], None),
    ("ng.GraphSequence.from_json(edit_raw(JS, 'area', '1e999'))", "error", ["area"], None),
    (
        "ng.GraphSequence.from_json(edit_raw(JS, 'area', '1' * 5000))",
        "error",
        ["area", "JSON"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit_raw(JS, 'area', '1' + '0' * 400))", "error", ["area"], None),
    # Version 2 is this nodalgraph's (2a06bbc); version 1 is read too (graphs v2 has its cases).
    ("ng.GraphSequence.from_json(edit(JS, 'version', 3))", "error", ["version"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'version', True))", "error", ["version"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'version', 1.0))", "either", ["version"], "sequence"),
    ("ng.GraphSequence.from_json(edit(JS, 'format', 'x'))", "error", ["format"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'operator_kind', 3))", "error", ["operator_kind"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'operator_kind', 'nope'))",
        "error",
        ["operator_kind"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'indices/0', 0))", "error", ["index", "indices"], None),
    (
        "ng.GraphSequence.from_json(edit(edit(JS, 'indices/0', -3), 'graphs/0/graph/index', -3))",
        "error",
        ["index", "indices"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(edit(JS, 'indices/0', 2**70), 'graphs/0/graph/index', "
        "2**70))",
        "error",
        ["index", "indices"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'indices/0', 2.0))", "error", ["indices"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'indices/0', '2'))", "error", ["indices"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'indices/0', True))", "error", ["indices"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'indices', [2, 2, 3, 4, 5, 6, 7, 8, 9]))",
        "error",
        ["indices"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'indices/-1', '<delete>'))", "error", ["indices"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'eigenvalues/0', None))", "error", ["eigenvalue"], None),
    (
        "ng.GraphSequence.from_json(edit(edit(JS, 'eigenvalues/0', -5.0), "
        "'graphs/0/graph/eigenvalue', -5.0))",
        "either",
        ["eigenvalue"],
        "sequence",
    ),
    (
        "ng.GraphSequence.from_json(edit(edit(JS, 'eigenvalues/0', 1e308), "
        "'graphs/0/graph/eigenvalue', 1e308))",
        "either",
        ["eigenvalue"],
        "sequence",
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/area', -1.0))",
        "error",
        ["area"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/area', 0.0))", "error", ["area"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/area', 1e300))",
        "error",
        ["area"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/area', '1'))", "error", ["area"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/area_fraction', 7.0))",
        "error",
        ["area_fraction"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/sign', 0))", "error", ["sign"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/sign', 1.0))", "error", ["sign"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/sign', True))",
        "error",
        ["sign"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/n_boundary_loops', -1))",
        "error",
        ["n_boundary_loops"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/boundary_length', -1.0))",
        "error",
        ["boundary_length"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/extreme_dof', -1))",
        "error",
        ["extreme_dof"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/extreme_dof', 2**80))",
        "error",
        ["extreme_dof"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/centroid', [0, 0]))",
        "error",
        ["centroid"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/centroid', [0, 0, 'x']))",
        "error",
        ["centroid"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/centroid', {'a': 1}))",
        "error",
        ["centroid"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/id', 5))", "error", ["id"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/id', '0'))", "error", ["id"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/0/extra', 1))", "error", ["extra"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes', []))",
        "error",
        ["nodes", "node"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/nodes/-1', '<delete>'))",
        "error",
        ["node", "nodes", "target", "source", "area"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/edges/0/source', 99))",
        "error",
        ["source"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/edges/0/length', -2.0))",
        "error",
        ["length"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/edges/0/length', 'NaN'))",
        "error",
        ["length"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/edges', []))",
        "either",
        ["edges", "edge"],
        "sequence",
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/directed', True))", "error", ["graphs"], None),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/graph/point_contacts', [[0, 0]]))",
        "error",
        ["point_contacts"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/graph/point_contacts', [[0, 1, 2]]))",
        "error",
        ["point_contacts"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(JS, 'graphs/0/graph/nodal_length', -1.0))",
        "error",
        ["nodal_length"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0/graph/area', 99.0))", "error", ["area"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs', [[]] * 9))", "error", ["graphs"], None),
    ("ng.GraphSequence.from_json(edit(JS, 'graphs/0', None))", "error", ["graphs"], None),
    ("ng.GraphSequence.read_json(W / 'nope.json')", "error", ["nope.json"], None),
    ("ng.GraphSequence.read_json(W)", "error", ["path", "nodalgraph-audit"], None),
    ("ng.GraphSequence.read_json(None)", "error", ["path"], None),
    ("ng.GraphSequence.read_json(W / 'plain')", "error", ["plain"], None),
    (
        "GS.write_json(W / 'g.json') and ng.GraphSequence.read_json(W / 'g.json')",
        "valid",
        [],
        "sequence",
    ),
    ("GS.write_json(W / 'g.txt')", "error", ["path", "json"], None),
    ("GS.write_json(W / 'plain' / 'g.json')", "error", ["path", "plain"], None),
    ("GS.write_json(None)", "error", ["path"], None),
    ("GS.graph(2)", "valid", [], None),
    ("GS.graph(np.int8(3))", "valid", [], None),
    ("GS.graph(2.0)", "error", ["index"], None),
    ("GS.graph(True)", "error", ["index"], None),
    ("GS.graph(1)", "error", ["index"], None),
    ("GS.graph('2')", "error", ["index"], None),
    (
        "ng.GraphSequence(indices=[2], eigenvalues=[1.0], graphs=[GS.graphs[0]], area=4.0, "
        "operator_kind='fem_linear')",
        "either",
        ["indices"],
        None,
    ),
    (
        "ng.GraphSequence(indices=[0], eigenvalues=[1.0], graphs=[GS.graphs[0]], area=4.0, "
        "operator_kind='fem_linear')",
        "error",
        ["indices"],
        None,
    ),
    (
        "ng.GraphSequence(indices=np.array([2**63], dtype=np.uint64), eigenvalues=[1.0], "
        "graphs=[GS.graphs[0]], area=4.0, operator_kind='fem_linear')",
        "error",
        ["indices"],
        None,
    ),
    (
        "ng.GraphSequence(indices=[2], eigenvalues=[nan], graphs=[GS.graphs[0]], area=4.0, "
        "operator_kind='fem_linear')",
        "error",
        ["eigenvalues"],
        None,
    ),
    (
        "ng.GraphSequence(indices=[2], eigenvalues=[1.0], graphs=[GS.graphs[0]], area=nan, "
        "operator_kind='fem_linear')",
        "error",
        ["area"],
        None,
    ),
    (
        "ng.GraphSequence(indices=[2], eigenvalues=[1.0], graphs=[None], area=1.0, "
        "operator_kind='fem_linear')",
        "error",
        ["graphs"],
        None,
    ),
    (
        "ng.GraphSequence(indices=[2, 3], eigenvalues=[1.0], graphs=[GS.graphs[0]], area=1.0, "
        "operator_kind='fem_linear')",
        "error",
        ["indices", "eigenvalues"],
        None,
    ),
    (
        "ng.GraphSequence(indices=[[2]], eigenvalues=[[1.0]], graphs=[GS.graphs[0]], area=1.0, "
        "operator_kind='fem_linear')",
        "error",
        ["indices"],
        None,
    ),
    ("ng.render_graph_sequence(S, W / 'g.png', indices=[2, 3])", "valid", [], "png"),
    ("ng.render_graph_sequence(STWO, W / 'g.png')", "valid", [], "png"),
    ("ng.render_graph_sequence(SCUB, W / 'g.png', indices=[2])", "valid", [], "png"),
    (
        "ng.render_graph_sequence(S, W / 'g.png', sequence=ng.graph_sequence(SK, [2, 3]))",
        "error",
        ["sequence", "spectrum"],
        None,
    ),
    (
        "ng.render_graph_sequence(S, W / 'g.png', indices=[2], columns=0)",
        "error",
        ["columns"],
        None,
    ),
    (
        "ng.render_graph_sequence(S, W / 'g.png', indices=[2], columns=np.uint8(2))",
        "valid",
        [],
        "png",
    ),
    (
        "ng.render_graph_sequence(S, W / 'g.png', indices=[2], columns=10**9)",
        "either",
        ["columns"],
        "png",
    ),
    ("ng.render_graph_sequence(S, W / 'g.png', indices=[2], size=nan)", "error", ["size"], None),
    ("ng.render_graph_sequence(S, W / 'g.png', indices=[2], size=-1)", "error", ["size"], None),
    ("ng.render_graph_sequence(S, W / 'g.png', indices=[2], size=1e6)", "error", ["size"], None),
    (
        "ng.render_graph_sequence(S, W / 'g.png', indices=[2], nodal_lines='no')",
        "error",
        ["nodal_lines"],
        None,
    ),
    (
        "ng.render_graph_sequence(S, W / 'g.png', indices=[2], sequence=GS)",
        "either",
        ["indices", "sequence"],
        "png",
    ),
    ("ng.render_graph_sequence(S, W / 'g.png', sequence='x')", "error", ["sequence"], None),
    ("ng.render_graph_sequence(M2, W / 'g.png')", "error", ["spectrum"], None),
    (
        "ng.render_graph_sequence(S, W / 'plain' / 'g.png', indices=[2])",
        "error",
        ["path", "plain"],
        None,
    ),
]

CRITICAL_TABLE = [
    ("ng.critical_points(M2, M2.vertices[:, 2])", "valid", [], "critical"),
    ("ng.critical_points(M2, values=M2.vertices[:, 2])", "valid", [], "critical"),
    ("ng.critical_points(S, 4)", "valid", [], "critical"),
    ("ng.critical_points(S, index=np.uint8(4))", "valid", [], "critical"),
    ("ng.critical_points(S, np.int8(4))", "valid", [], "critical"),
    ("ng.critical_points(SQ, 5)", "valid", [], "critical"),
    ("ng.critical_points(SCUB, 5)", "valid", [], "critical"),
    ("ng.critical_points(SD, 1)", "valid", [], "critical"),
    ("ng.critical_points(SD, 3, boundary='double')", "valid", [], "critical"),
    ("ng.critical_points(SOPEN, 3)", "valid", [], "critical"),
    ("ng.critical_points(STWO, 3)", "valid", [], "critical"),
    ("ng.critical_points(STWO, 1)", "valid", [], "critical"),
    ("ng.critical_points(TWO, np.zeros(TWO.n_vertices))", "valid", [], "critical"),
    ("ng.critical_points(OQ, np.zeros(OQ.n_dofs))", "valid", [], "critical"),
    ("ng.critical_points(OQ, np.zeros(M1.n_vertices))", "error", ["values"], None),
    ("ng.critical_points(M2, np.ones(162, dtype=bool))", "valid", [], "critical"),
    ("ng.critical_points(M2, np.arange(162, dtype=np.uint64) * 2**50)", "valid", [], "critical"),
    ("ng.critical_points(M2, np.arange(162, dtype=np.float16))", "valid", [], "critical"),
    (
        "ng.critical_points(M2, np.arange(162).astype(np.longdouble) * 1e4000)",
        "either",
        ["values"],
        "critical",
    ),
    ("ng.critical_points(M2, np.arange(162, dtype=np.float32) * 1e30)", "valid", [], "critical"),
    ("ng.critical_points(M2, M2.vertices[:, 2] * 1e-300)", "valid", [], "critical"),
    ("ng.critical_points(M2, ro(M2.vertices[:, 0]))", "valid", [], "critical"),
    ("ng.critical_points(M2, M2.vertices[::-1, 0][::1])", "valid", [], "critical"),
    ("ng.critical_points(M2, list(M2.vertices[:, 0]))", "valid", [], "critical"),
    ("ng.critical_points(M2, M2.vertices[:, 0].tolist()[:-1])", "error", ["values"], None),
    ("ng.critical_points(M2, np.zeros(163))", "error", ["values"], None),
    ("ng.critical_points(M2, np.zeros((162, 1)))", "error", ["values"], None),
    ("ng.critical_points(M2, np.zeros((1, 162)))", "error", ["values"], None),
    ("ng.critical_points(M2, np.full(162, nan))", "error", ["values"], None),
    ("ng.critical_points(M2, np.full(162, inf))", "error", ["values"], None),
    ("ng.critical_points(M2, np.zeros(162) + 1j)", "error", ["values"], None),
    ("ng.critical_points(M2, np.array(['a'] * 162))", "error", ["values"], None),
    ("ng.critical_points(M2, np.zeros(162, dtype=object))", "error", ["values"], None),
    (
        "ng.critical_points(M2, np.ma.masked_array(np.zeros(162), mask=np.arange(162) == 3))",
        "error",
        ["values", "masked"],
        None,
    ),
    ("ng.critical_points(M2, 'x')", "error", ["values"], None),
    ("ng.critical_points(M2, 3)", "error", ["values"], None),
    ("ng.critical_points(M2, None)", "error", ["values"], None),
    ("ng.critical_points(M2)", "error", ["values"], None),
    ("ng.critical_points(M2, M2.vertices[:, 0], index=3)", "error", ["index"], None),
    ("ng.critical_points(S, 4, index=4)", "error", ["index"], None),
    ("ng.critical_points(S)", "error", ["index"], None),
    ("ng.critical_points(S, 0)", "error", ["index"], None),
    ("ng.critical_points(S, -1)", "error", ["index"], None),
    ("ng.critical_points(S, 11)", "error", ["index"], None),
    ("ng.critical_points(S, 2**70)", "error", ["index"], None),
    ("ng.critical_points(S, 4.0)", "error", ["index"], None),
    ("ng.critical_points(S, True)", "error", ["index"], None),
    ("ng.critical_points(S, np.uint64(2**64 - 1))", "error", ["index"], None),
    ("ng.critical_points(S, M2.vertices[:, 0])", "error", ["index"], None),
    ("ng.critical_points(S, 4, boundary='x')", "error", ["boundary"], None),
    ("ng.critical_points(S, 4, boundary=None)", "error", ["boundary"], None),
    ("ng.critical_points(S, 4, boundary=['double'])", "error", ["boundary"], None),
    ("ng.critical_points(None, [1, 2, 3])", "error", ["source"], None),
    ("ng.critical_points('mesh.off', [1, 2, 3])", "error", ["source"], None),
    ("ng.critical_points(D, 3)", "error", ["source"], None),
    ("ng.critical_counts(S)", "valid", [], "counts"),
    ("ng.critical_counts(SQ)", "valid", [], "counts"),
    ("ng.critical_counts(SCUB)", "valid", [], "counts"),
    ("ng.critical_counts(SD)", "valid", [], "counts"),
    (
        "ng.critical_counts(SD).indices.tolist() == ng.graphs.default_indices(SD).tolist() or "
        "'default indices differ from graph_sequence'",
        "valid",
        [],
        "true",
    ),
    (
        "ng.critical_counts(STWO).indices.tolist() == ng.graphs.default_indices(STWO).tolist() or "
        "'default indices differ from graph_sequence'",
        "valid",
        [],
        "true",
    ),
    ("ng.critical_counts(SOPEN, boundary='double')", "valid", [], "counts"),
    ("ng.critical_counts(STWO)", "valid", [], "counts"),
    ("ng.critical_counts(S, indices=[])", "either", ["indices"], "counts"),
    ("ng.critical_counts(S, indices=[2, 2])", "either", ["indices"], "counts"),
    ("ng.critical_counts(S, indices=[0])", "error", ["index", "indices"], None),
    ("ng.critical_counts(S, indices=[2.5])", "error", ["index", "indices"], None),
    ("ng.critical_counts(S, indices=4)", "error", ["indices"], None),
    ("ng.critical_counts(S, indices='24')", "error", ["indices"], None),
    ("ng.critical_counts(S, indices=np.array([2, 3], dtype=np.uint8))", "valid", [], "counts"),
    ("ng.critical_counts(S, indices=[[2, 3]])", "error", ["indices"], None),
    ("ng.critical_counts(S, indices={2: 1})", "error", ["indices"], None),
    ("ng.critical_counts(ng.eigensolve(O2, 1))", "either", ["indices", "k"], "counts"),
    ("ng.critical_counts(M2)", "error", ["spectrum"], None),
    ("ng.critical_counts(S, boundary=3)", "error", ["boundary"], None),
    ("ng.critical_counts(S).to_dict()", "valid", [], "json"),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=6)", "valid", [], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=0)", "error", ["n"], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=-3)", "error", ["n"], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=2.5)", "error", ["n"], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=True)", "error", ["n"], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=np.uint8(6))", "valid", [], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, n=10**9)", "either", ["n"], None),
    ("ng.studies.critical.critical_count_study({'s': M2}, kind='nope')", "error", ["kind"], None),
    ("ng.studies.critical.critical_count_study({}, n=6)", "either", ["meshes"], None),
    ("ng.studies.critical.critical_count_study([M2], n=6)", "error", ["meshes"], None),
    ("ng.studies.critical.critical_count_study({'two': TWO, 'r': R}, n=6)", "valid", [], None),
    (
        "ng.studies.critical.plot_critical_counts("
        "ng.studies.critical.critical_count_study({'s': M2}, n=6), W / 'c.png')",
        "valid",
        [],
        "png",
    ),
    ("ng.studies.critical.plot_critical_counts(None, W / 'c.png')", "error", ["result"], None),
]

DESCRIPTORS_TABLE = [
    ("ng.describe(SK, 'nodal_graph', k=20, bands=4)", "valid", [], "descriptor"),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=30)", "valid", [], "descriptor"),
    ("ng.describe(SK, 'hks', k=30)", "valid", [], "descriptor"),
    ("ng.describe(SK, 'wks', k=30)", "valid", [], "descriptor"),
    ("ng.describe(SK, 'nodal_counts', k=30)", "valid", [], "descriptor"),
    ("ng.describe(SK, 'critical_counts', k=30)", "valid", [], "descriptor"),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=31)", "error", ["n_eigenvalues", "k"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=np.uint8(20))", "valid", [], "descriptor"),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=np.int8(-3))", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=20.0)", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=True)", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=0)", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=2**70)", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues='20')", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'shape_dna', n_eigenvalues=nan)", "error", ["n_eigenvalues"], None),
    ("ng.describe(SK, 'hks', k=20, log_range=nan)", "error", ["log_range"], None),
    ("ng.describe(SK, 'hks', k=20, log_range=-1.0)", "error", ["log_range"], None),
    ("ng.describe(SK, 'hks', k=20, log_range=inf)", "error", ["log_range"], None),
    ("ng.describe(SK, 'hks', k=20, log_range=1e300)", "either", ["log_range"], "descriptor"),
    ("ng.describe(SK, 'hks', k=20, log_range=1e-300)", "either", ["log_range"], "descriptor"),
    ("ng.describe(SK, 'hks', k=20, log_range=np.float32(2))", "valid", [], "descriptor"),
    ("ng.describe(SK, 'hks', k=20, n_times=10**5)", "either", ["n_times"], "descriptor"),
    ("ng.describe(SK, 'hks', k=20, n_bins=1)", "error", ["n_bins"], None),
    ("ng.describe(SK, 'wks', k=2, n_energies=16)", "either", ["k", "n_energies"], "descriptor"),
    ("ng.describe(SK, 'wks', k=20, log_range=1e300)", "either", ["log_range"], "descriptor"),
    ("ng.describe(SK, 'nodal_graph', k=1)", "error", ["k"], None),
    ("ng.describe(SK, 'nodal_graph', k=20, bands=0)", "error", ["bands"], None),
    ("ng.describe(SK, 'nodal_graph', k=20, bands=10**5)", "either", ["bands"], "descriptor"),
    ("ng.describe(SK, 'nodal_graph', k=20, foo=1)", "error", ["foo"], None),
    ("ng.describe(SK, 'nodal_graph', k=20, operator='fem_linear')", "error", ["operator"], None),
    ("ng.describe(SK, 'nope')", "error", ["kind", "nope"], None),
    ("ng.describe(SK, None)", "error", ["kind"], None),
    ("ng.describe(SK, ['hks'])", "error", ["kind"], None),
    ("ng.describe(SK, kind=3)", "error", ["kind"], None),
    ("ng.describe(None)", "error", ["source"], None),
    ("ng.describe('bunny.off')", "error", ["source"], None),
    ("ng.describe(O3)", "error", ["source"], None),
    ("ng.describe(SQ, 'nodal_graph', k=8, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(SCUB, 'nodal_graph', k=8, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(SCUB, 'critical_counts', k=8, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(SD, 'shape_dna', n_eigenvalues=8)", "valid", [], "descriptor"),
    ("ng.describe(SD, 'nodal_graph', k=8, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(SOPEN, 'nodal_graph', k=7, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(STWO, 'nodal_graph', k=8, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(STWO, 'shape_dna', n_eigenvalues=8)", "valid", [], "descriptor"),
    ("ng.describe(STWO, 'shape_dna', n_eigenvalues=9)", "error", ["n_eigenvalues", "k"], None),
    ("ng.describe(STWO, 'hks', k=8)", "valid", [], "descriptor"),
    (
        "ng.describe(ng.eigensolve(OL, 10), 'shape_dna', n_eigenvalues=5)",
        "either",
        ["eigenvalue", "spectrum"],
        "descriptor",
    ),
    ("ng.describe(M1, 'shape_dna', n_eigenvalues=10)", "valid", [], "descriptor"),
    ("ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices=100)", "valid", [], "descriptor"),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices=10**9)",
        "valid",
        [],
        "descriptor",
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices=5)",
        "error",
        ["max_vertices"],
        None,
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices=-1)",
        "error",
        ["max_vertices"],
        None,
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices=nan)",
        "error",
        ["max_vertices"],
        None,
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices=True)",
        "error",
        ["max_vertices"],
        None,
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, max_vertices='100')",
        "error",
        ["max_vertices"],
        None,
    ),
    (
        "ng.describe(M3, 'shape_dna', n_eigenvalues=10, max_vertices=np.uint16(200))",
        "valid",
        [],
        "descriptor",
    ),
    ("ng.describe(M3, 'nodal_graph', k=10, bands=3, max_vertices=100)", "valid", [], "descriptor"),
    ("ng.describe(M1, 'shape_dna', n_eigenvalues=50)", "error", ["n_eigenvalues", "k"], None),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=41)",
        "either",
        ["n_eigenvalues", "k"],
        "descriptor",
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, operator='nope')",
        "error",
        ["operator"],
        None,
    ),
    ("ng.describe(M1, 'shape_dna', n_eigenvalues=10, operator=None)", "error", ["operator"], None),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, operator=['fem_linear'])",
        "error",
        ["operator"],
        None,
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, operator='fem_quadratic')",
        "valid",
        [],
        "descriptor",
    ),
    (
        "ng.describe(M1, 'nodal_graph', k=8, bands=3, operator='fem_cubic')",
        "valid",
        [],
        "descriptor",
    ),
    (
        "ng.describe(M1, 'shape_dna', n_eigenvalues=10, operator='levy')",
        "either",
        ["eigenvalue", "spectrum", "operator"],
        "descriptor",
    ),
    ("ng.describe(TWO, 'shape_dna', n_eigenvalues=10)", "valid", [], "descriptor"),
    ("ng.describe(TWO, 'nodal_graph', k=10, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(R, 'nodal_graph', k=10, bands=3)", "valid", [], "descriptor"),
    (
        "ng.describe(scaled(M1, 1e-150), 'shape_dna', n_eigenvalues=10)",
        "either",
        ["mesh", "scaled"],
        "descriptor",
    ),
    (
        "ng.describe(SK, 'fusion', kinds=['shape_dna', 'hks'])",
        "either",
        ["k", "kinds"],
        "descriptor",
    ),
    ("ng.describe(SK, 'fusion', kinds='hks')", "error", ["kinds"], None),
    ("ng.describe(SK, 'fusion', kinds=5)", "error", ["kinds"], None),
    ("ng.describe(SK, 'fusion', kinds=None)", "error", ["kinds"], None),
    ("ng.describe(SK, 'fusion', kinds=[])", "error", ["kinds"], None),
    ("ng.describe(SK, 'fusion', kinds=['fusion'])", "error", ["kinds"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks', 'hks'])", "error", ["kinds"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], weights=5)", "error", ["weights"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], weights='1')", "error", ["weights"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], weights=[nan])", "error", ["weights"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], weights=[-1])", "error", ["weights"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], weights=[1, 2])", "error", ["weights"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], weights=None)", "error", ["weights"], None),
    ("ng.describe(SK, 'fusion', kinds=['hks'], k=20)", "error", ["k"], None),
    ("ng.describe(SK, 'fusion', kinds={'hks': {'k': 20}})", "either", ["kinds"], "descriptor"),
    ("ng.describe(SK, 'fusion', kinds={'hks': 5})", "error", ["kinds", "hks"], None),
    ("ng.describe(SK, 'fusion', kinds={'hks': {'k': 'x'}})", "error", ["k"], None),
    # distances
    ("ng.descriptor_distance(DA, DB)", "valid", [], "finite"),
    ("ng.descriptor_distance(DA, DNA)", "error", ["kinds", "kind"], None),
    (
        "ng.descriptor_distance(DA, ng.describe(SK, 'nodal_graph', k=20, bands=5))",
        "error",
        ["parameters", "bands"],
        None,
    ),
    ("ng.descriptor_distance(DA, None)", "error", ["second"], None),
    ("ng.descriptor_distance(DA.to_dict(), DB)", "error", ["first"], None),
    ("ng.descriptor_distance(DA, ng.Descriptor.from_dict(DA.to_dict()))", "valid", [], "zero"),
    (
        "ng.descriptor_distance(DA, ng.Descriptor.from_dict(json.loads(json.dumps(DA.to_dict()))))",
        "valid",
        [],
        "zero",
    ),
    ("abs(ng.descriptor_distance(DA, DB) - ng.descriptor_distance(DB, DA))", "valid", [], "zero"),
    (
        "abs(ng.descriptor_distance(HKA, ng.describe(SE, 'hks', k=20)) - "
        "ng.descriptor_distance(ng.describe(SE, 'hks', k=20), HKA))",
        "valid",
        [],
        "zero",
    ),
    ("ng.descriptor_distances([DA, DB])", "valid", [], "metric_matrix"),
    ("ng.descriptor_distances([DNA, DNB, DNA])", "valid", [], "metric_matrix"),
    ("ng.descriptor_distances([HKA, ng.describe(SE, 'hks', k=20)])", "valid", [], "metric_matrix"),
    ("ng.descriptor_distances([])", "error", ["descriptors"], None),
    ("ng.descriptor_distances(DA)", "error", ["descriptors"], None),
    ("ng.descriptor_distances([DA, DNA])", "error", ["descriptors"], None),
    ("ng.descriptor_distances([DA], [])", "error", ["others"], None),
    ("ng.descriptor_distances([DA], [DNA])", "error", ["others", "kind", "kinds"], None),
    ("ng.descriptor_distances([DA, None])", "error", ["descriptors"], None),
    ("ng.descriptor_distances(iter([DA, DB]))", "either", ["descriptors"], "finite"),
    # invariances (oracles: distances ~0 relative to the distance between two shapes)
    (
        "rel(ng.describe(renumbered(ELL), 'nodal_graph', k=20, bands=4), "
        "ng.describe(ELL, 'nodal_graph', k=20, bands=4))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(moved(ELL, 3.7), 'nodal_graph', k=20, bands=4), "
        "ng.describe(ELL, 'nodal_graph', k=20, bands=4))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(renumbered(ELL), 'shape_dna', n_eigenvalues=20), "
        "ng.describe(ELL, 'shape_dna', n_eigenvalues=20))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(moved(ELL, 1e-3), 'hks', k=20), ng.describe(ELL, 'hks', k=20))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(moved(ELL, 50.0), 'wks', k=20), ng.describe(ELL, 'wks', k=20))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(renumbered(ELL), 'critical_counts', k=20), "
        "ng.describe(ELL, 'critical_counts', k=20))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(renumbered(M3), 'nodal_graph', k=20, bands=4), "
        "ng.describe(M3, 'nodal_graph', k=20, bands=4))",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(flipped(SE, [3, 5, 7]), 'nodal_graph', k=20, bands=4), DB)",
        "valid",
        [],
        "small",
    ),
    (
        "rel(ng.describe(flipped(SE, [3, 5, 7]), 'critical_counts', k=20), "
        "ng.describe(SE, 'critical_counts', k=20))",
        "valid",
        [],
        "small",
    ),
    # Descriptor dicts: hand-edited, truncated, hostile.
    ("ng.Descriptor.from_dict(DA.to_dict())", "valid", [], "descriptor"),
    ("ng.Descriptor.from_dict(None)", "error", ["data", "descriptor"], None),
    ("ng.Descriptor.from_dict([])", "error", ["data", "descriptor"], None),
    ("ng.Descriptor.from_dict({})", "error", ["kind", "missing"], None),
    ("ng.Descriptor.from_dict(dedit(DA.to_dict(), 'kind', 'nope'))", "error", ["kind"], None),
    ("ng.Descriptor.from_dict(dedit(DA.to_dict(), 'kind', ['hks']))", "error", ["kind"], None),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'kind', 'hks'))",
        "error",
        ["kind", "arrays"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays', '<delete>'))",
        "error",
        ["arrays"],
        None,
    ),
    ("ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays', 'x'))", "error", ["arrays"], None),
    ("ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays', [1, 2]))", "error", ["arrays"], None),
    ("ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays', {}))", "error", ["arrays"], None),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands', '<delete>'))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0', [1.0]))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands', [[0.5] * 10]))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', 'NaN'))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', float('nan')))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', 1e999))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', 10**400))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', None))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', True))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/bands/0/0', [[[1.0]]]))",
        "error",
        ["arrays", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'arrays/extra', [1.0]))",
        "error",
        ["arrays", "extra"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters', '<delete>'))",
        "error",
        ["parameters"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters', [1, 2]))",
        "error",
        ["parameters"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters', 'x'))",
        "error",
        ["parameters"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters/k', 'x'))",
        "error",
        ["parameters", "k"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters/k', 1e300))",
        "error",
        ["parameters", "k"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters/bands', -4))",
        "error",
        ["parameters", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters/bands', 5))",
        "error",
        ["parameters", "bands", "arrays"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters/bands', '<delete>'))",
        "error",
        ["parameters", "bands"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'parameters/zzz', {'a': [1, {'b': 2}]}))",
        "error",
        ["parameters", "zzz"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'version', '<delete>'))",
        "error",
        ["version"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'version', {'a': 1}))",
        "error",
        ["version"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(DA.to_dict(), 'members', [DA.to_dict()]))",
        "error",
        ["members"],
        None,
    ),
    ("ng.Descriptor.from_dict(dedit(DA.to_dict(), 'members', 'x'))", "error", ["members"], None),
    (
        "ng.Descriptor.from_dict(deep_members(DA.to_dict(), 5000))",
        "error",
        ["members", "kind"],
        None,
    ),
    ("ng.Descriptor.from_dict(dedit(FUSE.to_dict(), 'members', []))", "error", ["members"], None),
    (
        "ng.Descriptor.from_dict(dedit(FUSE.to_dict(), 'members/0/kind', 'hks'))",
        "error",
        ["members", "kind"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(FUSE.to_dict(), 'parameters/weights', [1.0, nan]))",
        "error",
        ["weights"],
        None,
    ),
    (
        "ng.Descriptor.from_dict(dedit(FUSE.to_dict(), 'parameters/weights', '<delete>'))",
        "error",
        ["weights", "parameters"],
        None,
    ),
    (
        "ng.descriptor_distance(ng.Descriptor.from_dict(dedit(DA.to_dict(), "
        "'arrays/bands/0/0', 1e308)), DB)",
        "either",
        ["bands", "arrays"],
        "finite",
    ),
    (
        "ng.Descriptor('nodal_graph', {}, {'bands': np.ones((4, 10))}, '0')",
        "error",
        ["parameters"],
        None,
    ),
    (
        "ng.Descriptor('nodal_graph', DA.parameters, {'bands': ['x']}, '0')",
        "error",
        ["arrays", "bands"],
        None,
    ),
    ("ng.Descriptor('nope', {}, {}, '0')", "error", ["kind"], None),
    (
        "ng.descriptor_distance(ng.Descriptor('nodal_graph', DA.parameters, {'bands': "
        "np.ones((1, 10))}, '0'), DB)",
        "error",
        ["bands", "arrays"],
        None,
    ),
]

RETRIEVAL_TABLE = [
    ("retrieval.retrieval_measures(DM, L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM, I8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(ro(DM), ro(L8))", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM.tolist(), L8.tolist())", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM.astype(np.float16), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM.astype(np.float32), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures((DM * 10).astype(np.uint8), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM * 1e300, L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM * 1e-320, L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM.T.copy(order='F'), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(np.zeros((8, 8)), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(np.full((8, 8), inf), L8)", "valid", [], "retrieval"),
    (
        "retrieval.retrieval_measures(setitem(DM, (0, 1), nan), L8)",
        "error",
        ["distances", "NaN"],
        None,
    ),
    (
        "retrieval.retrieval_measures(setitem(DM, (0, 0), nan), L8)",
        "either",
        ["distances", "NaN"],
        "retrieval",
    ),
    ("retrieval.retrieval_measures(setitem(DM, (0, 1), -1.0), L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(setitem(DM, (0, 1), -inf), L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(setitem(DM, (0, 1), -0.0), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM - 5, L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM[:, :7], L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM[:7], L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM.ravel(), L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM[None], L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(np.zeros((1, 1)), ['a'])", "error", ["distances"], None),
    ("retrieval.retrieval_measures(np.zeros((0, 0)), [])", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM + 0j, L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM > 1, L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM.astype(object), L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures(DM.astype(str), L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures([[0, 1], [1]], ['a', 'a'])", "error", ["distances"], None),
    ("retrieval.retrieval_measures(None, L8)", "error", ["distances"], None),
    ("retrieval.retrieval_measures('DM', L8)", "error", ["distances"], None),
    (
        "retrieval.retrieval_measures(np.ma.masked_array(DM, mask=DM > 1), L8)",
        "error",
        ["distances", "masked"],
        None,
    ),
    ("retrieval.retrieval_measures(np.ma.masked_array(DM), L8)", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(scipy_sparse(DM), L8)", "error", ["distances", "sparse"], None),
    (
        "retrieval.retrieval_measures(np.longdouble(DM) * np.longdouble(1e4000), L8)",
        "either",
        ["distances"],
        "retrieval",
    ),
    ("retrieval.retrieval_measures(DM, L8[:7])", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, L8[None])", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, None)", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, 'aabbbcca')", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, I8 + 0.5)", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, I8.astype(float))", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, I8 > 0)", "error", ["labels"], None),
    (
        "retrieval.retrieval_measures(DM, ['a', 'a', 'b', 'b', 'b', 'c', 'c', 1])",
        "error",
        ["labels"],
        None,
    ),
    ("retrieval.retrieval_measures(DM, ['1', 1, '1', 1, 2, 2, 3, 3])", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, [1, True, 1, 2, 2, 3, 3, 1])", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, [1, 1.0, 1, 2, 2, 3, 3, 1])", "error", ["labels"], None),
    (
        "retrieval.retrieval_measures(DM, [np.int8(1), 1, 1, 2, 2, 3, 3, 2**70])",
        "valid",
        [],
        "retrieval",
    ),
    ("retrieval.retrieval_measures(DM, np.array(L8, dtype=object))", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM, [b'a'] * 4 + [b'b'] * 4)", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, ['a'] * 4 + [None] * 4)", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, [('a',)] * 8)", "error", ["labels"], None),
    ("retrieval.retrieval_measures(DM, list('abcdefgh'))", "error", ["labels", "class"], None),
    ("retrieval.retrieval_measures(DM, list('aaaaaaaa')).overall.first_tier", "valid", [], None),
    (
        "retrieval.retrieval_measures(DM, ['a', 'A', 'a', 'A', 'b', 'b', 'c', 'c'])",
        "valid",
        [],
        "retrieval",
    ),
    (
        "retrieval.retrieval_measures(DM, ['é', 'e\\u0301', 'é', 'e\\u0301', 'b', 'b', 'c', 'c'])",
        "valid",
        [],
        "retrieval",
    ),
    ("retrieval.retrieval_measures(DM, L8, queries=[0, 1])", "valid", [], "retrieval"),
    ("retrieval.retrieval_measures(DM, L8, queries=np.arange(8) < 3)", "valid", [], "retrieval"),
    (
        "retrieval.retrieval_measures(DM, L8, queries=np.array([0, 1], dtype=np.uint8))",
        "valid",
        [],
        "retrieval",
    ),
    ("retrieval.retrieval_measures(DM, L8, queries=[])", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[8])", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[-1])", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[0, 0])", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[0.0])", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[True, 1])", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[True] * 7)", "error", ["queries"], None),
    (
        "retrieval.retrieval_measures(DM, L8, queries=np.zeros(8, dtype=bool))",
        "error",
        ["queries"],
        None,
    ),
    ("retrieval.retrieval_measures(DM, L8, queries=3)", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries='0')", "error", ["queries"], None),
    ("retrieval.retrieval_measures(DM, L8, queries=[2**70])", "error", ["queries"], None),
    (
        "retrieval.retrieval_measures(DM, L8, queries=np.array([2**63], dtype=np.uint64))",
        "error",
        ["queries"],
        None,
    ),
    ("retrieval.retrieval_measures(DM, L8).to_dict()", "valid", [], "json"),
    ("retrieval.retrieval_measures(DM, I8).to_dict()", "valid", [], "json"),
    (
        "retrieval.retrieval_measures(DM, [np.int64(1)] * 4 + [2] * 4).to_dict()",
        "valid",
        [],
        "json",
    ),
    ("retrieval.retrieval_measures(DM, L8).format_table(digits=-1)", "error", ["digits"], None),
    ("retrieval.retrieval_measures(DM, L8).format_table(digits='x')", "error", ["digits"], None),
    ("retrieval.retrieval_measures(DM, L8).format_table(digits=10**6)", "error", ["digits"], None),
    ("retrieval.retrieval_measures(DM, L8).format_table(digits=np.uint8(2))", "valid", [], None),
    (
        "retrieval.retrieval_measures(ng.descriptor_distances([DA, DB, DA, DB]), "
        "['s', 'e', 's', 'e'])",
        "valid",
        [],
        "retrieval",
    ),
]


def _env23_names(ng, names):
    """The extra names of the issue-23 expressions."""
    import scipy.sparse

    import retrieval

    e23 = env23(ng)
    names.update(e23)

    def setitem(a, at, v):
        a = np.array(a)
        a[at] = v
        return a

    def ro(a):
        a = np.array(a)
        a.flags.writeable = False
        return a

    def rel(a, b):
        """A distance over the distance between two shapes (sphere and ellipsoid)."""
        return ng.descriptor_distance(a, b) / max(_pair_scale(ng, a), 1e-300)

    def deep_members(data, depth):
        node = data
        for _ in range(depth):
            child = dict(data, members=[])
            node["members"] = [child]
            node = child
        return data

    names.update(
        retrieval=retrieval,
        edit=_json_edit,
        edit_raw=lambda text, key, raw: re.sub(
            rf'"{key}": [^,}}]+', f'"{key}": {raw}', text, count=1
        ),
        dedit=_dict_edit,
        setitem=setitem,
        ro=ro,
        rel=rel,
        renumbered=lambda mesh: _renumbered(ng, mesh),
        same_graph_counts=lambda mesh: _same_graph_counts(ng, mesh),
        moved=lambda mesh, s=1.0: _rotated(ng, mesh, s),
        flipped=lambda spec, columns: _flipped(ng, spec, columns),
        deep_members=deep_members,
        scipy_sparse=scipy.sparse.csr_matrix,
    )
    if "FUSE" not in _ENV23:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _ENV23["FUSE"] = _small_fusion(ng, e23)
    names["FUSE"] = _ENV23["FUSE"]
    return names


def _small_fusion(ng, e23):
    """A fusion descriptor of the default members from a spectrum with enough eigenpairs, or
    (when the default members need more than the audit's k = 31) a Descriptor built by hand of
    two members, as `describe` would make it."""
    try:
        return ng.describe(e23["SK"], "fusion")
    except ng.NodalGraphError:
        members = (e23["DNA"], e23["HKA"])
        return ng.Descriptor(
            "fusion",
            {"operator": "fem_linear", "max_vertices": None, "kinds": ("shape_dna", "hks"),
             "weights": (1.0, 1.0)},
            {},
            e23["DA"].version,
            members,
        )  # fmt: skip


def _pair_scale(ng, a):
    """The distance between the sphere's and the ellipsoid's descriptors of `a`'s kind and
    parameters (the unit in which an invariance's distance is judged)."""
    e23 = env23(ng)
    key = ("pair", a.kind, tuple(sorted((k, str(v)) for k, v in a.parameters.items())))
    if key not in _ENV23:
        params = {k: v for k, v in a.parameters.items() if k not in ("operator", "max_vertices")}
        _ENV23[key] = ng.descriptor_distance(
            ng.describe(e23["SK"], a.kind, **params), ng.describe(e23["SE"], a.kind, **params)
        )
    return _ENV23[key]


def gen_graphs(rng, count):
    return _tables23("graphs", GRAPHS_TABLE, gen_graph_random, rng, count)


def gen_critical(rng, count):
    return _tables23("critical", CRITICAL_TABLE, gen_critical_random, rng, count)


def gen_descriptors(rng, count):
    return _tables23("descriptors", DESCRIPTORS_TABLE, None, rng, count)


def gen_retrieval(rng, count):
    return _tables23("retrieval", RETRIEVAL_TABLE, gen_retrieval_random, rng, count)


def _tables23(category, table, random_generator, rng, count):
    """The whole table (when `count` allows, else a sample) plus random cases for the rest."""
    n_table = min(len(table), count) if random_generator else count
    cases = _table_cases(category, table, rng, n_table)
    for case in cases:
        case[3]["env23"] = True
        case[3]["setup"] = None
    if random_generator and count > len(cases):
        cases += random_generator(rng, count - len(cases))
    return cases


RETRIEVAL_TOOLS_TABLE = [
    # retrieval.evaluate and its outputs (owner: evaluate)
    ("retrieval.evaluate({'a': DM, 'b': DM * 2}, L8)", "valid", [], None),
    ("retrieval.evaluate({'a': DM}, I8.tolist())", "valid", [], None),
    ("retrieval.evaluate({}, L8)", "error", ["distances_by_kind"], None),
    ("retrieval.evaluate([DM], L8)", "error", ["distances_by_kind"], None),
    ("retrieval.evaluate({'': DM}, L8)", "error", ["distances_by_kind"], None),
    ("retrieval.evaluate({1: DM}, L8)", "error", ["distances_by_kind"], None),
    ("retrieval.evaluate({'a': DM, 'b': DM[:7, :7]}, L8)", "error", ["distances_by_kind"], None),
    ("retrieval.evaluate({'a': setitem(DM, (0, 1), nan)}, L8)", "error", ["a", "NaN"], None),
    ("retrieval.evaluate({'a': DM}, ['1', 1, '1', 1, 2, 2, 3, 3])", "error", ["labels"], None),
    ("retrieval.evaluate({'a': DM}, L8, queries=[0, 0])", "error", ["queries"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', 3)", "valid", [], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', np.uint8(3))", "valid", [], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', 0)", "either", ["k"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', -1)", "error", ["k"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', 2.0)", "error", ["k"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', True)", "error", ["k"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('a', 10**30)", "either", ["k"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k('zz', 3)", "error", ["kind", "zz"], None),
    ("retrieval.evaluate({'a': DM}, L8).top_k(['a'], 3)", "error", ["kind"], None),
    ("retrieval.evaluate({'a': DM}, L8).select([])", "error", ["kinds"], None),
    ("retrieval.evaluate({'a': DM}, L8).select(['zz'])", "error", ["kinds", "zz"], None),
    ("retrieval.evaluate({'a': DM}, L8).select('a')", "either", ["kinds"], None),
    ("retrieval.evaluate({'a': DM}, L8).select(['a', 'a'])", "either", ["kinds"], None),
    ("retrieval.evaluate({'a': DM}, L8).format_table(digits=-1)", "error", ["digits"], None),
    ("retrieval.evaluate({'a': DM}, L8).format_table(digits='x')", "error", ["digits"], None),
    ("retrieval.evaluate({'a': DM}, L8).format_table(digits=10**6)", "error", ["digits"], None),
    ("retrieval.evaluate({'a': DM}, L8).to_dict()", "valid", [], "json"),
    ("retrieval.evaluate({'a': DM}, [np.int64(1)] * 4 + [2] * 4).to_dict()", "valid", [], "json"),
    ("retrieval.evaluate({'a': DM}, L8).write_json(W / 'e.json')", "valid", [], "file:e.json"),
    (
        "retrieval.evaluate({'a': DM}, L8).write_json(W / 'plain' / 'e.json')",
        "error",
        ["path", "plain"],
        None,
    ),
    ("retrieval.evaluate({'a': DM}, L8).write_json(None)", "error", ["path"], None),
    ("retrieval.evaluate({'a': DM}, L8).write_csv(W / 'e.csv')", "valid", [], "file:e.csv"),
    ("retrieval.evaluate({'a': DM}, L8).write_csv(W / 'e.txt')", "error", ["path", "csv"], None),
    ("retrieval.evaluate({'a\\n,\"b': DM}, L8).write_csv(W / 'e.csv')", "valid", [], "file:e.csv"),
    (
        "retrieval.plot_precision_recall(retrieval.evaluate({'a': DM}, L8), W / 'p.png')",
        "valid",
        [],
        "png",
    ),
    (
        "retrieval.plot_precision_recall(retrieval.evaluate({'a': DM}, L8), W / 'p.png', "
        "kinds=['zz'])",
        "error",
        ["kinds", "zz"],
        None,
    ),
    (
        "retrieval.plot_precision_recall(retrieval.evaluate({'a': DM}, L8), W / 'p.png', "
        "average='x')",
        "error",
        ["average"],
        None,
    ),
    ("retrieval.plot_precision_recall(None, W / 'p.png')", "error", ["evaluation"], None),
    ("retrieval.plot_distance_matrix(DM, L8, W / 'd.png')", "valid", [], "png"),
    ("retrieval.plot_distance_matrix(DM[:7], L8, W / 'd.png')", "error", ["distances"], None),
    (
        "retrieval.plot_distance_matrix(setitem(DM, (0, 1), nan), L8, W / 'd.png')",
        "either",
        ["distances", "NaN"],
        "png",
    ),
    (
        "retrieval.plot_distance_matrix(np.full((8, 8), inf), L8, W / 'd.png')",
        "either",
        ["distances"],
        "png",
    ),
    ("retrieval.plot_distance_matrix(DM, L8[:7], W / 'd.png')", "error", ["labels"], None),
    (
        "retrieval.plot_distance_matrix(DM, ['1', 1, '1', 1, 2, 2, 3, 3], W / 'd.png')",
        "error",
        ["labels"],
        None,
    ),
    ("retrieval.plot_distance_matrix(DM, L8, W / 'd.png', title=3)", "error", ["title"], None),
    ("retrieval.render_thumbnail(M1, W / 't.png')", "valid", [], "png"),
    ("retrieval.render_thumbnail(M1, W / 't.png', size=nan)", "error", ["size"], None),
    ("retrieval.render_thumbnail(M1, W / 't.png', size=-1)", "error", ["size"], None),
    ("retrieval.render_thumbnail(M1, W / 't.png', size=1e6)", "error", ["size"], None),
    ("retrieval.render_thumbnail('nope.off', W / 't.png')", "error", ["nope.off", "mesh"], None),
    (
        "retrieval.write_html_report(W / 'r.html', retrieval.evaluate({'a': DM}, L8))",
        "valid",
        [],
        "file:r.html",
    ),
    (
        "retrieval.write_html_report(W / 'r.html', retrieval.evaluate({'a': DM}, L8), "
        "thumbnails=[M1] * 7)",
        "error",
        ["thumbnails"],
        None,
    ),
    (
        "retrieval.write_html_report(W / 'r.html', retrieval.evaluate({'a': DM}, L8), top_k=0)",
        "error",
        ["top_k"],
        None,
    ),
    (
        "retrieval.write_html_report(W / 'r.html', retrieval.evaluate({'a': DM}, L8), top_k=10**9)",
        "either",
        ["top_k"],
        "file:r.html",
    ),
    (
        "retrieval.write_html_report(W / 'r.html', retrieval.evaluate({'a': DM}, L8), "
        "names=['<script>alert(1)</script>'] * 8)",
        "valid",
        [],
        "html_escaped",
    ),
    (
        "retrieval.write_html_report(W / 'r.txt', retrieval.evaluate({'a': DM}, L8))",
        "error",
        ["path", "html"],
        None,
    ),
    # retrieval.build_index and retrieval.Index (owner: index)
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', "
        "kinds={'shape_dna': {'n_eigenvalues': 5}})",
        "valid",
        [],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'meshes', W / 'i.sqlite', "
        "kinds={'shape_dna': {'n_eigenvalues': 5}})",
        "valid",
        [],
        None,
    ),
    ("retrieval.build_index(W / 'nope', W / 'i.sqlite')", "error", ["source", "nope"], None),
    ("retrieval.build_index(W / 'plain', W / 'i.sqlite')", "error", ["source", "plain"], None),
    ("retrieval.build_index(W / 'bad.csv', W / 'i.sqlite')", "error", ["bad.csv"], None),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'bad.sqlite', "
        "kinds={'shape_dna': {'n_eigenvalues': 5}})",
        "error",
        ["bad.sqlite", "path"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'other.sqlite', "
        "kinds={'shape_dna': {'n_eigenvalues': 5}})",
        "error",
        ["other.sqlite", "path"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'plain' / 'i.sqlite')",
        "error",
        ["path", "plain"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', kinds='nope')",
        "error",
        ["kinds", "nope"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', kinds=5)",
        "error",
        ["kinds"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', kinds=[])",
        "error",
        ["kinds"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', "
        "kinds={'shape_dna': {'n_eigenvalues': -1}})",
        "error",
        ["n_eigenvalues"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', kinds={'shape_dna': 5})",
        "error",
        ["kinds", "shape_dna"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', jobs=0)",
        "error",
        ["jobs"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', jobs=2.5)",
        "error",
        ["jobs"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', jobs=True)",
        "error",
        ["jobs"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', max_vertices=-5)",
        "error",
        ["max_vertices"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', timeout=nan)",
        "error",
        ["timeout"],
        None,
    ),
    (
        "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'i.sqlite', prune='no')",
        "error",
        ["prune"],
        None,
    ),
    ("retrieval.Index(W / 'built.sqlite').labels()", "valid", [], None),
    ("retrieval.Index(W / 'built.sqlite').descriptors('shape_dna')", "valid", [], None),
    ("retrieval.Index(W / 'built.sqlite').descriptors('nope')", "error", ["kind", "nope"], None),
    (
        "retrieval.Index(W / 'built.sqlite').descriptors('shape_dna', {'n_eigenvalues': 99})",
        "error",
        ["parameters"],
        None,
    ),
    (
        "retrieval.Index(W / 'built.sqlite').descriptors('shape_dna', 5)",
        "error",
        ["parameters"],
        None,
    ),
    ("retrieval.Index(W / 'built.sqlite').model(-1)", "error", ["model_id"], None),
    ("retrieval.Index(W / 'built.sqlite').model(2**70)", "error", ["model_id"], None),
    ("retrieval.Index(W / 'built.sqlite').model(1.0)", "error", ["model_id"], None),
    ("retrieval.Index(W / 'built.sqlite').labels([99])", "error", ["model_ids"], None),
    ("retrieval.Index(W / 'built.sqlite').labels('1')", "error", ["model_ids"], None),
    ("retrieval.Index(W / 'built.sqlite').info().format()", "valid", [], None),
    ("retrieval.Index(W / 'nope.sqlite')", "error", ["nope.sqlite"], None),
    ("retrieval.Index(W / 'bad.sqlite')", "error", ["bad.sqlite"], None),
    ("retrieval.Index(W / 'other.sqlite')", "error", ["other.sqlite"], None),
    (
        "retrieval.Index(W / 'trunc.sqlite').descriptors('shape_dna')",
        "error",
        ["trunc.sqlite"],
        None,
    ),
    (
        "retrieval.Index(W / 'tampered.sqlite').descriptors('shape_dna')",
        "error",
        ["tampered.sqlite", "descriptor"],
        None,
    ),
    ("retrieval.Index(W)", "error", ["path", "nodalgraph-audit"], None),
    ("retrieval.Index(None)", "error", ["path"], None),
]


def _setup_index(work: Path, names):
    """A small labelled collection on disk, an index of it, and broken index files."""
    import sqlite3

    ng, retrieval = names["ng"], names["retrieval"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        collection = ng.synthetic_collection(
            2, random_state=0, classes=["blob", "ellipsoid"], resolution=500
        )
        ng.write_collection(collection, work / "coll")
        built = work / "built.sqlite"
        retrieval.build_index(
            work / "coll" / "labels.csv", built, kinds={"shape_dna": {"n_eigenvalues": 5}}
        )
    (work / "bad.csv").write_text("name,label\na.off,x\n")
    (work / "bad.sqlite").write_bytes(b"SQLite format 3\x00" + bytes(range(256)) * 8)
    with sqlite3.connect(work / "other.sqlite") as other:
        other.execute("create table foo (a integer)")
    data = built.read_bytes()
    (work / "trunc.sqlite").write_bytes(data[: len(data) // 2])
    tampered = work / "tampered.sqlite"
    tampered.write_bytes(data)
    with sqlite3.connect(tampered) as db:
        tables = [r[0] for r in db.execute("select name from sqlite_master where type='table'")]
        for table in tables:
            columns = [r[1] for r in db.execute(f"pragma table_info({table})")]
            for column in columns:
                kinds = {r[0] for r in db.execute(f"select typeof({column}) from {table}")}
                if "blob" in kinds:
                    db.execute(f"update {table} set {column} = x'00ff00'")


def gen_retrieval_tools(rng, count):
    cases = _tables23("retrieval tools", RETRIEVAL_TOOLS_TABLE, None, rng, count)
    for case in cases:
        expr = case[1]
        case[3]["owner"] = "retrieval.index" if "ndex" in expr else "retrieval.evaluate"
        if "W / '" in expr and any(
            name in expr for name in ("coll", "built", "bad.", "other", "trunc", "tampered")
        ):
            case[3]["setup"] = "index"
    return cases


# =============================================================================================
# Issue 24's API: queries (`retrieval.query`, `Searcher`, `QueryResult`), the approximate index
# files beside a database, the command line `nodalgraph-retrieval`, `build_index` on a Dask
# scheduler, and the determinism of a query across processes (the 2026-12-21 audit3 run; these
# categories come last, so the ids of the earlier ones are unchanged).

#: The base of the issue-24 cases, built once a worker process (a labelled collection of six
#: synthetic models, its index, and an index of hostile file names and labels); each case gets
#: a copy in its own folder.
_BASE24: dict = {}

#: The kinds of the audit's index: cheap ones, each with a distance of another metric
#: (L2 of eigenvalues, chi-squared of histograms, L1 of counts).
KINDS24 = {"shape_dna": {"n_eigenvalues": 5}, "hks": {}, "nodal_counts": {}}

#: Labels and file names that are SQL, markup, quotes and line breaks.
HOSTILE_NAMES = [
    "x'); DROP TABLE models;--.off",
    "<img src=x onerror=alert(1)>.off",
    "a\"b'c.off",
    "line\nbreak.off",
]
#: The interrupted ``index`` runs (two kinds from one spectrum a model, every model committed
#: on its own).
SIGINT_ARGS = ["--kinds", "shape_dna", "hks", "--max-vertices", "300"]

HOSTILE_LABELS = ["a\"b'c; DROP TABLE models;--", "<script>alert('x')</script>\nsecond line"]


def _base24(ng) -> Path:
    import atexit
    import csv

    import retrieval

    if "path" in _BASE24:
        return _BASE24["path"]
    base = Path(tempfile.mkdtemp(prefix="nodalgraph-audit24-"))
    atexit.register(shutil.rmtree, base, True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        collection = ng.synthetic_collection(
            3, random_state=0, classes=["blob", "ellipsoid"], resolution=500
        )
        ng.write_collection(collection, base / "coll")
        retrieval.build_index(base / "coll" / "labels.csv", base / "i.sqlite", kinds=KINDS24)
        hostile = base / "hostile"
        hostile.mkdir()
        sources = sorted((base / "coll" / "meshes").glob("*.off"))[:4]
        for name, source in zip(HOSTILE_NAMES, sources, strict=True):
            shutil.copyfile(source, hostile / name)
        with open(hostile / "labels.csv", "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["file", "class_name"])
            for i, name in enumerate(HOSTILE_NAMES):
                writer.writerow([name, HOSTILE_LABELS[i // 2]])
        retrieval.build_index(
            hostile / "labels.csv", base / "h.sqlite", kinds={"shape_dna": {"n_eigenvalues": 5}}
        )
    # The reference of the interrupted runs: one uninterrupted run of the command line.
    subprocess.run(
        _retrieval_command("module", ["index", "coll/labels.csv", "cli.sqlite", *SIGINT_ARGS]),
        cwd=base, env=_cli_environ(), capture_output=True, check=True, timeout=600,
    )  # fmt: skip
    _BASE24["path"] = base
    return base


def _setup24(ng, work: Path, names=None) -> None:
    """A copy of the base in `work`, broken files beside it, and the names of the expressions."""
    import sqlite3

    import retrieval

    base = _base24(ng)
    shutil.copytree(base, work, dirs_exist_ok=True)
    meshes = work / "coll" / "meshes"
    # The copies' models are the copied files: a run from the copied CSV moves an index's root
    # (nothing is described again: the same paths and contents).
    _rebuild24(work)
    retrieval.build_index(
        work / "hostile" / "labels.csv", work / "h.sqlite", {"shape_dna": {"n_eigenvalues": 5}}
    )
    (work / "empty.off").write_bytes(b"")
    (work / "garbage.off").write_bytes(bytes(range(256)) * 4)
    (work / "folder.off").mkdir()
    (work / "garbage.off.gz").write_bytes(gzip.compress(bytes(range(256)) * 4, mtime=0))
    (work / "notgz.off.gz").write_bytes((meshes / "blob_000.off").read_bytes())
    (work / "blob.off.gz").write_bytes(
        gzip.compress((meshes / "blob_000.off").read_bytes(), mtime=0)
    )
    (work / "random.sqlite").write_bytes(np.random.default_rng(0).bytes(8192))
    with sqlite3.connect(work / "foreign.sqlite") as other:
        other.execute("create table models (id integer, path text)")
        other.execute("insert into models values (1, 'x')")
    broken = work / "broken"
    broken.mkdir()
    shutil.copyfile(meshes / "blob_000.off", broken / "good.off")
    (broken / "bad.off").write_bytes(b"OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n")
    rows = (work / "coll" / "labels.csv").read_text().splitlines()
    (work / "short_labels.csv").write_text("\n".join(rows[:-1]) + "\n")
    (work / "other_labels.csv").write_text("file,class_name\nnope.off,a\n")
    (work / "extra_labels.csv").write_text("\n".join(rows) + "\nmeshes/nope.off,blob\n")
    # The labels.csv of coll, moved one folder up (paths relative to it must still resolve).
    (work / "moved_labels.csv").write_text(
        "\n".join([rows[0]] + [row.replace(",meshes/", ",coll/meshes/") for row in rows[1:]]) + "\n"
    )
    (work / "nocolumns.csv").write_text("name,label\nblob_000.off,blob\n")
    if names is None:
        return
    with retrieval.Index(work / "i.sqlite") as index:
        by_file = {model.file.name: model.id for model in index.models()}
    names.update(
        retrieval=retrieval,
        Q=work / "i.sqlite",
        H=work / "h.sqlite",
        F=meshes / "blob_000.off",
        FID=by_file["blob_000.off"],
        LAST=max(by_file.values()),
        IDS=sorted(by_file.values()),
        DESCRIBED=lambda: _described(ng, work),
        SD=lambda: _described(ng, work)["shape_dna"],
        from_descriptors=retrieval.Searcher.from_descriptors,
        HK=lambda: _described(ng, work)["hks"],
        sd_edit=lambda values: _dict_edit(
            _described(ng, work)["shape_dna"].to_dict(), "arrays/values", values
        ),
        ICO=ng.icosphere(2),
        exact=lambda kind="shape_dna", k=5, **kw: retrieval.query(
            work / "i.sqlite", by_file["blob_000.off"], kind=kind, k=k, **kw
        ),
        ann=lambda mode: _ann_tampered(work, names, mode),
        live=lambda change: _live_searcher(work, names, change),
        concurrent=lambda: _concurrent_approximate(work),
        closed_client=_closed_client,
        deep_json=lambda depth: "[" * depth + "]" * depth,
    )


def _rebuild24(work: Path, add=(), remove=()) -> None:
    """The audit's index built again from its labels.csv, with rows for copies of blob_001.off
    named `add` and without the files `remove`."""
    import retrieval

    labels = work / "coll" / "labels.csv"
    rows = labels.read_text().splitlines()
    rows = [row for row in rows if not any(f"meshes/{name}," in row for name in remove)]
    for name in add:
        shutil.copyfile(work / "coll" / "meshes" / "blob_001.off", work / "coll" / "meshes" / name)
        rows.append(f"{Path(name).stem},meshes/{name},blob")
    labels.write_text("\n".join(rows) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        retrieval.build_index(labels, work / "i.sqlite", KINDS24)


def _described(ng, work: Path) -> dict:
    """``Index.describe`` of blob_000.off by the audit's index (once a worker: the same index)."""
    import retrieval

    if "described" not in _BASE24:
        with retrieval.Index(work / "i.sqlite") as index:
            _BASE24["described"] = index.describe(work / "coll" / "meshes" / "blob_000.off")
    return dict(_BASE24["described"])


def _ann_tampered(work: Path, names, mode: str):
    """The approximate result for model FID before and after `mode` was done to the files of
    ``i.sqlite.ann/`` (a graph and its sidecar), each from a new searcher: (before, after)."""
    import hashlib

    import faiss

    retrieval, fid = names["retrieval"], names["FID"]

    def search():
        with retrieval.Searcher(
            work / "i.sqlite", "shape_dna", approximate=True, candidates=2
        ) as s:
            return s.search(fid, k=2)

    folder = work / "i.sqlite.ann"
    if mode == "ann_is_a_file":
        folder.write_bytes(b"not a folder\n")
        return None, search()
    before = search()
    sidecar_path = sorted(folder.glob("*.json"))[0]
    graph_path = sidecar_path.with_suffix(".faiss")
    sidecar = json.loads(sidecar_path.read_text())
    data = graph_path.read_bytes()
    rng = np.random.default_rng(0)

    def pair(new: bytes):
        """A consistent pair: the graph replaced and the sidecar's SHA-256 made to match."""
        graph_path.write_bytes(new)
        sidecar["sha256"] = hashlib.sha256(new).hexdigest()
        sidecar_path.write_text(json.dumps(sidecar))

    dim = faiss.deserialize_index(np.frombuffer(data, dtype=np.uint8)).d
    n = int(sidecar["key"]["n"])
    if mode == "graph_truncated":
        graph_path.write_bytes(data[: len(data) // 2])
    elif mode == "graph_random":
        graph_path.write_bytes(rng.bytes(len(data)))
    elif mode == "graph_empty":
        graph_path.write_bytes(b"")
    elif mode == "graph_missing":
        graph_path.unlink()
    elif mode == "graph_folder":
        graph_path.unlink()
        graph_path.mkdir()
    elif mode == "sidecar_missing":
        sidecar_path.unlink()
    elif mode == "sidecar_garbage":
        sidecar_path.write_bytes(rng.bytes(300))
    elif mode == "sidecar_list":
        sidecar_path.write_text("[1, 2]")
    elif mode == "sidecar_deep":
        sidecar_path.write_text("[" * 100000 + "]" * 100000)
    elif mode == "sidecar_huge_int":
        sidecar_path.write_text('{"key": ' + "9" * 5000 + "}")
    elif mode == "sidecar_key_n":
        sidecar["key"]["n"] = n + 1
        sidecar_path.write_text(json.dumps(sidecar))
    elif mode == "sidecar_key_data":
        sidecar["key"]["data"] = "0" * 64
        sidecar_path.write_text(json.dumps(sidecar))
    elif mode == "sidecar_sha":
        sidecar["sha256"] = "0" * 64
        sidecar_path.write_text(json.dumps(sidecar))
    elif mode == "sidecar_sha_nan":
        sidecar_path.write_text(json.dumps(dict(sidecar, sha256=math.nan)))
    elif mode == "pair_random":
        pair(rng.bytes(len(data)))
    elif mode == "pair_flipped":
        flipped = bytearray(data)
        for at in rng.choice(len(flipped), 40, replace=False):
            flipped[at] ^= 0xFF
        pair(bytes(flipped))
    elif mode == "pair_truncated":
        pair(data[: len(data) // 2])
    elif mode == "pair_flat_index":
        other = faiss.IndexFlatL2(dim)
        other.add(np.zeros((n, dim), dtype=np.float32))
        pair(faiss.serialize_index(other).tobytes())
    elif mode == "pair_other_dimension":
        other = faiss.IndexHNSWFlat(dim + 3, 32)
        other.add(rng.random((n, dim + 3)).astype(np.float32))
        pair(faiss.serialize_index(other).tobytes())
    elif mode == "pair_other_metric":
        other = faiss.IndexHNSWFlat(dim, 32, faiss.METRIC_INNER_PRODUCT)
        other.add(rng.random((n, dim)).astype(np.float32))
        pair(faiss.serialize_index(other).tobytes())
    elif mode == "pair_other_vectors":
        other = faiss.IndexHNSWFlat(dim, 32)
        other.add(rng.random((n, dim)).astype(np.float32) * 1e6)
        pair(faiss.serialize_index(other).tobytes())
    elif mode == "pair_bomb":
        other = faiss.IndexFlatL2(dim)
        other.add(np.zeros((n, dim), dtype=np.float32))
        raw = bytearray(faiss.serialize_index(other).tobytes())
        # IndexFlat: fourcc, d (int32), ntotal (int64), two int64, is_trained, metric (int32),
        # then the codes as a vector: its uint64 length, claimed here to be 2**50 bytes.
        raw[4 + 4 + 8 + 8 + 8 + 1 + 4 : 4 + 4 + 8 + 8 + 8 + 1 + 4 + 8] = struct.pack("<Q", 2**50)
        pair(bytes(raw))
    elif mode == "stale_more_models":
        _rebuild24(work, add=["copy.off"])
    else:
        raise KeyError(mode)
    return before, search()


def _live_searcher(work: Path, names, change: str):
    """A searcher made before the index changed, queried after: (its result, a new one's)."""
    retrieval = names["retrieval"]
    searcher = retrieval.Searcher(work / "i.sqlite", "shape_dna")
    meshes = work / "coll" / "meshes"
    if change == "model_removed":
        _rebuild24(work, remove=["ellipsoid_002.off"])
        target = names["FID"]
    elif change == "mesh_rewritten":
        shutil.copyfile(meshes / "ellipsoid_000.off", meshes / "blob_000.off")
        _rebuild24(work)
        target = meshes / "ellipsoid_001.off"
    else:
        raise KeyError(change)
    old = searcher.search(target, k=10)
    searcher.close()
    new = retrieval.query(work / "i.sqlite", target, kind="shape_dna", k=10)
    return old, new


_CONCURRENT_QUERY = """
import sys, retrieval
for _ in range(6):
    with retrieval.Searcher(sys.argv[1], "shape_dna", approximate=True, candidates=2) as s:
        print(s.search(int(sys.argv[2]), k=2).model_ids.tolist(), flush=True)
"""


def _concurrent_approximate(work: Path):
    """Two processes querying approximately while this one rebuilds the index with more
    models (every searcher of theirs meets a stale graph at some point): their exit statuses,
    the last line of their standard error and the files left in the .ann folder."""
    import retrieval

    with retrieval.Index(work / "i.sqlite") as index:
        first = min(model.id for model in index.models())
    retrieval.Searcher(work / "i.sqlite", "shape_dna", approximate=True).close()
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _CONCURRENT_QUERY, str(work / "i.sqlite"), str(first)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    for i in range(3):
        _rebuild24(work, add=[f"copy{i}.off"])
    outcomes = []
    for proc in procs:
        out, err = proc.communicate(timeout=120)
        tail = err.strip().splitlines()[-1] if err.strip() else ""
        outcomes.append((proc.returncode, tail, out.count("\n")))
    left = sorted(p.name for p in (work / "i.sqlite.ann").iterdir() if p.suffix == ".part")
    return outcomes, left


def _closed_client():
    import distributed

    client = distributed.Client(
        processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0"
    )
    client.close()
    return client


def _result_problem(result, retrieval, k=None) -> str | None:
    if not isinstance(result, retrieval.QueryResult):
        return f"returned {type(result).__name__}"
    distances, ids = np.asarray(result.distances), np.asarray(result.model_ids)
    if not np.isfinite(distances).all():
        return f"distances not finite: {distances.tolist()[:5]}"
    if (np.diff(distances) < 0).any():
        return f"distances not ascending: {distances.tolist()[:5]}"
    if len(set(ids.tolist())) != len(ids):
        return "a model twice among the hits"
    if k is not None and len(ids) > k:
        return f"{len(ids)} hits for k = {k}"
    if result.distances.flags.writeable or result.model_ids.flags.writeable:
        return "a writable array of a QueryResult"
    try:
        json.dumps(result.to_dict(), allow_nan=False)
    except (TypeError, ValueError) as exc:
        return f"to_dict is not JSON: {exc}"
    return None


def _checks24(ng, kind: str, names):
    """The checks of the issue-24 expressions, by name."""
    retrieval = names["retrieval"]
    if kind == "result":
        return lambda result, caught: _result_problem(result, retrieval)
    if kind.startswith(("same:", "ranks:")):
        ranks_only = kind.startswith("ranks:")
        reference_expr = kind.partition(":")[2]

        def check(result, caught):
            problem = _result_problem(result, retrieval)
            if problem:
                return problem
            reference = eval(reference_expr, names)  # noqa: S307 - the audit's own expression
            if result.model_ids.tolist() != reference.model_ids.tolist():
                return (
                    f"ranks {result.model_ids.tolist()}, the reference "
                    f"{reference.model_ids.tolist()}"
                )
            if ranks_only:
                return None
            scale = max(float(np.max(reference.distances, initial=0.0)), 1e-300)
            if np.abs(result.distances - reference.distances).max(initial=0.0) > 1e-12 * scale:
                return f"distances {result.distances[:3]} vs {reference.distances[:3]}"
            return None

        return check
    if kind == "self_first":
        # A query by an indexed file (or its .gz): the model itself at distance 0 exactly
        # (Index.describe makes the stored numbers to the bit), then the id query's hits.
        def check(result, caught):
            problem = _result_problem(result, retrieval)
            if problem:
                return problem
            if result.model_ids[0] != names["FID"] or result.distances[0] != 0.0:
                return (
                    f"first hit model {result.model_ids[0]} at {result.distances[0]!r}, not "
                    f"the indexed file's model {names['FID']} at 0"
                )
            return None

        return check
    if kind == "include_query":

        def check(result, caught):
            problem = _result_problem(result, retrieval)
            if problem:
                return problem
            if result.model_ids[0] != names["FID"] or result.distances[0] != 0.0:
                return "include_query=True does not put the model itself first at distance 0"
            return None

        return check
    if kind == "all_models":
        return lambda result, caught: (
            _result_problem(result, retrieval)
            or (
                None
                if sorted(result.model_ids.tolist())
                == [i for i in names["IDS"] if i != names["FID"]]
                else f"hits {result.model_ids.tolist()} are not every other model"
            )
        )
    if kind == "json_file":

        def check(path, caught):
            data = json.loads(Path(path).read_text())
            want = eval("exact()", names).to_dict()  # noqa: S307
            return None if data == want else "the JSON written differs from to_dict()"

        return check
    if kind == "ann_same":

        def check(pair, caught):
            before, after = pair
            problem = _result_problem(after, retrieval)
            if problem:
                return problem
            if before is None:
                return None
            if after.model_ids.tolist() != before.model_ids.tolist() or not np.array_equal(
                after.distances, before.distances
            ):
                return (
                    f"approximate hits {after.model_ids.tolist()} after the change, "
                    f"{before.model_ids.tolist()} before (files written by the searcher)"
                )
            return None

        return check
    if kind == "ann_exact":
        # After the index changed: the approximate result equals the exact one over the
        # collection as it is now (6 or 7 models, the graph asked for 2 candidates of them).
        def check(pair, caught):
            _, after = pair
            problem = _result_problem(after, retrieval)
            if problem:
                return problem
            exact = retrieval.query(names["Q"], names["FID"], kind="shape_dna", k=2)
            if after.model_ids.tolist() != exact.model_ids.tolist():
                return (
                    f"approximate hits {after.model_ids.tolist()}, the exact search's "
                    f"{exact.model_ids.tolist()} on the rebuilt index"
                )
            return None

        return check
    if kind == "live":

        def check(pair, caught):
            old, new = pair
            for result in pair:
                problem = _result_problem(result, retrieval)
                if problem:
                    return problem
            # A searcher is a snapshot (it read the descriptors once): the models it returns
            # may be gone from the index since; only their form is checked.
            return None

        return check
    if kind == "concurrent":

        def check(outcome, caught):
            runs, left = outcome
            bad = [run for run in runs if run[0] != 0]
            if bad:
                return f"a concurrent approximate query ended with exit {bad[0][0]}: {bad[0][1]}"
            if left:
                return f"partial files left in the .ann folder: {left[:3]}"
            return None

        return check
    if kind == "index_same":

        def check(summary, caught):
            with retrieval.Index(names["Q"]) as a, retrieval.Index(names["W"] / "c.sqlite") as b:
                ia, da = a.descriptors("shape_dna")
                ib, db = b.descriptors("shape_dna")
                if len(ia) != len(ib) or any(
                    not np.array_equal(x.arrays["values"], y.arrays["values"])
                    for x, y in zip(da, db, strict=True)
                ):
                    return "the index built here differs from the base index"
            return None

        return check
    raise KeyError(kind)


QUERY_TABLE = [
    # The index argument.
    ("exact()", "valid", [], "result"),
    ("retrieval.query(str(Q), FID, kind='shape_dna')", "valid", [], "same:exact(k=10)"),
    ("retrieval.query(retrieval.Index(Q), FID, kind='shape_dna')", "valid", [], "same:exact()"),
    (
        "retrieval.query(bytes(str(Q), 'utf-8'), FID, kind='shape_dna')",
        "either",
        ["index"],
        "same:exact()",
    ),
    ("retrieval.query(None, FID, kind='shape_dna')", "error", ["index"], None),
    ("retrieval.query(5, FID, kind='shape_dna')", "error", ["index"], None),
    ("retrieval.query(ICO, FID, kind='shape_dna')", "error", ["index"], None),
    ("retrieval.query(W / 'nope.sqlite', FID, kind='shape_dna')", "error", ["nope.sqlite"], None),
    (
        "retrieval.query(W, FID, kind='shape_dna')",
        "error",
        ["index", "folder", "nodalgraph-audit"],
        None,
    ),
    (
        "retrieval.query(W / 'random.sqlite', FID, kind='shape_dna')",
        "error",
        ["random.sqlite"],
        None,
    ),
    (
        "retrieval.query(W / 'foreign.sqlite', FID, kind='shape_dna')",
        "error",
        ["foreign.sqlite"],
        None,
    ),
    (
        "retrieval.query(W / 'coll' / 'labels.csv', FID, kind='shape_dna')",
        "error",
        ["labels.csv"],
        None,
    ),
    ("retrieval.query(W / 'plain', FID, kind='shape_dna')", "error", ["plain"], None),
    # kind: a name, unknown, not held, a mapping of weights.
    ("retrieval.query(Q, FID)", "error", ["fusion", "kind"], None),
    ("retrieval.query(Q, FID, kind='wks')", "error", ["wks"], None),
    ("retrieval.query(Q, FID, kind='nope')", "error", ["kind", "nope"], None),
    ("retrieval.query(Q, FID, kind='')", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind=5)", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind=None)", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind=['shape_dna'])", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind=('shape_dna',))", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind=b'shape_dna')", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': 1, 'hks': 2})", "valid", [], "result"),
    ("retrieval.query(Q, FID, kind={'shape_dna': 1})", "valid", [], "ranks:exact(k=10)"),
    ("retrieval.query(Q, FID, kind={'shape_dna': 7.5})", "valid", [], "ranks:exact(k=10)"),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': np.float32(2)})",
        "valid",
        [],
        "ranks:exact(k=10)",
    ),
    ("retrieval.query(Q, FID, kind={'shape_dna': 3})", "valid", [], "ranks:exact(k=10)"),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 1e-300})",
        "either",
        ["weight", "shape_dna"],
        "ranks:exact(k=10)",
    ),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 5e-324})",
        "either",
        ["weight", "shape_dna"],
        "ranks:exact(k=10)",
    ),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 1e308, 'hks': 1e308})",
        "either",
        ["weight", "shape_dna"],
        "result",
    ),
    ("retrieval.query(Q, FID, kind={'shape_dna': 0})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': -1})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': nan})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': inf})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': True})", "error", ["weight", "shape_dna"], None),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': np.True_})",
        "error",
        ["weight", "shape_dna"],
        None,
    ),
    ("retrieval.query(Q, FID, kind={'shape_dna': '1'})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': {}})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': None})", "error", ["weight", "shape_dna"], None),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 10**400})",
        "error",
        ["weight", "shape_dna"],
        None,
    ),
    ("retrieval.query(Q, FID, kind={'shape_dna': 1 + 1j})", "error", ["weight", "shape_dna"], None),
    ("retrieval.query(Q, FID, kind={})", "error", ["kind"], None),
    ("retrieval.query(Q, FID, kind={'fusion': 1})", "error", ["fusion"], None),
    ("retrieval.query(Q, FID, kind={'nope': 1})", "error", ["nope"], None),
    ("retrieval.query(Q, FID, kind={'shape_dna': 1, 'wks': 1})", "error", ["wks"], None),
    ("retrieval.query(Q, FID, kind={5: 1})", "error", ["kind"], None),
    # parameters.
    (
        "retrieval.query(Q, FID, kind='shape_dna', parameters={'n_eigenvalues': 5})",
        "valid",
        [],
        "same:exact(k=10)",
    ),
    ("retrieval.query(Q, FID, kind='shape_dna', parameters={})", "valid", [], "same:exact(k=10)"),
    (
        "retrieval.query(Q, FID, kind='shape_dna', parameters={'n_eigenvalues': 6})",
        "error",
        ["parameters", "n_eigenvalues"],
        None,
    ),
    (
        "retrieval.query(Q, FID, kind='shape_dna', parameters={'nope': 1})",
        "error",
        ["parameters", "nope"],
        None,
    ),
    ("retrieval.query(Q, FID, kind='shape_dna', parameters=5)", "error", ["parameters"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', parameters='x')", "error", ["parameters"], None),
    (
        "retrieval.query(Q, FID, kind='shape_dna', parameters={'n_eigenvalues': nan})",
        "error",
        ["parameters", "n_eigenvalues"],
        None,
    ),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 1}, "
        "parameters={'shape_dna': {'n_eigenvalues': 5}})",
        "valid",
        [],
        "ranks:exact(k=10)",
    ),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 1}, parameters={'hks': {}})",
        "error",
        ["parameters", "hks"],
        None,
    ),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 1}, parameters={'shape_dna': 5})",
        "error",
        ["parameters", "shape_dna"],
        None,
    ),
    # approximate and candidates.
    (
        "retrieval.query(Q, FID, kind='shape_dna', approximate=True)",
        "valid",
        [],
        "same:exact(k=10)",
    ),
    (
        "retrieval.query(Q, FID, kind='shape_dna', approximate=np.True_)",
        "valid",
        [],
        "same:exact(k=10)",
    ),
    ("retrieval.query(Q, FID, kind='shape_dna', approximate=1)", "error", ["approximate"], None),
    (
        "retrieval.query(Q, FID, kind='shape_dna', approximate='yes')",
        "error",
        ["approximate"],
        None,
    ),
    ("retrieval.query(Q, FID, kind='shape_dna', approximate=None)", "error", ["approximate"], None),
    (
        "retrieval.query(Q, FID, kind={'shape_dna': 1, 'hks': 2}, approximate=True)",
        "valid",
        [],
        "same:retrieval.query(Q, FID, kind={'shape_dna': 1, 'hks': 2})",
    ),
    (
        "retrieval.query(Q, FID, kind='nodal_counts', approximate=True)",
        "valid",
        [],
        "same:exact('nodal_counts', k=10)",
    ),
    (
        "retrieval.query(Q, FID, kind='hks', approximate=True)",
        "valid",
        [],
        "same:exact('hks', k=10)",
    ),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True, candidates=2).search(FID, 2)",
        "valid",
        [],
        "result",
    ),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True, candidates=np.int64(3)).search(FID)",
        "valid",
        [],
        "result",
    ),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True, candidates=10**30).search(FID, 5)",
        "either",
        ["candidates"],
        "same:exact()",
    ),
    ("retrieval.Searcher(Q, 'shape_dna', candidates=0)", "error", ["candidates"], None),
    ("retrieval.Searcher(Q, 'shape_dna', candidates=-1)", "error", ["candidates"], None),
    ("retrieval.Searcher(Q, 'shape_dna', candidates=2.5)", "error", ["candidates"], None),
    ("retrieval.Searcher(Q, 'shape_dna', candidates=True)", "error", ["candidates"], None),
    ("retrieval.Searcher(Q, 'shape_dna', candidates='5')", "error", ["candidates"], None),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True).search(FID, candidates=0)",
        "error",
        ["candidates"],
        None,
    ),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True).search(FID, candidates=nan)",
        "error",
        ["candidates"],
        None,
    ),
    # k.
    ("exact(k=np.int64(3))", "valid", [], "result"),
    ("exact(k=np.uint8(3))", "valid", [], "result"),
    ("exact(k=10**30)", "valid", [], "all_models"),
    ("exact(k=2**63 + 5)", "valid", [], "all_models"),
    ("exact(k=np.uint64(2**64 - 1))", "valid", [], "all_models"),
    (
        "retrieval.query(Q, FID, kind='shape_dna', k=10**30, approximate=True)",
        "valid",
        [],
        "all_models",
    ),
    ("retrieval.query(Q, FID, kind='shape_dna', k=0)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=-1)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=2.5)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=3.0)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=True)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k='3')", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=None)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=nan)", "error", ["k"], None),
    ("retrieval.query(Q, FID, kind='shape_dna', k=-10**30)", "error", ["k"], None),
    # include_query.
    ("exact(include_query=True)", "valid", [], "include_query"),
    ("exact(include_query=np.True_)", "valid", [], "include_query"),
    (
        "retrieval.query(Q, FID, kind='shape_dna', include_query=1)",
        "error",
        ["include_query"],
        None,
    ),
    (
        "retrieval.query(Q, FID, kind='shape_dna', include_query='yes')",
        "error",
        ["include_query"],
        None,
    ),
    (
        "retrieval.query(Q, FID, kind='shape_dna', include_query=None)",
        "error",
        ["include_query"],
        None,
    ),
    (
        "retrieval.query(Q, FID, kind='shape_dna', include_query=True, approximate=True)",
        "valid",
        [],
        "include_query",
    ),
    # Targets: model ids.
    ("retrieval.query(Q, np.int64(FID), kind='shape_dna', k=5)", "valid", [], "same:exact()"),
    ("retrieval.query(Q, np.uint8(FID), kind='shape_dna', k=5)", "valid", [], "same:exact()"),
    ("retrieval.query(Q, 0, kind='shape_dna')", "error", ["target", "0"], None),
    ("retrieval.query(Q, -1, kind='shape_dna')", "error", ["target", "-1"], None),
    ("retrieval.query(Q, LAST + 1, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, 2**63, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, 2**70, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, -(2**70), kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, 10**400, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, np.uint64(2**64 - 1), kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, True, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, np.True_, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, float(FID), kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, None, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, [FID], kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, np.array([FID]), kind='shape_dna')", "error", ["target"], None),
    (
        "retrieval.query(Q, np.array(FID), kind='shape_dna')",
        "either",
        ["target"],
        "same:exact(k=10)",
    ),
    ("retrieval.query(Q, LAST + 1, kind='shape_dna', approximate=True)", "error", ["target"], None),
    # Targets: mesh files and meshes.
    ("retrieval.query(Q, F, kind='shape_dna', k=5)", "valid", [], "self_first"),
    ("retrieval.query(Q, str(F), kind='shape_dna', k=5)", "valid", [], "self_first"),
    ("retrieval.query(Q, W / 'blob.off.gz', kind='shape_dna', k=5)", "valid", [], "self_first"),
    ("retrieval.query(Q, F, kind={'shape_dna': 1, 'hks': 1}, k=5)", "valid", [], "self_first"),
    ("retrieval.query(Q, F, kind='hks', k=5)", "valid", [], "self_first"),
    ("retrieval.query(Q, F, kind='shape_dna', k=5, approximate=True)", "valid", [], "self_first"),
    ("retrieval.query(Q, ng.load_mesh(F), kind='shape_dna', k=5)", "valid", [], "self_first"),
    ("retrieval.query(Q, W / 'missing.off', kind='shape_dna')", "error", ["missing.off"], None),
    ("retrieval.query(Q, W / 'empty.off', kind='shape_dna')", "error", ["empty.off"], None),
    ("retrieval.query(Q, W / 'garbage.off', kind='shape_dna')", "error", ["garbage.off"], None),
    ("retrieval.query(Q, W / 'folder.off', kind='shape_dna')", "error", ["folder.off"], None),
    (
        "retrieval.query(Q, W / 'garbage.off.gz', kind='shape_dna')",
        "error",
        ["garbage.off.gz"],
        None,
    ),
    ("retrieval.query(Q, W / 'notgz.off.gz', kind='shape_dna')", "error", ["notgz.off.gz"], None),
    ("retrieval.query(Q, W / 'plain', kind='shape_dna')", "error", ["plain"], None),
    ("retrieval.query(Q, W / 'broken' / 'bad.off', kind='shape_dna')", "error", ["bad.off"], None),
    (
        "retrieval.query(Q, W / 'coll' / 'labels.csv', kind='shape_dna')",
        "error",
        ["labels.csv"],
        None,
    ),
    ("retrieval.query(Q, '', kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, '1', kind='shape_dna')", "error", ["1"], None),
    ("retrieval.query(Q, b'x.off', kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, Q, kind='shape_dna')", "error", ["i.sqlite"], None),
    (
        "retrieval.query(Q, '/proc/self/mem', kind='shape_dna')",
        "error",
        ["/proc/self/mem", "mem"],
        None,
    ),
    (
        "retrieval.query(Q, ng.Mesh(np.zeros((3, 3)) + np.eye(3), [[0, 1, 2]]), kind='shape_dna')",
        "either",
        ["target", "mesh"],
        "result",
    ),
    # Targets: descriptors.
    (
        "retrieval.query(Q, SD(), kind='shape_dna', k=5)",
        "valid",
        [],
        "self_first",
    ),
    ("retrieval.query(Q, DESCRIBED(), kind='shape_dna', k=5)", "valid", [], "self_first"),
    (
        "retrieval.query(Q, DESCRIBED(), kind={'shape_dna': 2, 'nodal_counts': 1}, k=5)",
        "valid",
        [],
        "self_first",
    ),
    (
        "retrieval.query(Q, ng.describe(ICO, 'wks'), kind='shape_dna')",
        "error",
        ["target", "shape_dna"],
        None,
    ),
    (
        "retrieval.query(Q, ng.describe(ICO, 'shape_dna', n_eigenvalues=6), kind='shape_dna')",
        "error",
        ["target", "n_eigenvalues"],
        None,
    ),
    (
        "retrieval.query(Q, ng.describe(ICO, 'shape_dna', n_eigenvalues=5, max_vertices=None), "
        "kind='shape_dna')",
        "error",
        ["target", "max_vertices"],
        None,
    ),
    (
        "retrieval.query(Q, ng.describe(ICO, 'shape_dna', n_eigenvalues=5, max_vertices=5000), "
        "kind='shape_dna')",
        "valid",
        [],
        "result",
    ),
    (
        "retrieval.query(Q, ng.Descriptor.from_dict(sd_edit([1e300] * 5)), kind='shape_dna')",
        "either",
        ["target", "values"],
        "result",
    ),
    (
        "retrieval.query(Q, ng.Descriptor.from_dict(sd_edit([nan] * 5)), kind='shape_dna')",
        "error",
        ["values"],
        None,
    ),
    (
        "retrieval.query(Q, ng.Descriptor.from_dict(sd_edit([1.0] * 4)), kind='shape_dna')",
        "error",
        ["values"],
        None,
    ),
    ("retrieval.query(Q, {}, kind='shape_dna')", "error", ["target"], None),
    ("retrieval.query(Q, {'shape_dna': 5}, kind='shape_dna')", "error", ["target"], None),
    (
        "retrieval.query(Q, {'hks': SD()}, kind='shape_dna', k=5)",
        "either",
        ["target"],
        "self_first",
    ),
    # Searcher.from_descriptors.
    ("retrieval.Searcher.from_descriptors([])", "error", ["descriptors"], None),
    ("retrieval.Searcher.from_descriptors(iter([]))", "error", ["descriptors"], None),
    ("retrieval.Searcher.from_descriptors(None)", "error", ["descriptors"], None),
    ("retrieval.Searcher.from_descriptors('abc')", "error", ["descriptors"], None),
    (
        "retrieval.Searcher.from_descriptors(SD())",
        "error",
        ["descriptors"],
        None,
    ),
    ("retrieval.Searcher.from_descriptors([None])", "error", ["descriptors"], None),
    (
        "retrieval.Searcher.from_descriptors([SD(), 5])",
        "error",
        ["descriptors"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD(), HK()])",
        "error",
        ["descriptors", "kind"],
        None,
    ),
    (
        "from_descriptors([SD(), ng.describe(ICO, 'shape_dna', n_eigenvalues=6)])",
        "error",
        ["descriptors", "parameters"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 3).search(0, 2)",
        "valid",
        [],
        "result",
    ),
    (
        "from_descriptors((d for d in [HK()] * 3), approximate=True).search(1, 2)",
        "valid",
        [],
        "result",
    ),
    (
        "from_descriptors([SD()], approximate=True).search(0, include_query=True)",
        "valid",
        [],
        "result",
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, [1, 1])",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, [1, True])",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, [1.0, 2.0])",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, ['a', 'b'])",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, [2**64, 1])",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, [1])",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, 'ab')",
        "error",
        ["model_ids"],
        None,
    ),
    (
        "from_descriptors([SD()] * 2, np.array([7, -3])).search(-3, include_query=True)",
        "valid",
        [],
        "result",
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, paths=[1, 2])",
        "error",
        ["paths"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, labels=['a'])",
        "error",
        ["labels"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2, labels='ab')",
        "error",
        ["labels"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2).search(F)",
        "error",
        ["target"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2).search(5)",
        "error",
        ["target", "5"],
        None,
    ),
    (
        "retrieval.Searcher.from_descriptors([SD()] * 2).search(ng.describe(ICO, 'hks'))",
        "error",
        ["target"],
        None,
    ),
    # A closed searcher, QueryResult and its JSON.
    (
        "(lambda s: (s.close(), s.search(F))[1])(retrieval.Searcher(Q, 'shape_dna'))",
        "error",
        ["target"],
        None,
    ),
    (
        "(lambda s: (s.close(), s.search(FID, 5))[1])(retrieval.Searcher(Q, 'shape_dna'))",
        "valid",
        [],
        "same:exact()",
    ),
    ("exact().format_table()", "valid", [], None),
    ("exact().write_json(W / 'r.json')", "valid", [], "json_file"),
    ("exact().write_json(str(W / 'r.json'))", "valid", [], "json_file"),
    ("exact().write_json(W)", "error", ["path", "nodalgraph-audit"], None),
    ("exact().write_json(W / 'plain' / 'r.json')", "error", ["plain"], None),
    ("exact().write_json(W / 'nope' / 'r.json')", "valid", [], "json_file"),
    ("exact().write_json(W / 'r.txt')", "error", ["r.txt"], None),
    ("exact().write_json('/proc/r.json')", "error", ["/proc/r.json"], None),
    ("exact().write_json('')", "error", ["path"], None),
    ("exact().write_json(None)", "error", ["path"], None),
    ("exact().write_json(5)", "error", ["path"], None),
    ("exact().write_json(W / 'folder.off')", "error", ["folder.off"], None),
    # Searchers made before the index changed under them.
    ("live('model_removed')", "valid", [], "live"),
    ("live('mesh_rewritten')", "valid", [], "live"),
]

ANN_MODES = [
    ("graph_truncated", "ann_same"),
    ("graph_random", "ann_same"),
    ("graph_empty", "ann_same"),
    ("graph_missing", "ann_same"),
    ("graph_folder", "ann_same"),
    ("sidecar_missing", "ann_same"),
    ("sidecar_garbage", "ann_same"),
    ("sidecar_list", "ann_same"),
    ("sidecar_deep", "ann_same"),
    ("sidecar_huge_int", "ann_same"),
    ("sidecar_key_n", "ann_same"),
    ("sidecar_key_data", "ann_same"),
    ("sidecar_sha", "ann_same"),
    ("sidecar_sha_nan", "ann_same"),
    ("pair_random", "ann_same"),
    ("pair_flipped", "ann_same"),
    ("pair_truncated", "ann_same"),
    ("pair_flat_index", "ann_same"),
    ("pair_other_dimension", "ann_same"),
    ("pair_other_metric", "ann_same"),
    ("pair_other_vectors", "ann_same"),
    ("pair_bomb", "ann_same"),
    ("ann_is_a_file", "ann_same"),
    ("stale_more_models", "ann_exact"),
]
ANN_TABLE = [(f"ann({mode!r})", "valid", [], check) for mode, check in ANN_MODES] + [
    ("concurrent()", "valid", [], "concurrent"),
]

_BUILD24 = (
    "retrieval.build_index(W / 'coll' / 'labels.csv', W / 'c.sqlite', "
    "kinds={'shape_dna': {'n_eigenvalues': 5}}"
)
CLUSTER_TABLE = [
    (_BUILD24 + ", scheduler='')", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler='tcp://')", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler='http://x')", "error", ["scheduler", "http://x"], None),
    (
        _BUILD24 + ", scheduler='tcp://127.0.0.1:1')",
        "error",
        ["scheduler", "tcp://127.0.0.1:1"],
        None,
    ),
    (_BUILD24 + ", scheduler='tcp://127.0.0.1:99999')", "error", ["scheduler", "99999"], None),
    (_BUILD24 + ", scheduler='tcp://[::1')", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler='inproc://nope')", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler=8786)", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler=b'tcp://127.0.0.1:1')", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler=True)", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler=['tcp://127.0.0.1:1'])", "error", ["scheduler"], None),
    (_BUILD24 + ", scheduler=closed_client())", "error", ["scheduler", "closed"], None),
    (_BUILD24 + ", scheduler='tcp://127.0.0.1:1', jobs=2)", "error", ["jobs"], None),
    (_BUILD24 + ", scheduler=None)", "valid", [], "index_same"),
]


def _expr_cases24(category, table, setup, rng, count, timeout=60.0):
    cases = _tables23(category, table, None, rng, count)
    for case in cases:
        case[3]["env24"] = True
        case[3]["setup"] = setup
    return [(g, s, h, p, timeout) for g, s, h, p, _ in cases]


def gen_query(rng, count):
    return _expr_cases24("retrieval query", QUERY_TABLE, "query", rng, count)


def gen_ann_files(rng, count):
    return _expr_cases24("ann files", ANN_TABLE, "query", rng, count, timeout=150.0)


def gen_cluster(rng, count):
    return _expr_cases24("retrieval cluster", CLUSTER_TABLE, "query", rng, count, timeout=90.0)


# The command line: (arguments, expected, names the message must name, check of the output).
# "usage": exit 2 and one line on standard error; "fail": exit 1, one line; "ok": exit 0.
RETRIEVAL_CLI_CASES = [
    ([], "usage", ["command"], None),
    (["nope"], "usage", ["nope"], None),
    (["--bogus"], "usage", ["--bogus"], None),
    (["index"], "usage", ["SOURCE"], None),
    (["index", "coll"], "usage", ["INDEX"], None),
    (["index", "coll", "n.sqlite", "extra"], "usage", ["extra"], None),
    (["index", "missing", "n.sqlite", "--kinds", "shape_dna"], "usage", ["missing"], None),
    (["index", "coll", "n.sqlite", "--kinds", "nope"], "usage", ["--kinds", "nope"], None),
    (["index", "coll", "n.sqlite", "--kinds"], "usage", ["--kinds"], None),
    (["index", "coll", "n.sqlite", "--jobs", "0"], "usage", ["--jobs"], None),
    (["index", "coll", "n.sqlite", "--jobs", "x"], "usage", ["--jobs"], None),
    (["index", "coll", "n.sqlite", "--jobs", "99999999999999999999"], "usage", ["--jobs"], None),
    (["index", "coll", "n.sqlite", "--max-vertices", "0"], "usage", ["--max-vertices"], None),
    (["index", "coll", "n.sqlite", "--timeout", "nan"], "usage", ["--timeout"], None),
    (["index", "coll", "n.sqlite", "--timeout", "-1"], "usage", ["--timeout"], None),
    (["index", "coll", "n.sqlite", "--timeout", "1e999"], "usage", ["--timeout"], None),
    (["index", "coll", "plain", "--kinds", "shape_dna"], "usage", ["plain"], None),
    (["index", "coll", "random.sqlite", "--kinds", "shape_dna"], "usage", ["random.sqlite"], None),
    (
        ["index", "coll", "foreign.sqlite", "--kinds", "shape_dna"],
        "usage",
        ["foreign.sqlite"],
        None,
    ),
    (["index", "coll", "coll", "--kinds", "shape_dna"], "usage", ["coll"], None),
    (["index", "coll", "plain/n.sqlite", "--kinds", "shape_dna"], "usage", ["plain"], None),
    (
        ["index", "nocolumns.csv", "n.sqlite", "--kinds", "shape_dna"],
        "usage",
        ["nocolumns.csv"],
        None,
    ),
    (["index", "plain", "n.sqlite", "--kinds", "shape_dna"], "usage", ["plain"], None),
    (["index", "empty.off", "n.sqlite", "--kinds", "shape_dna"], "usage", ["empty.off"], None),
    (
        ["index", "coll", "n.sqlite", "--kinds", "shape_dna", "--scheduler", ""],
        "usage",
        ["scheduler"],
        None,
    ),
    (
        ["index", "coll", "n.sqlite", "--kinds", "shape_dna", "--scheduler", "http://x"],
        "usage",
        ["scheduler"],
        None,
    ),
    (
        ["index", "coll", "n.sqlite", "--kinds", "shape_dna", "--scheduler", "tcp://127.0.0.1:1"],
        "usage",
        ["scheduler"],
        None,
    ),
    (
        [
            "index",
            "coll",
            "n.sqlite",
            "--kinds",
            "shape_dna",
            "--jobs",
            "2",
            "--scheduler",
            "tcp://127.0.0.1:1",
        ],
        "usage",
        ["jobs", "scheduler"],
        None,
    ),
    (["index", "broken", "b.sqlite", "--kinds", "shape_dna"], "fail", ["bad.off"], None),
    (
        ["index", "hostile/labels.csv", "h2.sqlite", "--kinds", "shape_dna"],
        "ok",
        [],
        "hostile_index",
    ),
    (
        ["index", "coll/labels.csv", "i.sqlite", "--kinds", "shape_dna", "hks", "nodal_counts"],
        "ok",
        [],
        None,
    ),
    (["query"], "usage", ["INDEX"], None),
    (["query", "i.sqlite"], "usage", ["MESH_FILE", "--id"], None),
    (["query", "i.sqlite", "--id", "1"], "usage", ["--kind", "fusion"], None),
    (["query", "i.sqlite", "--id", "1", "--kind", "shape_dna"], "ok", [], "table"),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "-"],
        "ok",
        [],
        "json_stdout",
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "-", "--approximate"],
        "ok",
        [],
        "json_stdout",
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna=1", "hks=2", "--json", "-"],
        "ok",
        [],
        "json_stdout",
    ),
    (
        ["query", "i.sqlite", "coll/meshes/blob_000.off", "--kind", "hks", "--json", "-"],
        "ok",
        [],
        "json_stdout",
    ),
    (
        [
            "query",
            "i.sqlite",
            "blob.off.gz",
            "--kind",
            "shape_dna",
            "-k",
            "99999999999999999999999",
        ],
        "ok",
        [],
        "table",
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "r.json"],
        "ok",
        [],
        "json_file",
    ),
    (
        ["query", "i.sqlite", "coll/meshes/blob_000.off", "--id", "1", "--kind", "shape_dna"],
        "usage",
        ["MESH_FILE", "--id"],
        None,
    ),
    (["query", "i.sqlite", "--id", "0", "--kind", "shape_dna"], "usage", ["0"], None),
    (["query", "i.sqlite", "--id", "-1", "--kind", "shape_dna"], "usage", ["--id"], None),
    (["query", "i.sqlite", "--id", "1.5", "--kind", "shape_dna"], "usage", ["--id"], None),
    (["query", "i.sqlite", "--id", "x", "--kind", "shape_dna"], "usage", ["--id"], None),
    (
        ["query", "i.sqlite", "--id", "99999999999999999999999", "--kind", "shape_dna"],
        "usage",
        ["--id", "99999999999999999999999"],
        None,
    ),
    (["query", "i.sqlite", "--id", "1", "--kind", "fusion"], "usage", ["fusion"], None),
    (["query", "i.sqlite", "--id", "1", "--kind", "wks"], "usage", ["wks"], None),
    (["query", "i.sqlite", "--id", "1", "--kind", "nope"], "usage", ["--kind", "nope"], None),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--fuse", "hks=1"],
        "usage",
        ["--fuse", "--kind"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna=0"],
        "usage",
        ["--fuse", "shape_dna"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna=nan"],
        "usage",
        ["--fuse", "shape_dna"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna=inf"],
        "usage",
        ["--fuse", "shape_dna"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna=1e999"],
        "usage",
        ["--fuse", "shape_dna"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna"],
        "usage",
        ["--fuse", "shape_dna"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--fuse", "shape_dna=1", "shape_dna=2"],
        "usage",
        ["--fuse", "shape_dna"],
        None,
    ),
    (["query", "i.sqlite", "--id", "1", "--fuse", "wks=1"], "usage", ["wks"], None),
    (["query", "i.sqlite", "--id", "1", "--fuse", "fusion=1"], "usage", ["--fuse", "fusion"], None),
    (["query", "i.sqlite", "--id", "1", "--fuse"], "usage", ["--fuse"], None),
    (["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "-k", "0"], "usage", ["-k"], None),
    (["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "-k", "x"], "usage", ["-k"], None),
    (["query", "i.sqlite", "missing.off", "--kind", "shape_dna"], "usage", ["missing.off"], None),
    (["query", "i.sqlite", "empty.off", "--kind", "shape_dna"], "usage", ["empty.off"], None),
    (["query", "i.sqlite", "garbage.off", "--kind", "shape_dna"], "usage", ["garbage.off"], None),
    (["query", "i.sqlite", "folder.off", "--kind", "shape_dna"], "usage", ["folder.off"], None),
    (
        ["query", "i.sqlite", "garbage.off.gz", "--kind", "shape_dna"],
        "usage",
        ["garbage.off.gz"],
        None,
    ),
    (["query", "i.sqlite", "broken/bad.off", "--kind", "shape_dna"], "usage", ["bad.off"], None),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "plain/r.json"],
        "usage",
        ["plain"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "r.txt"],
        "usage",
        ["r.txt", "--json"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "coll"],
        "usage",
        ["coll", "--json"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", "/proc/r.json"],
        "usage",
        ["/proc/r.json"],
        None,
    ),
    (
        ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--json", ""],
        "usage",
        ["--json"],
        None,
    ),
    (
        ["query", "missing.sqlite", "--id", "1", "--kind", "shape_dna"],
        "usage",
        ["missing.sqlite"],
        None,
    ),
    (
        ["query", "random.sqlite", "--id", "1", "--kind", "shape_dna"],
        "usage",
        ["random.sqlite"],
        None,
    ),
    (
        ["query", "foreign.sqlite", "--id", "1", "--kind", "shape_dna"],
        "usage",
        ["foreign.sqlite"],
        None,
    ),
    (["query", "plain", "--id", "1", "--kind", "shape_dna"], "usage", ["plain"], None),
    (["query", "coll", "--id", "1", "--kind", "shape_dna"], "usage", ["coll"], None),
    (["query", "h.sqlite", "--id", "1", "-k", "1", "--json", "-"], "ok", [], "hostile_json"),
    (["query", "h.sqlite", "--id", "1", "-k", "1"], "ok", [], "hostile_table"),
    (["info"], "usage", ["INDEX"], None),
    (["info", "i.sqlite"], "ok", [], "table"),
    (["info", "i.sqlite", "--json"], "ok", [], "json_stdout"),
    (["info", "h.sqlite", "--json"], "ok", [], "hostile_info"),
    (["info", "h.sqlite"], "ok", [], "hostile_table"),
    (["info", "random.sqlite"], "usage", ["random.sqlite"], None),
    (["info", "foreign.sqlite"], "usage", ["foreign.sqlite"], None),
    (["info", "coll"], "usage", ["coll"], None),
    (["info", "empty.off"], "usage", ["empty.off"], None),
    (["info", "i.sqlite", "--json", "x"], "usage", ["x"], None),
    (["evaluate"], "usage", ["INDEX"], None),
    (["evaluate", "i.sqlite"], "ok", [], "table"),
    (
        ["evaluate", "i.sqlite", "--kinds", "shape_dna", "--json", "e.json", "--csv", "e.csv"],
        "ok",
        [],
        None,
    ),
    (["evaluate", "i.sqlite", "--kinds", "wks"], "usage", ["wks"], None),
    (["evaluate", "i.sqlite", "--labels", "moved_labels.csv"], "ok", [], "table"),
    (
        ["evaluate", "i.sqlite", "--labels", "short_labels.csv"],
        "usage",
        ["--labels", "short_labels.csv"],
        None,
    ),
    (
        ["evaluate", "i.sqlite", "--labels", "other_labels.csv"],
        "usage",
        ["--labels", "other_labels.csv"],
        None,
    ),
    (
        ["evaluate", "i.sqlite", "--labels", "extra_labels.csv"],
        "usage",
        ["--labels", "extra_labels.csv"],
        None,
    ),
    (
        ["evaluate", "i.sqlite", "--labels", "nocolumns.csv"],
        "usage",
        ["--labels", "nocolumns.csv"],
        None,
    ),
    (
        ["evaluate", "i.sqlite", "--labels", "random.sqlite"],
        "usage",
        ["--labels", "random.sqlite"],
        None,
    ),
    (
        ["evaluate", "i.sqlite", "--labels", "missing.csv"],
        "usage",
        ["--labels", "missing.csv"],
        None,
    ),
    (["evaluate", "i.sqlite", "--plots", "plain"], "usage", ["--plots", "plain"], None),
    (["evaluate", "i.sqlite", "--plots", "plain/sub"], "usage", ["--plots", "plain"], None),
    (["evaluate", "i.sqlite", "--html", "/proc/r.html"], "usage", ["--html", "/proc/r.html"], None),
    (["evaluate", "i.sqlite", "--html", "plain/r.html"], "usage", ["--html", "plain"], None),
    (["evaluate", "i.sqlite", "--html", "coll"], "usage", ["--html", "coll"], None),
    (["evaluate", "i.sqlite", "--html", "r.txt"], "usage", ["--html", "r.txt"], None),
    (["evaluate", "i.sqlite", "--json", "-"], "usage", ["--json"], None),
    (["evaluate", "i.sqlite", "--top-k", "0"], "usage", ["--top-k"], None),
    (["evaluate", "random.sqlite"], "usage", ["random.sqlite"], None),
    (["evaluate", "h.sqlite", "--html", "h.html"], "ok", [], "hostile_html"),
    (["demo", "--out", "plain"], "usage", ["--out", "plain"], None),
    (["demo", "--per-class", "1"], "usage", ["--per-class"], None),
    (["demo", "--classes", "nope"], "usage", ["--classes", "nope"], None),
    (["demo", "--jobs", "0"], "usage", ["--jobs"], None),
]


def gen_retrieval_cli(rng, count):
    table = RETRIEVAL_CLI_CASES
    if count < len(table):
        table = [table[i] for i in sorted(rng.choice(len(table), count, replace=False))]
    cases = []
    for args, expect, names, check in table:
        form = "script" if rng.random() < 0.5 else "module"
        shown = "nodalgraph-retrieval" if form == "script" else "python -m retrieval"
        summary = shown + " " + " ".join(repr(a) if a == "" or " " in a else a for a in args)
        params = {
            "args": args,
            "expect": expect,
            "names": names,
            "check": check,
            "form": form,
            "memory": 6 << 30,
        }
        group = f"retrieval cli: {' '.join(repr(a) if a == '' else a for a in args)}"
        cases.append((group, summary, "retrieval_cli", params, 120.0))
    # SIGINT at a time after the start (the first two land in Python's imports), or after the
    # index file appeared (the run is describing: every model is committed on its own).
    cases += [
        (
            f"retrieval cli: index interrupted by SIGINT {delay} s after {start}",
            f"nodalgraph-retrieval index coll/labels.csv s.sqlite, SIGINT {delay} s after "
            f"{start}, resumed",
            "retrieval_sigint",
            {"delay": delay, "start": start, "memory": 6 << 30},
            200.0,
        )
        for start, delay in [
            ("the start", 0.3),
            ("the start", 1.0),
            ("the index file appeared", 0.0),
            ("the index file appeared", 0.3),
            ("the index file appeared", 0.8),
            ("the index file appeared", 1.5),
        ]
    ]
    cases += [
        (
            f"retrieval cli: the same query in two processes ({' '.join(extra)})",
            "python -m retrieval query i.sqlite twice: " + " ".join(extra),
            "retrieval_twice",
            {"extra": extra, "memory": 6 << 30},
            120.0,
        )
        for extra in (
            ["--id", "1", "--kind", "shape_dna"],
            ["--id", "2", "--kind", "hks", "--approximate"],
            ["--id", "3", "--fuse", "shape_dna=1", "hks=1", "nodal_counts=1", "--approximate"],
            ["coll/meshes/ellipsoid_001.off", "--kind", "nodal_counts"],
        )
    ]
    return cases


def _retrieval_command(form: str, args) -> list:
    if form == "script":
        exe = shutil.which("nodalgraph-retrieval") or str(
            Path(sys.executable).with_name("nodalgraph-retrieval")
        )
        return [exe, *args]
    return [sys.executable, "-m", "retrieval", *args]


def _cli_output_problem(check, out: str, work: Path) -> str | None:
    if check is None:
        return None
    if check == "table":
        return None if out.strip() else "nothing on standard output"
    if check in ("json_stdout", "hostile_json", "hostile_info"):
        try:
            data = json.loads(out)
        except ValueError as exc:
            return f"standard output is not JSON ({exc}): {_short(out, 80)!r}"
        if check == "hostile_json":
            labels = [hit.get("label") for hit in data.get("hits", [])]
            if not set(labels) <= set(HOSTILE_LABELS):
                return f"labels read back {labels}, written {HOSTILE_LABELS}"
        if check == "hostile_info":
            text = json.dumps(data)
            if not all(json.dumps(label)[1:-1] in text for label in HOSTILE_LABELS):
                return "info --json does not give the labels as written"
        return None
    if check == "mp_json":
        data = json.loads(out)
        if data.get("mutual_proximity") is not True:
            return f"mutual_proximity is {data.get('mutual_proximity')!r} in the JSON"
        if any(str(hit["distance"]).startswith("-") for hit in data["hits"]):
            return "a negative distance (-0.0?) in the JSON"
        return None
    if check == "mp_rows":
        rows = [line.split()[0] for line in out.splitlines() if "+mp " in line]
        return None if rows else "no KIND+mp row in the table"
    if check == "json_file":
        try:
            json.loads((work / "r.json").read_text())
        except (OSError, ValueError) as exc:
            return f"r.json: {exc}"
        return None
    if check == "hostile_table":
        # A label's line break must not start a line of its own that looks like a result.
        if "\nsecond line" in out or "\nbreak.off" in out:
            return "a label's line break printed raw: the table has a line that is no row"
        return None
    if check == "hostile_html":
        page = (work / "h.html").read_text(encoding="utf-8")
        raw = [text for text in ("<script>alert(", "<img src=x onerror") if text in page]
        return f"the report holds {raw} unescaped" if raw else None
    if check == "hostile_index":
        import sqlite3

        with sqlite3.connect(work / "h2.sqlite") as db:
            tables = {r[0] for r in db.execute("select name from sqlite_master")}
        return None if "models" in tables else "the models table is gone"
    raise KeyError(check)


def _cli_verdict(proc, params, work: Path, before: set):
    rc, err, out = proc.returncode, proc.stderr, proc.stdout
    if rc < 0:
        return "crash", f"killed by {signal.Signals(-rc).name}"
    tail = _short(err.strip().splitlines()[-1] if err.strip() else "", 140)
    if "Traceback" in err:
        return "leaked", f"exit {rc} with a traceback: {tail}"
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
    expect = params["expect"]
    if expect == "ok":
        if rc != 0:
            return "refused", f"exit {rc}: {tail}"
        problem = _cli_output_problem(params.get("check"), out, work)
        if problem:
            return "wrong", problem
        return "valid", f"exit 0: {_short(out.strip().splitlines()[0] if out.strip() else '', 80)}"
    if rc == 0:
        return "wrong", f"exit 0 for a run that should fail (stderr: {tail!r})"
    want = 2 if expect == "usage" else 1
    if rc != want:
        return "leaked", f"exit {rc}, not {want}: {tail}"
    if len(lines) != 1:
        return "leaked", f"exit {rc} with {len(lines)} message lines on stderr: {tail}"
    if params["names"] and not any(n.lower() in lines[0].lower() for n in params["names"]):
        return "leaked", f"exit {rc}, message names none of {params['names']}: {tail}"
    left = sorted(
        str(p.relative_to(work))
        for p in set(work.rglob("*")) - before
        if not p.name.endswith(("-wal", "-shm"))
    )
    if expect == "usage" and left:
        return "wrong", f"exit {rc} ({tail}) but left {left[:4]} behind"
    return "error", f"exit {rc}: {tail}"


def _cli_environ():
    return dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")


def run_retrieval_cli(ng, judge, params, work: Path):
    (work / "plain").write_bytes(b"a regular file\n")
    _setup24(ng, work)
    before = set(work.rglob("*"))
    cmd = _retrieval_command(params["form"], params["args"])
    try:
        proc = subprocess.run(
            cmd, cwd=work, env={**_cli_environ(), **params.get("env", {})}, capture_output=True,
            text=True,
            timeout=params["timeout"],
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        return "hang", f"no exit within {params['timeout']:.0f} s"
    return _cli_verdict(proc, params, work, before)


def _index_content(path: Path):
    """Every model (file, hash, counts, label) and descriptor of an index, for comparing runs."""
    import retrieval

    with retrieval.Index(path) as index:
        models = sorted(
            (m.path, m.sha256, m.n_vertices, m.n_faces, m.label) for m in index.models()
        )
        by_id = {m.id: m.path for m in index.models()}
        descriptors = {}
        for kind in ("shape_dna", "hks"):
            ids, values = index.descriptors(kind)
            descriptors[kind] = sorted(
                (by_id[int(i)], json.dumps(d.to_dict(), sort_keys=True))
                for i, d in zip(ids, values, strict=True)
            )
        failures = len(index.failures())
    return models, descriptors, failures


def run_retrieval_sigint(ng, judge, params, work: Path):
    """``index`` interrupted by SIGINT after `delay` seconds: exit 130 and one line (or 0 if it
    ended first), then resumed to the same content as the base index's uninterrupted run."""
    _setup24(ng, work)
    args = ["index", "coll/labels.csv", "s.sqlite", *SIGINT_ARGS]
    cmd = _retrieval_command("module", args)
    # SIGINT's default action, whatever this process inherited (a shell's background job has
    # it ignored, and Python keeps an ignored SIGINT ignored).
    proc = subprocess.Popen(
        cmd, cwd=work, env=_cli_environ(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    if params.get("start", "the start") != "the start":
        deadline = time.monotonic() + 60
        while not (work / "s.sqlite").exists() and proc.poll() is None:
            if time.monotonic() > deadline:
                break
            time.sleep(0.01)
    time.sleep(params["delay"])
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
        return "hang", "no exit within 120 s of SIGINT"
    rc = proc.returncode
    tail = _short(err.strip().splitlines()[-1] if err.strip() else "", 140)
    if "Traceback" in err:
        how = f"died by {signal.Signals(-rc).name}" if rc < 0 else f"exit {rc}"
        return "leaked", f"{how} with a traceback after SIGINT: {tail}"
    if rc < 0 and rc != -signal.SIGINT:
        return "crash", f"killed by {signal.Signals(-rc).name}: {tail}"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if rc == -signal.SIGINT and lines:
        return "leaked", f"died by SIGINT after {len(lines)} lines on stderr: {tail}"
    if rc not in (0, 130, -signal.SIGINT):
        return "leaked", f"exit {rc} after SIGINT, not 130: {tail}"
    if rc == 130 and len(lines) != 1:
        return "leaked", f"exit 130 with {len(lines)} lines on stderr: {tail}"
    interrupted = rc == 130
    if (work / "s.sqlite").exists():
        import retrieval

        try:
            _index_content(work / "s.sqlite")
        except retrieval.RetrievalError as exc:
            # Interrupted before the schema or the first descriptor: the next run resumes.
            if "holds none" not in str(exc) and "empty database" not in str(exc):
                return "wrong", f"the interrupted index cannot be read: {exc}"
        except Exception as exc:  # noqa: BLE001 - any failure to read the interrupted index
            return "wrong", f"the interrupted index cannot be read: {type(exc).__name__}: {exc}"
    again = subprocess.run(
        cmd, cwd=work, env=_cli_environ(), capture_output=True, text=True, timeout=150
    )
    if again.returncode != 0:
        return "wrong", f"the resumed run exits {again.returncode}: {_short(again.stderr, 140)}"
    # The reference: the base's uninterrupted run of the same command (the same relative paths).
    if _index_content(work / "s.sqlite") != _index_content(work / "cli.sqlite"):
        return "wrong", "the resumed index differs from an uninterrupted run's"
    how = "exit 130, one line" if interrupted else "finished before the signal"
    if rc < 0:
        # Silent, after the work: Python restores SIGINT's default action as it shuts down.
        how = "died by SIGINT silently while exiting"
    return "valid", f"{how}; resumed: {again.stdout.strip().splitlines()[0]}"


def run_retrieval_twice(ng, judge, params, work: Path):
    """The same query, ``--json -``, in two processes (the second with a fresh .ann folder
    built again): the outputs must be the same bytes."""
    _setup24(ng, work)
    cmd = _retrieval_command("module", ["query", "i.sqlite", *params["extra"], "--json", "-"])
    outputs = []
    for _ in range(2):
        shutil.rmtree(work / "i.sqlite.ann", ignore_errors=True)
        proc = subprocess.run(
            cmd, cwd=work, env=_cli_environ(), capture_output=True, text=True, timeout=100
        )
        if proc.returncode != 0:
            return "refused", f"exit {proc.returncode}: {_short(proc.stderr, 140)}"
        outputs.append(proc.stdout)
    if outputs[0] != outputs[1]:
        return "wrong", "two processes print different results for the same query"
    hits = json.loads(outputs[0])["hits"]
    return "valid", f"the same {len(hits)} hits, to the byte"


# =============================================================================================
# The thirteenth session's API: mutual proximity (retrieval/hubness.py, Searcher and the
# command line with mutual_proximity) and the graphs' same_sign_contacts with JSON version 2.

#: The 5-point line of the hand-worked cases (distances 0..8, exact in every scale tried).
_LINE13 = np.abs(np.subtract.outer([0.0, 1.0, 3.0, 7.0, 8.0], [0.0, 1.0, 3.0, 7.0, 8.0]))


def _mp_brute(d) -> np.ndarray:
    """Schnitzer et al.'s -log SF_i(d_ij) - log SF_j(d_ij) by the definition, in Python floats
    (math.fsum, math.erfc) over the matrix divided by its largest entry (a common factor
    changes no z-score): the reference of the mutual-proximity cases."""
    d = np.asarray(d, dtype=float)
    n = len(d)
    top = float(d.max()) if d.size else 0.0
    rows = [[float(x) / top if top > 0 else 0.0 for x in row] for row in d.tolist()]
    spreads = []
    for i in range(n):
        values = [rows[i][j] for j in range(n) if j != i]
        mean = math.fsum(values) / len(values) if values else 0.0
        var = math.fsum((v - mean) ** 2 for v in values) / len(values) if values else 0.0
        spreads.append((mean, math.sqrt(var), len(set(values)) <= 1))
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            total = 0.0
            for mean, std, equal in (spreads[i], spreads[j]):
                if not equal and std > 0:
                    z = (rows[i][j] - mean) / std
                    total -= math.log(0.5 * math.erfc(z / math.sqrt(2.0)))
            out[i, j] = total
    return out


def _mp_problem(m, caught, n=None) -> str | None:
    """What a mutual-proximity matrix satisfies: float64, square, finite, non-negative,
    symmetric to the bit, a 0 diagonal, no -0.0, and no warning on the way."""
    if caught:
        return f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
    if not isinstance(m, np.ndarray) or m.dtype != np.float64 or m.ndim != 2:
        return f"returned {_describe(m)}"
    if m.shape[0] != m.shape[1] or (n is not None and m.shape != (n, n)):
        return f"shape {m.shape}"
    if not np.isfinite(m).all() or (m < 0).any():
        return "non-finite or negative values"
    if not np.array_equal(m, m.T):
        return "not symmetric to the bit"
    if (np.diag(m) != 0).any():
        return "a non-zero diagonal"
    if np.signbit(m).any():
        return "-0.0 entries (a table prints them as -0)"
    return None


def _fused13(ng, names, kind):
    """The ids and the distance matrix of `kind` (a name or {kind: weight}) over the audit's
    index, by ng.descriptor_distances and the fusion's sum of w d / median."""
    import retrieval

    with retrieval.Index(names["Q"]) as index:
        kinds = [kind] if isinstance(kind, str) else list(kind)
        matrices = {}
        for name in kinds:
            ids, descriptors = index.descriptors(name)
            matrices[name] = ng.descriptor_distances(descriptors)
    if isinstance(kind, str):
        return ids, matrices[kind]
    medians = ng.descriptors.REFERENCE_MEDIANS
    top = max(kind.values())  # only the weights' ratios matter; these stay in range
    total = sum((w / top) * matrices[name] / medians[name] for name, w in kind.items())
    return ids, total


def _checks13(ng, kind: str, names):
    """The checks of the thirteenth session's expressions, by name."""
    import retrieval

    if kind == "mp":
        return lambda m, caught: _mp_problem(m, caught)
    if kind.startswith("mp_as:"):
        # The result equals the brute-force mutual proximity of another matrix (the same one
        # unscaled, or converted), to rounding.
        reference = eval(kind[6:], names)  # noqa: S307 - the audit's own expression

        def check(m, caught):
            problem = _mp_problem(m, caught, len(reference))
            if problem:
                return problem
            want = _mp_brute(reference)
            if not np.allclose(m, want, rtol=1e-9, atol=1e-12):
                worst = float(np.abs(m - want).max())
                return f"differs from the definition by {worst:.3g}: {m[0, 1:4]} vs {want[0, 1:4]}"
            return None

        return check
    if kind.startswith("spread_as:"):
        reference, scale = eval(kind[10:], names)  # noqa: S307

        def check(pair, caught):
            if caught:
                return f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
            means, stds = pair
            d = np.asarray(reference, dtype=float)
            others = d[~np.eye(len(d), dtype=bool)].reshape(len(d), -1)
            if not (
                np.allclose(means, others.mean(axis=1) * scale, rtol=1e-12, atol=0)
                and np.allclose(stds, others.std(axis=1) * scale, rtol=1e-12, atol=0)
            ):
                return f"spreads {stds[:3]} vs {others.std(axis=1)[:3] * scale}"
            return None

        return check
    if kind == "mpd":

        def check(m, caught):
            if caught:
                return f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
            m = np.asarray(m)
            if not np.isfinite(m).all() or (m < 0).any() or np.signbit(m).any():
                return f"not finite, non-negative and +0: {m.ravel()[:4]}"
            return None

        return check
    if kind == "memory":
        # No temporary of the matrix's size: at most the result and blocks beside the input.
        def check(outcome, caught):
            m, peak, nbytes = outcome
            problem = _mp_problem(m, caught)
            if problem:
                return problem
            if peak > nbytes + (100 << 20):
                return (
                    f"a peak of {peak / nbytes:.1f} times the matrix's size: temporaries of its "
                    "size beside the result"
                )
            return None

        return check
    if kind.startswith("mpq_row:"):
        # A query by model id ranks as its row of the brute-force mutual proximity of the
        # collection's matrix (Searcher's documented equivalence).
        kind_expr = kind[8:]

        def check(result, caught):
            problem = _result_problem(result, retrieval)
            if problem:
                return problem
            if caught:
                return f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
            if not result.mutual_proximity or result.to_dict().get("mutual_proximity") is not True:
                return "the result does not say mutual_proximity"
            ids, d = _fused13(ng, names, eval(kind_expr, names))  # noqa: S307
            want = _mp_brute(d)
            row = ids.tolist().index(names["FID"])
            order = sorted(
                (j for j in range(len(ids)) if j != row), key=lambda j: (want[row, j], ids[j])
            )[: len(result.hits)]
            got = result.model_ids.tolist()
            if got != ids[order].tolist():
                if np.allclose(result.distances, want[row, order], rtol=1e-9, atol=1e-12):
                    return None  # ties within rounding may order either way
                return f"ranks {got}, the definition's {ids[order].tolist()}"
            if not np.allclose(result.distances, want[row, order], rtol=1e-9, atol=1e-12):
                return f"distances {result.distances[:3]} vs {want[row, order][:3]}"
            return None

        return check
    if kind in ("mpq", "mpq_zero"):

        def check(result, caught):
            problem = _result_problem(result, retrieval)
            if problem:
                return problem
            if caught:
                return f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
            if np.signbit(result.distances).any():
                return f"-0.0 distances: {result.distances.tolist()}"
            if kind == "mpq_zero" and (result.distances != 0).any():
                return f"identical descriptors at {result.distances.tolist()}, not 0"
            return None

        return check
    if kind.startswith("mpq_same:"):
        reference_expr = kind[9:]

        def check(result, caught):
            problem = _result_problem(result, retrieval)
            if problem:
                return problem
            if caught:
                return f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
            reference = eval(reference_expr, names)  # noqa: S307
            if result.model_ids.tolist() != reference.model_ids.tolist():
                return f"ranks {result.model_ids.tolist()}, {reference.model_ids.tolist()}"
            if not np.allclose(result.distances, reference.distances, rtol=1e-9, atol=1e-12):
                return f"distances {result.distances[:3]} vs {reference.distances[:3]}"
            return None

        return check
    if kind == "no_warning":
        return lambda value, caught: (
            f"warned: {caught[0].category.__name__}: {_short(caught[0].message, 100)}"
            if caught
            else None
        )
    if kind.startswith("sequence_as:"):
        reference_expr = kind[12:]

        def check(seq, caught):
            problem = _sequence_problem(seq, ng)
            if problem:
                return problem
            reference = eval(reference_expr, names)  # noqa: S307
            if seq.to_json() != reference.to_json():
                return "differs from the version-2 document's sequence"
            for g in seq.graphs:
                contacts = {tuple(p) for p in g.graph["point_contacts"]}
                same = {(d, e) for d, e, _ in g.graph["same_sign_contacts"]}
                if contacts & same or any(g.has_edge(d, e) for d, e in same):
                    return "a pair is an edge, a point contact and a same-sign contact at once"
            return None

        return check
    if kind == "json":

        def check(data, caught):
            text = json.dumps(data, allow_nan=False)
            return "-0.0 in the JSON" if "-0.0" in text else None

        return check
    if kind == "sequence":
        return lambda seq, caught: _sequence_problem(seq, ng)
    if kind == "png":
        return lambda path, caught: _png_problem(path)
    if kind == "descriptor":
        return lambda d, caught: _descriptor_problem(d, ng)
    return None


def _square13(ng):
    """The Dirichlet 6 x 6 unit square's spectrum (k = 9) and its G_7..G_9 (same-sign contacts
    in G_7 and G_8), once a worker."""
    if "square" not in _ENV23:
        mesh = ng.rectangle(1.0, 1.0, 6, 6)
        spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear", boundary="dirichlet"), 9)
        _ENV23["square"] = (spectrum, ng.graph_sequence(spectrum, [7, 8, 9]))
    return _ENV23["square"]


def _version_1(text: str, *, keep=False, reverse=False, garbage=False) -> str:
    """A version-2 document as version 1 wrote it: the same-sign contacts as edges (`reverse`:
    source > target), the attribute dropped unless `keep` (or replaced by "garbage")."""
    document = json.loads(text)
    document["version"] = 1
    for data in document["graphs"]:
        contacts = data["graph"]["same_sign_contacts"]
        if not keep:
            del data["graph"]["same_sign_contacts"]
        if garbage:
            data["graph"]["same_sign_contacts"] = "garbage"
        for d, e, length in contacts:
            ends = (e, d) if reverse else (d, e)
            data["edges"].append({"source": ends[0], "target": ends[1], "length": length})
    return json.dumps(document)


def _names13(ng, names, work: Path):
    import tracemalloc

    import retrieval
    import retrieval.hubness

    def traced(fn, *args):
        """The result of fn(*args) and the peak of the memory allocated meanwhile (tracemalloc
        sees NumPy's buffers), with the size of the input."""
        tracemalloc.start()
        try:
            value = fn(*args)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        return value, peak, np.asarray(args[0]).nbytes

    def ulp_off(d, i=0, j=2):
        d = np.array(d, dtype=float)
        d[i, j] = np.nextafter(d[i, j], np.inf)
        return d

    def masked(d, entries=()):
        mask = np.zeros(np.shape(d), dtype=bool)
        for at in entries:
            mask[at] = True
        return np.ma.masked_array(d, mask=mask)

    def frozen(d):
        d = np.array(d)
        d.flags.writeable = False
        return d

    def setitem(a, at, v):
        a = np.array(a)
        a[at] = v
        return a

    def random_distances(n, dim=8, seed=13):
        points = np.random.default_rng(seed).standard_normal((n, dim))
        return np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(-1))

    names.update(
        retrieval=retrieval,
        MP=retrieval.mutual_proximity,
        SPREAD=retrieval.hubness.spread,
        MPD=retrieval.hubness.mutual_proximity_distances,
        L=_LINE13,
        ulp_off=ulp_off,
        masked=masked,
        frozen=frozen,
        setitem=setitem,
        traced=traced,
        random_distances=random_distances,
        scipy_sparse=__import__("scipy.sparse").sparse.csr_matrix,
        json=json,
        v1=_version_1,
    )
    if "Q" in names:

        def hks_descriptors(count):
            with retrieval.Index(names["Q"]) as index:
                return index.descriptors("hks")[1][:count]

        names["hks_descriptors"] = hks_descriptors
    spectrum, sequence = _square13(ng)
    names.update(DSPEC=spectrum, DSEQ=sequence, DJS=sequence.to_json(), edit=_json_edit)


#: retrieval.mutual_proximity, spread and mutual_proximity_distances on hand-made matrices.
MP_TABLE = [
    ("MP(L)", "valid", [], "mp_as:L"),
    ("MP(L * 1e300)", "valid", [], "mp_as:L"),
    ("MP(L * (1.7e308 / 8))", "valid", [], "mp_as:L"),
    ("MP(L * 1e-300)", "valid", [], "mp_as:L"),
    ("MP(L * 5e-324)", "valid", [], "mp_as:L"),
    ("MP(L * 1e-320)", "valid", [], "mp_as:L"),
    ("MP(L.astype(np.int64))", "valid", [], "mp_as:L"),
    ("MP(L.astype(np.uint8))", "valid", [], "mp_as:L"),
    ("MP(L.astype(np.float16))", "valid", [], "mp_as:L"),
    ("MP(L.astype(np.float32))", "valid", [], "mp_as:L"),
    ("MP(L.astype(np.longdouble))", "valid", [], "mp_as:L"),
    ("MP(L.tolist())", "valid", [], "mp_as:L"),
    ("MP([[int(x) for x in row] for row in L.tolist()])", "valid", [], "mp_as:L"),
    ("MP(frozen(L))", "valid", [], "mp_as:L"),
    ("MP(masked(L))", "valid", [], "mp_as:L"),
    ("MP(L + np.eye(5))", "valid", [], "mp_as:L"),
    ("MP(np.zeros((0, 0)))", "valid", [], "mp"),
    ("MP(np.zeros((1, 1)))", "valid", [], "mp_as:np.zeros((1, 1))"),
    ("MP([[7.0]])", "valid", [], "mp_as:np.zeros((1, 1))"),
    ("MP([[0.0, 2.0], [2.0, 0.0]])", "valid", [], "mp_as:[[0.0, 2.0], [2.0, 0.0]]"),
    ("MP(1.0 - np.eye(6))", "valid", [], "mp_as:1.0 - np.eye(6)"),
    ("MP(0.1 * (1.0 - np.eye(8)))", "valid", [], "mp_as:1.0 - np.eye(8)"),
    ("MP(np.zeros((5, 5)))", "valid", [], "mp_as:np.zeros((5, 5))"),
    (
        "MP(setitem(setitem(L, (0, 1), 0.0), (1, 0), 0.0))",
        "valid",
        [],
        "mp_as:setitem(setitem(L, (0, 1), 0.0), (1, 0), 0.0)",
    ),
    (
        "MP([[0, 1e-300, 2e-300], [1e-300, 0, 1e300], [2e-300, 1e300, 0]])",
        "valid",
        [],
        "mp_as:[[0, 1, 2], [1, 0, 3], [2, 3, 0]]",
    ),
    ("MP(random_distances(40))", "valid", [], "mp_as:random_distances(40)"),
    ("MP(random_distances(40) * 1e250)", "valid", [], "mp_as:random_distances(40)"),
    ("MP(random_distances(40) * 1e-250)", "valid", [], "mp_as:random_distances(40)"),
    # Bad matrices: one RetrievalError naming distances.
    ("MP(L > 0)", "error", ["distances", "boolean"], None),
    ("MP(L + 0j)", "error", ["distances", "complex"], None),
    ("MP(L + 1j)", "error", ["distances", "complex"], None),
    ("MP(L.astype(str))", "error", ["distances", "string"], None),
    ("MP(L.astype(object))", "either", ["distances"], "mp_as:L"),
    ("MP([[0, None], [None, 0]])", "error", ["distances"], None),
    ("MP([[0, 10**400], [10**400, 0]])", "error", ["distances"], None),
    ("MP(np.full((2, 2), np.longdouble('1e400')) * (1 - np.eye(2)))", "error", ["distances"], None),
    ("MP([[0, 1], [1]])", "error", ["distances"], None),
    ("MP([])", "error", ["distances"], None),
    ("MP(None)", "error", ["distances"], None),
    ("MP('nope')", "error", ["distances"], None),
    ("MP({})", "error", ["distances"], None),
    ("MP(3.0)", "error", ["distances"], None),
    ("MP(np.zeros((2, 3)))", "error", ["distances", "square"], None),
    ("MP(np.zeros((2, 2, 2)))", "error", ["distances", "square"], None),
    ("MP(setitem(L, (0, 1), nan))", "error", ["distances", "NaN"], None),
    ("MP(setitem(setitem(L, (0, 1), nan), (1, 0), nan))", "error", ["distances", "NaN"], None),
    ("MP(setitem(setitem(L, (0, 1), inf), (1, 0), inf))", "error", ["distances", "infinite"], None),
    ("MP(setitem(setitem(L, (0, 1), -1), (1, 0), -1))", "error", ["distances", "negative"], None),
    ("MP(setitem(L, (2, 2), nan))", "error", ["distances", "NaN"], None),
    ("MP(ulp_off(L))", "error", ["distances", "symmetric"], None),
    ("MP(setitem(L, (0, 1), 2.0))", "error", ["distances", "symmetric"], None),
    ("MP(masked(L, [(0, 1), (1, 0)]))", "error", ["distances", "masked"], None),
    ("MP(masked(L, [(2, 2)]))", "either", ["distances", "masked"], "mp_as:L"),
    ("MP(scipy_sparse(L))", "error", ["distances", "sparse"], None),
    # spread
    ("SPREAD(L)", "valid", [], "spread_as:(L, 1.0)"),
    ("SPREAD(L * 1e300)", "valid", [], "spread_as:(L, 1e300)"),
    ("SPREAD(L * 1e-300)", "valid", [], "spread_as:(L, 1e-300)"),
    ("SPREAD(np.full((3, 3), 1e308))", "valid", [], "spread_as:(np.ones((3, 3)), 1e308)"),
    ("SPREAD(ulp_off(L))", "valid", [], "spread_as:(ulp_off(L), 1.0)"),
    ("SPREAD(L > 0)", "error", ["distances"], None),
    ("SPREAD(np.zeros((2, 3)))", "error", ["distances"], None),
    # mutual_proximity_distances (the query-time form)
    ("MPD([[1.0, 2.0]], [1.5], [0.5], [1.0, 1.0], [0.5, 0.5])", "valid", [], "mpd"),
    ("MPD(np.array([[1.0, 2.0]]), [1.5], [0.0], [1.0, 1.0], [0.0, 0.0])", "valid", [], "mpd"),
    ("MPD([[1e300]], [0.0], [1e-300], [0.0], [1e-300])", "valid", [], "mpd"),
    ("MPD([[1e-300]], [1e-300], [1e-300], [0.0], [1e-300])", "valid", [], "mpd"),
    ("MPD([[nan]], [0.0], [1.0], [0.0], [1.0])", "error", ["distances"], None),
    ("MPD([[1.0]], [0.0], [-1.0], [0.0], [1.0])", "error", ["stds_x"], None),
    ("MPD([[1.0]], [inf], [1.0], [0.0], [1.0])", "error", ["means_x"], None),
    ("MPD([[1.0, 2.0]], [0.0], [1.0], [0.0], [1.0])", "error", ["means_y"], None),
    ("MPD([1.0], [0.0], [1.0], [0.0], [1.0])", "error", ["distances"], None),
    ("MPD([[1.0]], 0.0, [1.0], [0.0], [1.0])", "error", ["means_x"], None),
    ("MPD([[1.0]], ['a'], [1.0], [0.0], [1.0])", "error", ["means_x"], None),
    # Memory: the result and blocks of rows (100 MB at most), no temporary of the matrix's size
    # (or n**3) beside it.
    ("traced(MP, random_distances(2500, 4))", "valid", [], "memory"),
]

#: Searcher, query and from_descriptors with mutual_proximity, over the issue-24 index.
MPQ_TABLE = [
    ("exact(mutual_proximity=True)", "valid", [], "mpq_row:'shape_dna'"),
    ("exact('hks', k=10, mutual_proximity=True)", "valid", [], "mpq_row:'hks'"),
    ("exact('nodal_counts', k=10, mutual_proximity=True)", "valid", [], "mpq_row:'nodal_counts'"),
    (
        "exact({'shape_dna': 1, 'hks': 2}, k=10, mutual_proximity=True)",
        "valid",
        [],
        "mpq_row:{'shape_dna': 1, 'hks': 2}",
    ),
    (
        "exact({'shape_dna': 1e300, 'hks': 1.0}, k=10, mutual_proximity=True)",
        "valid",
        [],
        "mpq_row:{'shape_dna': 1e300, 'hks': 1.0}",
    ),
    (
        "exact({'shape_dna': 1e200, 'hks': 1e200}, k=10, mutual_proximity=True)",
        "valid",
        [],
        "mpq_row:{'shape_dna': 1, 'hks': 1}",
    ),
    (
        "exact({'shape_dna': 1e-300, 'hks': 1e-300}, k=10, mutual_proximity=True)",
        "valid",
        [],
        "mpq_row:{'shape_dna': 1, 'hks': 1}",
    ),
    (
        "exact({'shape_dna': 1e-300, 'hks': 1.0}, k=10, mutual_proximity=True)",
        "valid",
        [],
        "mpq_row:{'shape_dna': 1e-300, 'hks': 1.0}",
    ),
    (
        "exact({'shape_dna': 1e308, 'hks': 1e308}, mutual_proximity=True)",
        "error",
        ["weights", "overflow"],
        None,
    ),
    (
        "exact({'shape_dna': 1e307, 'hks': 1e-307}, mutual_proximity=True)",
        "either",
        ["weights", "overflow"],
        "mpq",
    ),
    ("exact(mutual_proximity=np.True_)", "valid", [], "mpq_row:'shape_dna'"),
    ("exact(mutual_proximity=1)", "error", ["mutual_proximity"], None),
    ("exact(mutual_proximity='yes')", "error", ["mutual_proximity"], None),
    ("exact(mutual_proximity=None)", "error", ["mutual_proximity"], None),
    ("exact(mutual_proximity=[True])", "error", ["mutual_proximity"], None),
    ("exact(k=10, include_query=True, mutual_proximity=True)", "valid", [], "include_query"),
    ("exact(k=3, approximate=True, mutual_proximity=True)", "valid", [], "mpq"),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True, candidates=1, "
        "mutual_proximity=True).search(FID, k=1)",
        "valid",
        [],
        "mpq",
    ),
    (
        "retrieval.Searcher(Q, 'shape_dna', approximate=True, candidates=2, "
        "mutual_proximity=True).search(FID, k=5, include_query=True)",
        "valid",
        [],
        "mpq",
    ),
    (
        "retrieval.Searcher(Q, 'hks', approximate=True, candidates=6, "
        "mutual_proximity=True).search(FID, k=5)",
        "valid",
        [],
        "mpq_same:exact('hks', k=5, mutual_proximity=True)",
    ),
    (
        "retrieval.query(Q, F, kind='shape_dna', k=6, mutual_proximity=True)",
        "valid",
        [],
        "mpq_same:retrieval.query(Q, SD(), kind='shape_dna', k=6, mutual_proximity=True)",
    ),
    (
        "retrieval.query(Q, DESCRIBED(), kind={'shape_dna': 1, 'hks': 1}, k=6, "
        "mutual_proximity=True)",
        "valid",
        [],
        "mpq_same:retrieval.query(Q, F, kind={'shape_dna': 1, 'hks': 1}, k=6, "
        "mutual_proximity=True)",
    ),
    ("retrieval.query(Q, ICO, kind='shape_dna', mutual_proximity=True)", "valid", [], "mpq"),
    (
        "retrieval.query(Q, W / 'empty.off', kind='hks', mutual_proximity=True)",
        "error",
        ["empty.off"],
        None,
    ),
    (
        "retrieval.query(Q, HK(), kind='shape_dna', mutual_proximity=True)",
        "error",
        ["shape_dna"],
        None,
    ),
    # Collections of 1, 2 and 3 models, identical descriptors, from descriptors.
    ("from_descriptors([SD()], mutual_proximity=True).search(0, k=3)", "valid", [], "mpq"),
    (
        "from_descriptors([SD()], mutual_proximity=True).search(0, k=3, include_query=True)",
        "valid",
        [],
        "mpq_zero",
    ),
    ("from_descriptors([SD()], mutual_proximity=True).search(SD(), k=3)", "valid", [], "mpq_zero"),
    (
        "from_descriptors([SD(), SD()], mutual_proximity=True).search(0, k=3)",
        "valid",
        [],
        "mpq_zero",
    ),
    ("from_descriptors([SD()] * 3, mutual_proximity=True).search(0, k=3)", "valid", [], "mpq_zero"),
    (
        "from_descriptors([SD()] * 3, mutual_proximity=True).search(SD(), k=3)",
        "valid",
        [],
        "mpq_zero",
    ),
    (
        "from_descriptors([HK()] * 3, mutual_proximity=True).search(1, k=3)",
        "valid",
        [],
        "mpq_zero",
    ),
    (
        "from_descriptors([SD()] * 3, mutual_proximity=True, approximate=True, candidates=1)"
        ".search(0, k=2)",
        "valid",
        [],
        "mpq_zero",
    ),
    ("from_descriptors([], mutual_proximity=True)", "error", ["descriptors"], None),
    ("from_descriptors([SD()], mutual_proximity='no')", "error", ["mutual_proximity"], None),
    (
        "from_descriptors(hks_descriptors(2), mutual_proximity=True).search(HK(), k=2)",
        "valid",
        [],
        "mpq",
    ),
    (
        "from_descriptors(hks_descriptors(3), mutual_proximity=True).search(0, k=2)",
        "valid",
        [],
        "mpq",
    ),
    # The JSON of the result.
    ("exact(mutual_proximity=True).to_dict()", "valid", [], "json"),
    (
        "exact(mutual_proximity=True).write_json(W / 'r.json')",
        "valid",
        [],
        "no_warning",
    ),
]

#: The same-sign contacts of G_7 and G_8 of the Dirichlet 6 x 6 square, and their JSON.
GRAPHS13_TABLE = [
    ("DSEQ", "valid", [], "sequence_as:DSEQ"),
    ("ng.GraphSequence.from_json(DJS)", "valid", [], "sequence_as:DSEQ"),
    ("ng.GraphSequence.from_json(v1(DJS))", "valid", [], "sequence_as:DSEQ"),
    ("ng.GraphSequence.from_json(v1(DJS, reverse=True))", "valid", [], "sequence_as:DSEQ"),
    ("ng.GraphSequence.from_json(v1(DJS, keep=True))", "error", ["same_sign_contacts"], None),
    ("ng.GraphSequence.from_json(v1(DJS, garbage=True))", "error", ["same_sign_contacts"], None),
    (
        "ng.GraphSequence.from_json(edit(v1(DJS), 'graphs/0/graph/point_contacts', "
        "[[0, 3], [0, 5], [1, 5]]))",
        "error",
        ["point_contacts"],
        None,
    ),
    (
        "ng.GraphSequence.from_json(edit(v1(DJS), 'graphs/0/edges/0/length', 0))",
        "error",
        ["length"],
        None,
    ),
    ("ng.GraphSequence.from_json(edit(DJS, 'version', 3))", "error", ["version"], None),
    ("ng.GraphSequence.from_json(edit(DJS, 'version', 1.0))", "error", ["version"], None),
    ("ng.GraphSequence.from_json(edit(DJS, 'version', True))", "error", ["version"], None),
    ("ng.GraphSequence.from_json(edit(DJS, 'version', '2'))", "error", ["version"], None),
]
_SS13 = "graphs/0/graph/same_sign_contacts"
GRAPHS13_TABLE += [
    (f"ng.GraphSequence.from_json(edit(DJS, {path!r}, {value!r}))", "error", names, None)
    for path, value, names in [
        (_SS13, "<delete>", ["same_sign_contacts"]),
        (_SS13, "x", ["same_sign_contacts"]),
        (_SS13, {}, ["same_sign_contacts"]),
        (_SS13, None, ["same_sign_contacts"]),
        (_SS13, [[0, 5]], ["same_sign_contacts[0]"]),
        (_SS13, [[0, 5, 0.2357, 1]], ["same_sign_contacts[0]"]),
        (_SS13, ["0,5,0.2"], ["same_sign_contacts[0]"]),
        (_SS13, [[0, 5, 0], [1, 3, 0.2357]], ["same_sign_contacts[0][2]"]),
        (_SS13, [[0, 5, -0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0][2]"]),
        (_SS13, [[0, 5, True], [1, 3, 0.2357]], ["same_sign_contacts[0][2]"]),
        (_SS13, [[0, 5, "0.2357"], [1, 3, 0.2357]], ["same_sign_contacts[0][2]"]),
        (_SS13, [[0, 5, None], [1, 3, 0.2357]], ["same_sign_contacts[0][2]"]),
        (_SS13, [[0, 5, 10**400], [1, 3, 0.2357]], ["same_sign_contacts[0][2]"]),
        (_SS13, [[0, 5, 1e308], [1, 3, 0.2357]], ["nodal_length"]),
        (_SS13, [[0, 5, 7.0], [1, 3, 0.2357]], ["nodal_length"]),
        (_SS13, [[1, 3, 0.2357], [0, 5, 0.2357]], ["same_sign_contacts[1]"]),
        (_SS13, [[0, 5, 0.2357], [0, 5, 0.2357]], ["same_sign_contacts[1]"]),
        (_SS13, [[5, 0, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [[0, 0, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [[0, 6, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [[-1, 5, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [[0.0, 5, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [[False, 5, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [["0", 5, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts[0]"]),
        (_SS13, [[0, 1, 0.2357], [0, 5, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts"]),
        (_SS13, [[0, 4, 0.2357], [0, 5, 0.2357], [1, 3, 0.2357]], ["same_sign_contacts"]),
        ("graphs/0/graph/point_contacts", [[0, 3], [0, 5], [1, 5]], ["point_contacts"]),
        ("graphs/0/graph/point_contacts", [[0, 1], [0, 3], [1, 5]], ["point_contacts"]),
        ("graphs/0/edges/0/length", 1e308, ["nodal_length"]),
        ("graphs/0/edges/0/length", float("nan"), ["length"]),
    ]
]
GRAPHS13_TABLE += [
    ("ng.GraphSequence.from_json(edit(DJS, " + repr(_SS13) + ", []))", "either", [], "sequence"),
    # The picture and the descriptors of graphs with same-sign contacts.
    ("ng.render_graph_sequence(DSPEC, W / 'g.png', indices=[7, 8])", "valid", [], "png"),
    (
        "ng.render_graph_sequence(DSPEC, W / 'g.png', sequence=ng.GraphSequence.from_json("
        "v1(DJS)))",
        "valid",
        [],
        "png",
    ),
    ("ng.describe(DSPEC, 'nodal_graph', k=9, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(DSPEC, 'nodal_counts', k=9, bands=3)", "valid", [], "descriptor"),
    ("ng.describe(DSPEC, 'critical_counts', k=9, bands=3)", "valid", [], "descriptor"),
    ("ng.graph_sequence(DSPEC)", "valid", [], "sequence_as:ng.graph_sequence(DSPEC)"),
    ("DSEQ.union()", "valid", [], "no_warning"),
]


def _cases13(category, table, setup, rng, count):
    cases = _table_cases(category, table, rng, min(count, len(table)) if count else len(table))
    for case in cases:
        case[3].update(audit13=True, setup=setup, env24=setup == "query")
    timeout = 90.0 if setup == "query" else 45.0
    return [(g, s, h, p, timeout) for g, s, h, p, _ in cases]


def gen_mp(rng, count):
    return _cases13("mutual proximity", MP_TABLE, None, rng, count)


def gen_mp_queries(rng, count):
    cases = _cases13("mutual proximity queries", MPQ_TABLE, "query", rng, count)
    environ = {"PYTHONWARNINGS": "error"}
    for args, expect, names, check in [
        (
            ["query", "i.sqlite", "--id", "1", "--kind", "shape_dna", "--mutual-proximity"],
            "ok",
            [],
            "table",
        ),
        (
            ["query", "i.sqlite", "--id", "1", "--kind", "hks", "--mutual-proximity",
             "--json", "-"],
            "ok",
            [],
            "mp_json",
        ),
        (
            ["query", "i.sqlite", "--id", "2", "--fuse", "shape_dna=1e300", "hks=1",
             "--mutual-proximity"],
            "ok",
            [],
            "table",
        ),
        (
            ["query", "i.sqlite", "--id", "2", "--fuse", "shape_dna=1e308", "hks=1e308",
             "--mutual-proximity"],
            "usage",
            ["weights", "overflow"],
            None,
        ),
        (
            ["query", "i.sqlite", "coll/meshes/blob_000.off", "--kind", "hks",
             "--mutual-proximity", "--approximate", "-k", "2"],
            "ok",
            [],
            "table",
        ),
        (["query", "i.sqlite", "--id", "1", "--mutual-proximity", "yes"], "usage", ["yes"], None),
        (["evaluate", "i.sqlite", "--mutual-proximity"], "ok", [], "mp_rows"),
        (
            ["evaluate", "i.sqlite", "--kinds", "hks", "--mutual-proximity", "--json", "e.json"],
            "ok",
            [],
            "mp_rows",
        ),
        (["evaluate", "h.sqlite", "--mutual-proximity"], "ok", [], "mp_rows"),
    ]:  # fmt: skip
        params = {
            "args": args,
            "expect": expect,
            "names": names,
            "check": check,
            "form": "module",
            "memory": 6 << 30,
            "env": environ,
        }
        group = f"mutual proximity queries: {' '.join(args)}"
        summary = "PYTHONWARNINGS=error python -m retrieval " + " ".join(args)
        cases.append((group, summary, "retrieval_cli", params, 120.0))
    cases += [
        (
            f"mutual proximity queries: the same query in two processes ({' '.join(extra)})",
            "python -m retrieval query i.sqlite twice: " + " ".join(extra),
            "retrieval_twice",
            {"extra": extra, "memory": 6 << 30},
            120.0,
        )
        for extra in (
            ["--id", "1", "--kind", "shape_dna", "--mutual-proximity"],
            ["--id", "2", "--kind", "hks", "--mutual-proximity", "--approximate"],
            ["--id", "3", "--fuse", "shape_dna=1", "hks=1", "nodal_counts=1",
             "--mutual-proximity"],
            ["coll/meshes/ellipsoid_001.off", "--kind", "nodal_counts", "--mutual-proximity"],
        )
    ]  # fmt: skip
    return cases


def gen_graphs13(rng, count):
    return _cases13("graphs v2", GRAPHS13_TABLE, None, rng, count)


# =============================================================================================
# Dispatch, the worker loop and the pool.

HANDLERS = {
    "file": run_file,
    "real_file": run_real_file,
    "special_file": run_special_file,
    "mesh_array": run_mesh_array,
    "expr_case": run_expr_case,
    "env_expr": run_env_expr,
    "nodal_values": run_nodal_values,
    "metric": run_metric,
    "readonly": run_readonly,
    "cli": run_cli,
    "retrieval_random": run_retrieval_random,
    "critical_random": run_critical_random,
    "graph_random": run_graph_random,
    "retrieval_cli": run_retrieval_cli,
    "retrieval_sigint": run_retrieval_sigint,
    "retrieval_twice": run_retrieval_twice,
}

GENERATORS = {
    "mesh arrays": gen_mesh_arrays,
    "shapes and sizes": gen_shapes,
    "laplacian": gen_laplacian,
    "eigensolve": gen_eigensolve,
    "nodal": gen_nodal,
    "metrics": gen_metrics,
    "render": gen_render,
    "studies": gen_studies,
    "read-only": gen_readonly,
    "command lines": gen_cli,
    "real files": gen_real_files,
    "files": gen_files,
    "graphs": gen_graphs,
    "critical": gen_critical,
    "descriptors": gen_descriptors,
    "retrieval": gen_retrieval,
    "retrieval tools": gen_retrieval_tools,
    "read-only (issue 23)": gen_readonly23,
    "retrieval query": gen_query,
    "ann files": gen_ann_files,
    "retrieval cli": gen_retrieval_cli,
    "retrieval cluster": gen_cluster,
    "mutual proximity": gen_mp,
    "mutual proximity queries": gen_mp_queries,
    "graphs v2": gen_graphs13,
}


def build_cases(n: int, seed: int, only=None):
    """Every case, deterministically from `n` and `seed`; files take what the rest leave."""
    cases = []
    for category, generator in GENERATORS.items():
        if only and category not in only:
            continue
        rng = np.random.default_rng([seed, zlib.crc32(category.encode())])
        if category == "files":
            count = max(n - len(cases), 0) if not only else round(n * SHARES[category])
        else:
            count = max(1, round(n * SHARES[category]))
        for group, summary, handler, params, timeout in generator(rng, count):
            params = dict(params)
            params.setdefault("timeout", timeout)
            owner = params.get("owner") or OWNERS[category]
            cases.append(
                {
                    "id": len(cases),
                    "category": category,
                    "module": owner,
                    "group": group,
                    "summary": summary,
                    "handler": handler,
                    "params": params,
                    "timeout": timeout + 15.0,
                    "memory": params.get("memory", DEFAULT_MEMORY),
                }
            )
    return cases


def run_case(ng, judge, case, work: Path):
    return HANDLERS[case["handler"]](ng, judge, case["params"], work)


def worker_main(spec_path: str, root: str) -> None:
    import nodalgraph as ng

    cases = json.loads(Path(spec_path).read_text())
    channel = os.fdopen(os.dup(1), "w", buffering=1)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - the library's prints go nowhere
    judge = Judge(ng)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    for line in sys.stdin:
        idx = int(line)
        case = cases[idx]
        work = Path(tempfile.mkdtemp(prefix=f"case{idx}-", dir=root))
        start = time.perf_counter()
        limit = case["memory"] if hard == resource.RLIM_INFINITY else min(case["memory"], hard)
        try:
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
            result, detail = run_case(ng, judge, case, work)
        except Exception as exc:  # noqa: BLE001 - the audit's own failure, reported as such
            result = "audit"
            detail = f"the audit failed: {type(exc).__name__}: {_short(exc)} | " + _short(
                traceback.format_exc().splitlines()[-3], 120
            )
        finally:
            resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
            shutil.rmtree(work, ignore_errors=True)
        record = {"id": idx, "result": result, "detail": detail}
        record["seconds"] = round(time.perf_counter() - start, 3)
        channel.write(json.dumps(record) + "\n")


class Pool:
    """Worker processes that each run one case at a time; a death or a timeout names its case."""

    def __init__(self, spec_path: Path, root: Path, size: int, log):
        self.spec_path, self.root, self.size, self.log = spec_path, root, size, log
        self.selector = selectors.DefaultSelector()

    def _start(self):
        proc = subprocess.Popen(
            [
                sys.executable,
                os.path.abspath(__file__),
                "--worker",
                str(self.spec_path),
                str(self.root),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.log,
            text=True,
            start_new_session=True,
        )
        self.selector.register(proc.stdout, selectors.EVENT_READ, proc)
        return proc

    def _stop(self, proc):
        self.selector.unregister(proc.stdout)
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()

    def run(self, cases, progress=None):
        results = {}
        pending = [c["id"] for c in cases]
        pending.reverse()
        by_id = {c["id"]: c for c in cases}
        idle = [self._start() for _ in range(self.size)]
        busy: dict = {}
        while pending or busy:
            while idle and pending:
                proc = idle.pop()
                idx = pending.pop()
                proc.stdin.write(f"{idx}\n")
                proc.stdin.flush()
                busy[proc] = (idx, time.monotonic() + by_id[idx]["timeout"], time.monotonic())
            wait = max(0.0, min(d for _, d, _ in busy.values()) - time.monotonic())
            for key, _ in self.selector.select(timeout=min(wait, 5.0)):
                proc = key.data
                idx, _, started = busy.pop(proc)
                line = proc.stdout.readline()
                if line:
                    results[idx] = json.loads(line)
                    idle.append(proc)
                    continue
                code = proc.wait()
                self.selector.unregister(proc.stdout)
                how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit status {code}"
                results[idx] = {
                    "id": idx,
                    "result": "crash",
                    "detail": f"worker died: {how}",
                    "seconds": round(time.monotonic() - started, 3),
                }
                idle.append(self._start())
            now = time.monotonic()
            for proc, (idx, deadline, started) in list(busy.items()):
                if now > deadline:
                    del busy[proc]
                    self._stop(proc)
                    limit = by_id[idx]["timeout"]
                    results[idx] = {
                        "id": idx,
                        "result": "hang",
                        "seconds": round(now - started, 3),
                        "detail": f"no result within {limit:.0f} s",
                    }
                    idle.append(self._start())
            if progress:
                progress(len(results), len(cases))
        for proc in idle:
            proc.stdin.close()
            self._stop(proc)
        return results


# =============================================================================================
# The report.

SEVERITY = ["crash", "hang", "wrong", "leaked", "refused", "audit"]
LABEL = {
    "crash": "crash",
    "hang": "hang",
    "wrong": "silently wrong",
    "leaked": "leaked",
    "refused": "refused valid",
    "audit": "audit bug",
}


def table_rows(records):
    rows = []
    # "files" is generated after the other issue-22 categories (it takes what they leave) but
    # reported first, as it always was; the issue-23 categories follow the issue-22 ones.
    for category in ["files"] + [c for c in GENERATORS if c != "files"]:
        own = [r for r in records if r["category"] == category]
        if not own:
            continue
        counts = {k: sum(r["result"] == k for r in own) for k in (*RESULTS, "audit")}
        rows.append((category, len(own), counts))
    return rows


def markdown(records, meta) -> str:
    out = [
        f"# nodalgraph hostile-input audit: {meta['when']}",
        "",
        f"main at `{meta['commit']}`; {len(records)} cases, seed {meta['seed']}, "
        f"{meta['wall']:.0f} s wall, {meta['cpu']:.0f} s CPU.",
        "",
        f"Command: `{meta['command']}`. One case again, with its traceback: "
        f"`python benchmarks/audit_inputs.py --n {meta['n']} --seed {meta['seed']}{meta['only']} "
        "--case ID`. "
        "Every case, its input and message: the JSON beside this file.",
        "",
        "| category | inputs tried | clear error | valid result | refused valid | crash | hang "
        "| leaked exception | silently wrong |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    total = {k: 0 for k in (*RESULTS, "audit")}
    n_total = 0
    for category, n, counts in table_rows(records):
        n_total += n
        for k in total:
            total[k] += counts[k]
        out.append(_row(category, n, counts))
    out.append(_row("**all**", n_total, total))
    if meta.get("previous"):
        out += ["", meta["previous"]]
    if total["audit"]:
        out += ["", f"({total['audit']} cases failed inside the audit itself; listed last.)"]
    out += ["", "## Findings by module", ""]
    findings = [r for r in records if r["result"] in SEVERITY]
    if not findings:
        out.append("None: every case gave a clear error or a valid result.")
    modules = sorted({r["module"] for r in findings if r["result"] != "audit"})
    for module in modules:
        own = [r for r in findings if r["module"] == module and r["result"] != "audit"]
        out += [f"### {module} ({len(own)} cases)", ""]
        out += _finding_lines(own)
        out.append("")
    audit = [r for r in findings if r["result"] == "audit"]
    if audit:
        out += ["### the audit itself", ""] + _finding_lines(audit) + [""]
    return "\n".join(out) + "\n"


def _row(category, n, counts):
    cells = [
        counts["error"],
        counts["valid"],
        counts["refused"],
        counts["crash"],
        counts["hang"],
        counts["leaked"],
        counts["wrong"],
    ]
    return f"| {category} | {n} | " + " | ".join(str(c) for c in cells) + " |"


def _family(group: str) -> str:
    """Cases that differ only in the solver, the mesh or the source of the values: one line."""
    group = re.sub(r", solver='\w+'", "", group)
    group = re.sub(r"\b([MO])\d\b", r"\1", group)
    return re.sub(r"\((spec|spec_p2|spec_dirichlet|mesh|op|grid), ", "(", group)


def _finding_lines(records):
    groups: dict = {}
    for r in records:
        family = _family(r["group"]).removeprefix(r["category"] + ": ")
        key = (SEVERITY.index(r["result"]), r["category"], family)
        groups.setdefault(key, []).append(r)
    lines = []
    for (sev, category, family), members in sorted(groups.items()):
        ids = ", ".join(f"#{m['id']}" for m in members[:4]) + (" ..." if len(members) > 4 else "")
        count = f"{len(members)} cases " if len(members) > 1 else ""
        text = (
            f"- **{LABEL[SEVERITY[sev]]}** · {category} · `{_short(family, 110)}` — {count}({ids})"
        )
        details = list(dict.fromkeys(m["detail"] for m in members))
        first = members[0]
        collapsed = _family(first["summary"]) != first["summary"]
        if (collapsed or first["summary"] not in first["group"]) and len(first["summary"]) < 200:
            text += f" e.g. `{first['summary']}`"
        text += f": {details[0]}"
        if len(details) > 1:
            text += f" | also: {_short(details[1], 160)}"
        lines.append(text)
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=2000, help="about how many cases (2000)")
    parser.add_argument("--seed", type=int, default=22, help="seed of the generated inputs (22)")
    parser.add_argument("--out", type=Path, default=Path("audit.md"), help="Markdown report")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (2)")
    parser.add_argument("--only", nargs="*", help="categories to run (default: all)")
    parser.add_argument("--case", type=int, help="run one case here, with its traceback")
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker_main(*args.worker)
        return 0
    if args.only:
        unknown = set(args.only) - set(GENERATORS)
        if unknown:
            parser.error(
                f"--only: unknown categories {sorted(unknown)}; choose from {list(GENERATORS)}"
            )
    if args.n < 1 or args.workers < 1:
        parser.error("--n and --workers must be positive")
    _find_shared_data()
    cases = build_cases(args.n, args.seed, args.only)
    if args.case is not None:
        return _run_one(cases, args.case)
    start, cpu_start = time.monotonic(), _children_cpu()
    root = Path(tempfile.mkdtemp(prefix="nodalgraph-audit-"))
    try:
        spec_path = root / "cases.json"
        spec_path.write_text(json.dumps(cases))
        log_path = args.out.with_suffix(".log")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with open(log_path, "w") as log:
            pool = Pool(spec_path, root, args.workers, log)
            results = pool.run(cases, progress=_progress)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    sys.stderr.write("\n")
    records = []
    for case in cases:
        r = results[case["id"]]
        records.append(
            {k: case[k] for k in ("id", "category", "module", "group", "summary")}
            | {
                "result": r["result"],
                "detail": r["detail"],
                "seconds": r["seconds"],
                "input": case["params"],
            }
        )
    meta = {
        "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "commit": _commit(),
        "seed": args.seed,
        "n": args.n,
        "only": " --only " + " ".join(repr(c) for c in args.only) if args.only else "",
        "wall": time.monotonic() - start,
        "cpu": _children_cpu() - cpu_start,
        "command": "python benchmarks/audit_inputs.py " + " ".join(argv or sys.argv[1:]),
    }
    json_path = args.out.with_suffix(".json")
    meta["previous"] = _previous(json_path)
    report = markdown(records, meta)
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(report)
    tmp.replace(args.out)
    json_path.write_text(json.dumps({"meta": meta, "cases": records}, indent=1, default=str))
    print(report.split("## Findings")[0])
    print(f"wrote {args.out} and {json_path}")
    return 0


def _run_one(cases, idx) -> int:
    import nodalgraph as ng

    if not 0 <= idx < len(cases):
        raise SystemExit(f"--case: {idx} is not one of 0..{len(cases) - 1}")
    case = cases[idx]
    print(
        json.dumps({k: case[k] for k in ("id", "category", "module", "group", "summary")}, indent=1)
    )
    print("input:", json.dumps(case["params"]))

    class Loud(Judge):
        def error_outcome(self, exc, *rest, **kw):
            traceback.print_exception(exc)
            return super().error_outcome(exc, *rest, **kw)

    work = Path(tempfile.mkdtemp(prefix=f"case{idx}-"))
    try:
        result, detail = run_case(ng, Loud(ng), case, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{COLUMNS.get(result, result)}: {detail}")
    return 0


def _find_shared_data() -> None:
    """Point the studies at the shared data (``$NODALGRAPH_SHARED/data``) from a worktree too.

    The cases run in temporary folders, where the library's own search beside the working
    directory finds nothing; the environment variable is how the library is told.
    """
    if "NODALGRAPH_SHARED" in os.environ:
        return
    repo = Path(__file__).resolve().parents[1]
    for parent in repo.parents:
        if (parent / "shared" / "data").is_dir():
            os.environ["NODALGRAPH_SHARED"] = str(parent / "shared")
            return


def _previous(json_path: Path) -> str:
    """One line on the previous report at `json_path`, for the trend; empty if there is none."""
    try:
        previous = json.loads(json_path.read_text())
        counts = {k: sum(r["result"] == k for r in previous["cases"]) for k in SEVERITY}
        meta = previous["meta"]
    except (OSError, ValueError, KeyError, TypeError):
        return ""
    shown = ", ".join(f"{counts[k]} {LABEL[k]}" for k in SEVERITY if k != "audit")
    return (
        f"The previous run ({meta.get('when')}, {len(previous['cases'])} cases, main at "
        f"`{_short(meta.get('commit', ''), 60)}`): {shown}."
    )


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "-C", str(Path(__file__).resolve().parent), "log", "-1", "--format=%h %s"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        return _short(out.stdout.strip(), 90)
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _progress(done, total):
    if done % 50 == 0 or done == total:
        sys.stderr.write(f"\r{done}/{total} cases")
        sys.stderr.flush()


if __name__ == "__main__":
    raise SystemExit(main())
