"""retrieval.evaluate / plots / report: tables, files, pictures and the HTML report."""

from __future__ import annotations

import base64
import csv
import io
import json
import os
import shutil
import subprocess
import urllib.parse
from html.parser import HTMLParser

import matplotlib.image
import numpy as np
import pytest
import trimesh

import nodalgraph as ng
import retrieval
from retrieval.evaluate import CSV_COLUMNS, Evaluation, evaluate
from retrieval.metrics import MEASURE_NAMES
from retrieval.plots import plot_distance_matrix, plot_precision_recall
from retrieval.report import render_thumbnail, write_html_report

CLASSES = ["ellipsoid", "capsule", "blob"]
KINDS = {"shape_dna": {"n_eigenvalues": 10}, "hks": {"k": 20}}


@pytest.fixture(scope="module")
def example():
    """Two models of three synthetic classes; their Shape-DNA and HKS distance matrices."""
    collection = ng.synthetic_collection(2, classes=CLASSES, resolution=600)
    distances = {}
    for kind, parameters in KINDS.items():
        descriptors = [ng.describe(mesh, kind, **parameters) for mesh in collection.meshes]
        distances[kind] = ng.descriptor_distances(descriptors)
    labels = np.array(collection.model_classes)
    return collection, distances, labels, evaluate(distances, labels)


# A hand-made collection: models 0, 1 of class "a", 2, 3 of "b", 4 of "c" (a singleton). Query 0
# sees 2 first (wrong), then 1; query 1 sees 0, then 3 (wrong); query 2 sees 4 (wrong), then 3;
# query 3 sees 2, then 0 (wrong). Model 4 is no query: its class has one model.
HAND_LABELS = np.array(["a", "a", "b", "b", "c"])
HAND = np.array(
    [
        [0.0, 2.0, 1.0, 3.0, 4.0],
        [1.0, 0.0, 5.0, 2.0, 6.0],
        [7.0, 8.0, 0.0, 2.0, 1.0],
        [3.0, 9.0, 1.0, 0.0, 8.0],
        [1.0, 1.0, 1.0, 1.0, 0.0],
    ]
)
HAND_TOP2 = {0: [2, 1], 1: [0, 3], 2: [4, 3], 3: [2, 0]}
HAND_WRONG = {0: [True, False], 1: [False, True], 2: [True, False], 3: [False, True]}


def test_measures_are_retrieval_measures_of_each_kind(example):
    _, distances, labels, evaluation = example
    assert evaluation.kinds == tuple(KINDS)
    for kind, matrix in distances.items():
        assert evaluation.measures[kind].to_dict() == (
            retrieval.retrieval_measures(matrix, labels).to_dict()
        )
    some = np.array([4, 0, 3])
    part = evaluate(distances, labels, queries=some)
    np.testing.assert_array_equal(part.queries, some)
    for kind, matrix in distances.items():
        expected = retrieval.retrieval_measures(matrix, labels, queries=some)
        assert part.measures[kind].to_dict() == expected.to_dict()
        np.testing.assert_array_equal(part.measures[kind].queries.indices, some)


def test_evaluation_is_frozen_and_read_only(example):
    _, distances, _, evaluation = example
    with pytest.raises(AttributeError):
        evaluation.kinds = ("x",)
    for matrix in evaluation.distances.values():
        assert not matrix.flags.writeable
    assert not evaluation.labels.flags.writeable
    with pytest.raises(TypeError):
        evaluation.measures["x"] = None
    # The evaluation holds its own copies: changing the caller's matrix changes nothing.
    before = evaluation.distances["hks"].copy()
    distances["hks"][0, 1] += 1.0
    np.testing.assert_array_equal(evaluation.distances["hks"], before)
    distances["hks"][0, 1] -= 1.0


def _table_rows(text: str) -> dict[tuple[str, str], list[str]]:
    """The rows of format_table keyed by (block title, first cells), the numbers as text."""
    rows, block, current_class = {}, None, ""
    for line in text.splitlines():
        if not line or set(line) == {"-"}:
            continue
        if not line.startswith(" "):
            block = line.split(" (")[0]
            continue
        cells = line.split()
        if cells[0] in ("kind", "class"):
            continue
        numbers = cells[-6:]
        names = cells[:-7]
        if block == "Per class":
            if len(names) == 2:
                current_class = names[0]
            rows[(block, current_class, names[-1])] = [cells[-7]] + numbers
        else:
            rows[(block, names[0])] = [cells[-7]] + numbers
    return rows


def test_format_table_holds_every_measure(example):
    _, _, _, evaluation = example
    rows = _table_rows(evaluation.format_table(digits=4))
    assert len(rows) == 2 * len(KINDS) + len(CLASSES) * len(KINDS)
    for kind, m in evaluation.measures.items():
        for block, measures in (("All queries", m.overall), ("Class mean", m.class_average)):
            expected = [str(measures.n_queries)]
            expected += [f"{getattr(measures, name):.4f}" for name in MEASURE_NAMES]
            assert rows[(block, kind)] == expected
        for label, measures in m.per_class.items():
            expected = [str(measures.n_queries)]
            expected += [f"{getattr(measures, name):.4f}" for name in MEASURE_NAMES]
            assert rows[("Per class", label, kind)] == expected


def test_format_table_notes_single_model_classes():
    evaluation = evaluate({"toy": HAND}, HAND_LABELS)
    text = evaluation.format_table()
    assert "1 queries of single-model classes not evaluated: c" in text
    assert evaluation.classes == ("a", "b")


def test_json_round_trip(example, tmp_path):
    _, _, labels, evaluation = example
    path = evaluation.write_json(tmp_path / "deep" / "evaluation.json")
    assert path == tmp_path / "deep" / "evaluation.json"
    values = json.loads(path.read_text(encoding="utf-8"))
    assert values == evaluation.to_dict()
    assert values["kinds"] == list(KINDS)
    assert values["classes"] == sorted(CLASSES)
    for kind, m in evaluation.measures.items():
        stored = values["measures"][kind]
        assert stored["overall"]["first_tier"] == m.overall.first_tier
        assert stored["overall"]["precision_recall"] == m.overall.precision_recall.tolist()
        for label, measures in m.per_class.items():
            assert stored["per_class"][label]["dcg"] == measures.dcg
    # Integer labels come back as integers in "classes", as strings only as JSON keys.
    integer = evaluate({"toy": HAND}, [0, 0, 1, 1, 2])
    values = json.loads(integer.write_json(tmp_path / "int.json").read_text())
    assert values["classes"] == [0, 1]
    assert set(values["measures"]["toy"]["per_class"]) == {"0", "1"}
    assert values["queries"] == [0, 1, 2, 3, 4]
    assert values["evaluated_queries"] == [0, 1, 2, 3]


def test_csv_round_trip(example, tmp_path):
    _, _, _, evaluation = example
    path = evaluation.write_csv(tmp_path / "evaluation.csv")
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        assert tuple(reader.fieldnames) == CSV_COLUMNS
        rows = list(reader)
    assert len(rows) == len(KINDS) * (len(CLASSES) + 2)
    for row, expected in zip(rows, evaluation.csv_rows(), strict=True):
        assert row["kind"] == expected["kind"] and row["scope"] == expected["scope"]
        assert row["class"] == str(expected["class"])
        assert int(row["n_queries"]) == expected["n_queries"]
        for column in CSV_COLUMNS[4:]:
            assert float(row[column]) == expected[column]  # exact: repr round-trips
    by_key = {(r["kind"], r["scope"], r["class"]): r for r in rows}
    for kind, m in evaluation.measures.items():
        assert float(by_key[(kind, "micro", "")]["first_tier"]) == m.overall.first_tier
        assert float(by_key[(kind, "macro", "")]["n_queries"]) == len(CLASSES)
        for label, measures in m.per_class.items():
            row = by_key[(kind, "class", label)]
            assert float(row["mean_average_precision"]) == measures.mean_average_precision
            assert float(row["precision_at_recall_0.5"]) == measures.precision_recall[5]


def test_top_k_ranks_as_the_measures_do(example):
    _, distances, _, evaluation = example
    for kind, matrix in distances.items():
        top = evaluation.top_k(kind, 5)
        for row, query in zip(top, evaluation.evaluated_queries, strict=True):
            others = [j for j in range(len(matrix)) if j != query]
            assert row.tolist() == sorted(others, key=lambda j: (matrix[query, j], j))
        # The nearest neighbour measure is whether the first result shares the query's class.
        labels = evaluation.labels
        nearest = labels[top[:, 0]] == labels[evaluation.evaluated_queries]
        np.testing.assert_array_equal(
            nearest.astype(float), evaluation.measures[kind].queries.nearest_neighbor
        )
    hand = evaluate({"toy": HAND}, HAND_LABELS)
    top = hand.top_k("toy", 2)
    assert {int(q): row.tolist() for q, row in zip(hand.evaluated_queries, top, strict=True)} == (
        HAND_TOP2
    )
    # Equal distances (+inf too) go by model index, the query left out.
    for value in (1.0, np.inf):
        tied = evaluate({"toy": np.full((4, 4), value)}, ["a", "a", "b", "b"])
        expected = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]
        assert tied.top_k("toy", 3).tolist() == expected


def _assert_picture(path, width: int, height: int) -> None:
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (height, width)
    assert image.shape[2] in (3, 4)
    flat = image.reshape(-1, image.shape[2])
    assert (flat != flat[0]).any(axis=1).mean() > 0.05  # not blank: 5 % of the pixels differ


def test_plots_are_images(example, tmp_path):
    _, distances, labels, evaluation = example
    curves = plot_precision_recall(evaluation, tmp_path / "pr.png")
    _assert_picture(curves, 640, 480)
    macro = plot_precision_recall(
        evaluation, tmp_path / "pr_macro.png", kinds=["hks"], average="macro", title="HKS"
    )
    _assert_picture(macro, 640, 480)
    matrix = plot_distance_matrix(distances["shape_dna"], labels, tmp_path / "m.png")
    _assert_picture(matrix, 700, 600)
    # +inf and NaN entries (outside the queries' rows, where the measures accept them) and
    # integer labels are drawn too.
    with_inf = HAND.copy()
    with_inf[0, 4] = np.inf
    with_inf[4, 0] = np.nan
    _assert_picture(plot_distance_matrix(with_inf, [0, 0, 1, 1, 2], tmp_path / "i.png"), 700, 600)


def test_distance_matrix_is_drawn_in_class_order(tmp_path):
    # Models alternate between two classes; within a class every distance is 0, across 1. In
    # class order the picture is two dark blocks on the diagonal: the top-left and bottom-right
    # quarters of the image area have the colour of 0, the other two that of 1.
    labels = np.array(["x", "y"] * 4)
    matrix = (labels[:, None] != labels[None, :]).astype(float)
    image = matplotlib.image.imread(plot_distance_matrix(matrix, labels, tmp_path / "o.png"))
    import matplotlib as mpl

    low, high = (np.array(mpl.colormaps["viridis"](v)[:3]) for v in (0.0, 1.0))
    # The axes' pixel box: the columns and rows where the colour of 0 appears.
    is_low = np.abs(image[..., :3] - low).max(axis=2) < 0.02
    is_high = np.abs(image[..., :3] - high).max(axis=2) < 0.02
    rows, columns = np.nonzero(is_low | is_high)
    # Leave out the colour bar: the matrix is the leftmost block of such pixels.
    left = columns.min()
    top, bottom = rows.min(), rows.max()
    side = bottom - top
    quarter = side // 4
    centres = {
        (0, 0): (top + quarter, left + quarter),
        (0, 1): (top + quarter, left + 3 * quarter),
        (1, 0): (top + 3 * quarter, left + quarter),
        (1, 1): (top + 3 * quarter, left + 3 * quarter),
    }
    for (i, j), (r, c) in centres.items():
        assert (is_low if i == j else is_high)[r, c]


class _Document(HTMLParser):
    """Checks that every element is closed in order and collects images and result figures.

    Each image records the ``data-model`` of its figure (``"model"``) and its picture
    (``"picture"``): its own ``src``, or the ``src`` of the earlier image its ``data-picture``
    names (which must exist by then: without script, each picture shows where it first appears).
    """

    VOID = {"meta", "img", "br", "link", "input", "hr"}

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.images, self.results, self.queries = [], [], [], []
        self.doctype = False
        self.tables: dict[str, list[list[str]]] = {}  # table class -> rows of cell texts
        self.ids, self.links = set(), []
        self.sources: dict[str, str] = {}  # image id -> src
        self.scripts: list[str] = []
        self._table = self._cell = self._figure = self._script = None

    def handle_decl(self, decl):
        self.doctype = decl.lower() == "doctype html"

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        if tag == "img":
            if "id" in attributes:
                self.sources[attributes["id"]] = attributes["src"]
            picture = attributes.get("src") or self.sources[attributes["data-picture"]]
            model = None if self._figure is None else self._figure.get("data-model")
            self.images.append({**attributes, "picture": picture, "model": model})
        if tag == "script":
            self._script = []
        if tag == "figure":
            self._figure = attributes
            classes = attributes.get("class", "").split()
            if "result" in classes:
                self.results.append({**attributes, "classes": classes})
        if tag == "div" and "data-query" in attributes:
            self.queries.append(int(attributes["data-query"]))
        if "id" in attributes:
            assert attributes["id"] not in self.ids, attributes["id"]
            self.ids.add(attributes["id"])
        if tag == "a":
            self.links.append(attributes["href"])
        if tag == "table":
            self._table = self.tables.setdefault(attributes["class"], [])
        if tag == "tr" and self._table is not None:
            self._table.append([])
        if tag in ("td", "th") and self._table is not None:
            self._cell = []
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._script is not None:
            self._script.append(data)

    def handle_endtag(self, tag):
        assert self.stack and self.stack[-1] == tag, (tag, self.stack[-5:])
        self.stack.pop()
        if tag in ("td", "th") and self._cell is not None:
            self._table[-1].append("".join(self._cell).strip())
            self._cell = None
        if tag == "table":
            self._table = None
        if tag == "figure":
            self._figure = None
        if tag == "script":
            self.scripts.append("".join(self._script))
            self._script = None


def _parse(path) -> _Document:
    document = _Document()
    document.feed(path.read_text(encoding="utf-8"))
    document.close()
    assert document.doctype and document.stack == []
    return document


def _png(uri: str) -> np.ndarray:
    prefix = "data:image/png;base64,"
    assert uri.startswith(prefix)
    return matplotlib.image.imread(io.BytesIO(base64.b64decode(uri[len(prefix) :])), format="png")


def test_html_report_embeds_every_picture(example, tmp_path):
    collection, _, _, evaluation = example
    path = write_html_report(
        tmp_path / "report.html",
        evaluation,
        thumbnails=list(collection.meshes),
        names=list(collection.model_ids),
        top_k=3,
    )
    document = _parse(path)
    n_queries, k = len(collection), 3
    plots = [image for image in document.images if "plot" in image.get("class", "")]
    thumbnails = [image for image in document.images if "plot" not in image.get("class", "")]
    assert len(plots) == 1 + len(KINDS)
    assert len(thumbnails) == n_queries * (1 + len(KINDS) * k)
    for image in document.images:
        picture = _png(image["picture"])
        flat = picture.reshape(-1, picture.shape[2])
        assert (flat != flat[0]).any()
    for image in thumbnails:
        assert _png(image["picture"]).shape[:2] == (100, 100)
    assert sorted(document.queries) == list(range(n_queries))
    # Each model's picture is embedded once, wherever the model appears; one per model shown.
    text = path.read_text(encoding="utf-8")
    pictures = {image["model"]: image["picture"] for image in thumbnails}
    assert all(image["picture"] == pictures[image["model"]] for image in thumbnails)
    assert len(set(pictures.values())) == len(pictures) == n_queries
    assert text.count("data:image/png") == n_queries + len(plots)
    assert len(document.scripts) == 1  # the one that gives the repeats their source
    # Every result's mark agrees with the labels, under each kind, in rank order.
    labels = evaluation.labels
    for kind in KINDS:
        top = evaluation.top_k(kind, k)
        for q, row in zip(evaluation.evaluated_queries, top, strict=True):
            shown = [
                r for r in document.results if r["data-kind"] == kind and r["data-query"] == str(q)
            ]
            assert [int(r["data-model"]) for r in shown] == row.tolist()
            assert [r["data-rank"] for r in shown] == ["1", "2", "3"]
            for r, j in zip(shown, row, strict=True):
                wrong = labels[j] != labels[q]
                assert ("wrong" in r["classes"]) == wrong
                assert r["data-wrong"] == ("true" if wrong else "false")
    # The tables hold every measure, as retrieval_measures gives it, to 3 decimals.
    headings = ["NN", "FT", "ST", "E", "DCG", "mAP"]
    for table, pick in (
        ("measures overall", "overall"),
        ("measures class_average", "class_average"),
    ):
        rows = document.tables[table]
        assert rows[0][2:] == headings
        for row, kind in zip(rows[1:], KINDS, strict=True):
            m = getattr(evaluation.measures[kind], pick)
            assert row == [kind, str(m.n_queries)] + [
                f"{getattr(m, name):.3f}" for name in MEASURE_NAMES
            ]
    rows = document.tables["measures per-class"][1:]
    assert len(rows) == len(CLASSES) * len(KINDS)
    for i, row in enumerate(rows):
        label = sorted(CLASSES)[i // len(KINDS)]
        kind = list(KINDS)[i % len(KINDS)]
        m = evaluation.measures[kind].per_class[label]
        assert row[0] == (label if i % len(KINDS) == 0 else "")
        assert row[1:] == [kind, str(m.n_queries)] + [
            f"{getattr(m, name):.3f}" for name in MEASURE_NAMES
        ]
    # Every class is linked from the list of classes, worst first by the first kind's FT.
    assert len(document.links) == len(CLASSES)
    assert all(link[1:] in document.ids for link in document.links)
    assert "http://" not in text and "https://" not in text  # nothing is fetched
    for name in collection.model_ids:
        assert name in text


def test_html_report_marks_the_wrong_classes_of_a_hand_made_example(tmp_path):
    evaluation = evaluate({"toy": HAND}, HAND_LABELS)
    names = ["a0", "a1", "b0", "b1", "c0"]
    path = write_html_report(tmp_path / "hand.htm", evaluation, names=names, top_k=2)
    document = _parse(path)
    assert document.images == [
        image for image in document.images if "plot" in image.get("class", "")
    ]
    assert sorted(document.queries) == [0, 1, 2, 3]
    found = {}
    for r in document.results:
        found.setdefault(int(r["data-query"]), []).append(
            (int(r["data-model"]), "wrong" in r["classes"], r["data-class"])
        )
    assert found == {
        q: [(j, w, str(HAND_LABELS[j])) for j, w in zip(HAND_TOP2[q], HAND_WRONG[q], strict=True)]
        for q in HAND_TOP2
    }
    # The captions say it in words too, not only in colour.
    assert path.read_text(encoding="utf-8").count("✗ ") >= sum(sum(w) for w in HAND_WRONG.values())


def test_html_report_reads_mesh_and_png_files(tmp_path):
    evaluation = evaluate({"toy": HAND}, HAND_LABELS)
    sphere = ng.icosphere(2)
    mesh_file = tmp_path / "sphere.off"
    trimesh.Trimesh(sphere.vertices, sphere.faces, process=False).export(mesh_file)
    picture = render_thumbnail(sphere, tmp_path / "sphere.png", size=0.8)
    _assert_picture(picture, 80, 80)
    entries = [mesh_file, str(picture), sphere, mesh_file, picture]
    path = write_html_report(tmp_path / "files.html", evaluation, thumbnails=entries, top_k=1)
    document = _parse(path)
    thumbnails = [image for image in document.images if "plot" not in image.get("class", "")]
    assert len(thumbnails) == 4 * 2
    sizes = {_png(image["picture"]).shape[:2] for image in thumbnails}
    assert sizes == {(100, 100), (80, 80)}  # rendered here, and the PNG file as it is
    # The PNG file given for models 1 and 4 is embedded once; so is every other picture.
    distinct = {image["picture"] for image in thumbnails} | {
        image["src"] for image in document.images if "plot" in image.get("class", "")
    }
    assert path.read_text(encoding="utf-8").count("data:image/png") == len(distinct)
    assert {image["picture"] for image in thumbnails if image["model"] in ("1", "4")} == {
        "data:image/png;base64," + base64.b64encode(picture.read_bytes()).decode("ascii")
    }


HOSTILE_NAMES = ['<script>alert("a0")</script>', "a1' onload='x", "b0&amp;</body>", "b1", "c0"]


def test_html_report_escapes_names_and_embeds_each_picture_once(tmp_path):
    evaluation = evaluate({"toy": HAND}, HAND_LABELS)
    spheres = [ng.icosphere(1), ng.icosphere(2), ng.icosphere(1), ng.icosphere(3), ng.icosphere(2)]
    path = write_html_report(
        tmp_path / "hostile.html", evaluation, thumbnails=spheres, names=HOSTILE_NAMES, top_k=2
    )
    document = _parse(path)
    assert len(document.scripts) == 1 and "alert" not in document.scripts[0]
    thumbnails = [image for image in document.images if image["model"] is not None]
    assert {image["alt"] for image in thumbnails} == set(HOSTILE_NAMES)
    # Five models shown, three distinct pictures (the same mesh rendered twice is the same PNG).
    assert len({image["picture"] for image in thumbnails}) == 3
    assert path.read_text(encoding="utf-8").count("data:image/png") == 3 + 2


def test_html_report_with_its_pictures_in_a_folder(tmp_path):
    evaluation = evaluate({"toy": HAND}, HAND_LABELS)
    spheres = [ng.icosphere(1), ng.icosphere(2), ng.icosphere(1), ng.icosphere(3), ng.icosphere(2)]
    options = dict(thumbnails=spheres, names=HOSTILE_NAMES, top_k=2)
    inline = _parse(write_html_report(tmp_path / "inline.html", evaluation, **options))
    page = tmp_path / "my report #1.html"
    folder = tmp_path / "my report #1_files"
    folder.mkdir()
    (folder / "notes.txt").write_text("kept")
    for _ in range(2):  # the second run replaces the pictures and keeps the other file
        path = write_html_report(page, evaluation, **options, images="folder")
    assert path == page
    document = _parse(page)
    assert "data:" not in page.read_text(encoding="utf-8") and not document.scripts
    # One file per distinct picture (three of the five spheres, two plots), and the other file.
    files = sorted(p.name for p in folder.iterdir())
    assert "notes.txt" in files and len(files) == 1 + 3 + 2
    assert len(document.images) == len(inline.images)
    for image, same in zip(document.images, inline.images, strict=True):
        assert image["src"].startswith("my%20report%20%231_files/")
        picture = tmp_path / urllib.parse.unquote(image["src"])
        assert picture.parent == folder
        # The same picture as the inline report's, in a file.
        encoded = base64.b64encode(picture.read_bytes()).decode("ascii")
        assert encoded == same["picture"].split(",", 1)[1]
        assert image["alt"] == same["alt"]


def test_html_report_of_a_matrix_with_gaps_outside_the_queries(tmp_path):
    # Model 4 is no query (a single-model class): its row may hold NaN, as the measures allow.
    gaps = HAND.copy()
    gaps[4, :4] = np.nan
    evaluation = evaluate({"toy": gaps}, HAND_LABELS)
    names = np.array(["a0", "a1", "b0", "b1", "c0"])
    path = write_html_report(tmp_path / "gaps.html", evaluation, names=names, top_k=2)
    document = _parse(path)
    assert len(document.images) == 2 and sorted(document.queries) == [0, 1, 2, 3]
    assert all(_png(image["src"]).ndim == 3 for image in document.images)


def _bad(call, match, tmp_path):
    with pytest.raises(retrieval.RetrievalError, match=match):
        call()
    assert not [p for p in tmp_path.rglob("*") if p.is_file() and p.name != "broken.off"]


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda t: evaluate([HAND], HAND_LABELS), "distances_by_kind must be a mapping"),
        (lambda t: evaluate({}, HAND_LABELS), "distances_by_kind is empty"),
        (lambda t: evaluate({3: HAND}, HAND_LABELS), "distances_by_kind keys"),
        (
            lambda t: evaluate({"a": HAND, "b": HAND[:4, :4]}, HAND_LABELS),
            r"\['b'\] has shape \(4, 4\) but distances_by_kind\['a'\] has shape \(5, 5\)",
        ),
        (lambda t: evaluate({"a": HAND[:4, :4]}, HAND_LABELS), "labels has 5"),
        (lambda t: evaluate({"a": HAND[:4]}, HAND_LABELS), r"\['a'\].*square"),
        (lambda t: evaluate({"a": -HAND}, HAND_LABELS), r"distances_by_kind\['a'\].*negative"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS, queries=[9]), "queries"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS).top_k("b", 1), "kind must be one of"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS).top_k("a", 5), "k must be in 1..4"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS).format_table(digits=-1), "digits"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS).select(["b"]), "kinds"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS).write_json(t / "e.txt"), "path"),
        (lambda t: evaluate({"a": HAND}, HAND_LABELS).write_csv(t), "folder"),
        (lambda t: plot_precision_recall(HAND, t / "p.png"), "evaluation must be"),
        (
            lambda t: plot_precision_recall(
                evaluate({"a": HAND}, HAND_LABELS), t / "p.png", kinds="a"
            ),
            "kinds",
        ),
        (
            lambda t: plot_precision_recall(
                evaluate({"a": HAND}, HAND_LABELS), t / "p.png", average="mean"
            ),
            "average",
        ),
        (lambda t: plot_precision_recall(evaluate({"a": HAND}, HAND_LABELS), t / "p"), "path"),
        (lambda t: plot_distance_matrix(HAND[:4], HAND_LABELS, t / "m.png"), "distances"),
        (lambda t: plot_distance_matrix(HAND - 1, HAND_LABELS, t / "m.png"), "negative"),
        (lambda t: plot_distance_matrix(HAND, HAND_LABELS[:4], t / "m.png"), "labels"),
        # Mixed Python labels would merge classes through numpy ('1' and 1, 1 and True).
        (lambda t: plot_distance_matrix(HAND, ["1", 1, "1", 1, 2], t / "m.png"), "all strings"),
        (lambda t: plot_distance_matrix(HAND, [1, True, 1, 2, 2], t / "m.png"), "all strings"),
        (lambda t: plot_distance_matrix(HAND, HAND_LABELS, t / "m.png", title=3), "title"),
        (lambda t: render_thumbnail(HAND, t / "x.png"), "mesh must be"),
        (lambda t: render_thumbnail(ng.icosphere(1), t / "x.png", size=0), "size"),
        (lambda t: write_html_report(t / "r.html", HAND), "evaluation must be"),
    ],
)
def test_bad_inputs(call, match, tmp_path):
    _bad(lambda: call(tmp_path), match, tmp_path)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"thumbnails": [ng.icosphere(1)] * 4}, "thumbnails has 4 entries"),
        ({"thumbnails": "models/"}, "thumbnails must be a list"),
        ({"thumbnails": [ng.icosphere(1)] * 4 + [3]}, r"thumbnails\[4\] must be"),
        ({"thumbnails": [ng.icosphere(1)] * 4 + ["missing.off"]}, r"thumbnails\[4\].*not a file"),
        ({"thumbnails": "broken-mesh"}, r"thumbnails\[1\]"),
        ({"thumbnails": "fake-png"}, r"thumbnails\[0\].*not a PNG"),
        ({"names": ["a"] * 4}, "names must be a list of 5"),
        ({"top_k": 0}, "top_k"),
        ({"top_k": 2.0}, "top_k"),
        ({"kinds": ["nope"]}, "kinds"),
        ({"queries": [4]}, r"queries \[4\] are not evaluated"),
        ({"queries": [0, 0]}, "repeats"),
        ({"title": None}, "title"),
        ({"thumbnail_size": -1}, "thumbnail_size"),
        ({"path": "report.pdf"}, "path"),
        ({"images": "zip"}, "images must be 'inline'"),
        ({"images": "folder", "path": "taken.html"}, "taken_files.*is a file"),
    ],
)
def test_bad_report_inputs(options, match, tmp_path):
    evaluation = evaluate({"toy": HAND}, HAND_LABELS)
    broken = tmp_path / "broken.off"
    broken.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # truncated
    if options.get("thumbnails") == "broken-mesh":
        options = {"thumbnails": [ng.icosphere(1), broken] + [ng.icosphere(1)] * 3}
    if options.get("thumbnails") == "fake-png":
        fake = tmp_path / "fake.png"
        fake.write_bytes(b"not a png")
        options = {"thumbnails": [fake] + [ng.icosphere(1)] * 4}
    if options.get("path") == "taken.html":
        (tmp_path / "taken_files").write_text("a file where the pictures' folder would go")
    path = tmp_path / options.pop("path", "report.html")
    with pytest.raises(retrieval.RetrievalError, match=match):
        write_html_report(path, evaluation, **options)
    assert not path.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no partial file


# The report in a real browser: Debian's chromium, headless. .ci/run installs it and sets
# NODALGRAPH_REQUIRE_BROWSER=1, so that CI fails rather than skips when it is missing.
CHROMIUM = shutil.which("chromium")

_IMAGE_CHECK = """<script>
window.addEventListener("load", () => {
  const images = Array.from(document.images);
  const loaded = images.filter((i) => i.complete && i.naturalWidth > 0 && i.naturalHeight > 0);
  document.body.setAttribute("data-images", loaded.length + "/" + images.length);
  document.body.setAttribute("data-sources", new Set(images.map((i) => i.currentSrc)).size);
});
</script>
</body>"""


def _in_chromium(report, tmp_path) -> tuple[str, np.ndarray]:
    """The DOM of `report` after its load event with `_IMAGE_CHECK` added, and a screenshot."""
    # A copy beside it (relative URLs stay valid) with a script that counts the decoded images.
    probe = report.with_name(f"probe-{report.name}")
    probe.write_text(report.read_text(encoding="utf-8").replace("</body>", _IMAGE_CHECK))
    browser = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",  # root in containers; the page is our own file
        "--disable-gpu",
        "--hide-scrollbars",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--virtual-time-budget=10000",
    ]
    dom = subprocess.run(
        [*browser, "--dump-dom", probe.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    shot = tmp_path / f"shot-{report.stem}.png"
    subprocess.run(
        [*browser, "--window-size=1200,1600", f"--screenshot={shot}", report.as_uri()],
        capture_output=True,
        timeout=120,
        check=True,
    )
    return dom, matplotlib.image.imread(shot)


@pytest.mark.slow
@pytest.mark.parametrize("images", ["inline", "folder"])
def test_html_report_in_headless_chromium(images, example, tmp_path):
    if CHROMIUM is None:
        if os.environ.get("NODALGRAPH_REQUIRE_BROWSER") == "1":
            pytest.fail("chromium is required (NODALGRAPH_REQUIRE_BROWSER=1) but not installed")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    collection, _, _, evaluation = example
    report = write_html_report(
        tmp_path / "report.html",
        evaluation,
        thumbnails=list(collection.meshes),
        names=list(collection.model_ids),
        top_k=2,
        images=images,
    )
    document = _parse(report)
    n_images = len(document.images)
    # Every image decoded, from one source per model shown and per plot.
    n_sources = len(collection) + 1 + len(KINDS)
    assert len({image["picture"] for image in document.images}) == n_sources
    dom, image = _in_chromium(report, tmp_path)
    assert f'data-images="{n_images}/{n_images}"' in dom
    assert f'data-sources="{n_sources}"' in dom
    assert image.shape[:2] == (1600, 1200)
    flat = image[..., :3].reshape(-1, 3)
    assert (flat != flat[0]).any(axis=1).mean() > 0.05  # not a blank page


def test_evaluation_type_is_exported():
    assert retrieval.Evaluation is Evaluation
    assert retrieval.evaluate is evaluate
