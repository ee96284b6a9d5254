"""SHREC 2007 Watertight Models track: 400 closed meshes in 20 classes of 20 consecutive ids.

Run from the repository root::

    python datasets_scripts/shrec07_watertight.py --root DATA
    python datasets_scripts/shrec07_watertight.py --root DATA --from ~/Downloads/watertight.zip

Recognises, in a download or a ``--from`` copy, either a ``labels.csv`` in this layout (the
development copy in ``../shared/data/shrec07_watertight_dev``) or the original numbered files
``<id>.off`` (``.off.gz``), ids 1-400 (also inside the Princeton Segmentation Benchmark's
``data/off``, which holds the 380 non-spring models). The class follows from the id: ids
20(k-1)+1 ... 20k form the k-th class (the contest's ground truth).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Sequence
from pathlib import Path

from _common import (
    Dataset,
    DatasetError,
    Model,
    Source,
    find_files,
    ids_by_range,
    main_for,
    read_labels,
    to_int,
)

CLASSES = (
    "human",
    "cup",
    "glasses",
    "airplane",
    "ant",
    "chair",
    "octopus",
    "table",
    "teddy",
    "hand",
    "plier",
    "fish",
    "bird",
    "spring",
    "armadillo",
    "bust",
    "mechanic",
    "bearing",
    "vase",
    "fourleg",
)
PER_CLASS = 20
MESH_NAME = r"(\d+)\.off(\.gz)?"


def _from_labels(csv_path: Path) -> list[Model]:
    models = []
    for row in read_labels(csv_path):
        mesh = (csv_path.parent / row["file"]).resolve()
        if not mesh.is_file():
            raise DatasetError(f"{csv_path}: model {row['model_id']}: no file {mesh}")
        if not re.fullmatch(r".+\.off(\.gz)?", mesh.name, re.IGNORECASE):
            raise DatasetError(
                f"{csv_path}: model {row['model_id']}: {row['file']} is not an .off or .off.gz file"
            )
        model_id = to_int(row["model_id"], f"{csv_path}: model_id")
        expected = ids_by_range(model_id, CLASSES, PER_CLASS)
        if row["class_name"] != expected:
            raise DatasetError(
                f"{csv_path}: model {model_id} is labelled {row['class_name']!r}, but ids "
                f"{(model_id - 1) // PER_CLASS * PER_CLASS + 1}-"
                f"{((model_id - 1) // PER_CLASS + 1) * PER_CLASS} are {expected!r}"
            )
        suffix = "".join(mesh.suffixes[-2:]) if mesh.name.endswith(".gz") else mesh.suffix
        models.append(Model(str(model_id), expected, mesh, f"{model_id}{suffix}"))
    return models


def collect(roots: Sequence[Path]) -> list[Model]:
    """The models under ``roots``: from a ``labels.csv`` if present, else from ``<id>.off``.

    Parameters
    ----------
    roots : sequence of Path
        Folders of an unpacked download or a ``--from`` copy.

    Returns
    -------
    list of Model
        In ascending id.

    Raises
    ------
    DatasetError
        Ids outside 1-400, or labels contradicting the id ranges.
    """
    for root in roots:
        labels = sorted(Path(root).rglob("labels.csv"))
        if labels:
            return sorted(_from_labels(labels[0]), key=lambda m: int(m.model_id))
    chosen: dict[int, Path] = {}
    for path in find_files(roots, MESH_NAME):
        model_id = int(re.fullmatch(MESH_NAME, path.name, re.IGNORECASE).group(1))
        chosen.setdefault(model_id, path)
    out_of_range = sorted(i for i in chosen if ids_by_range(i, CLASSES, PER_CLASS) is None)
    if out_of_range:
        raise DatasetError(
            f"files numbered {out_of_range[:5]} are outside 1-400: not the SHREC 2007 "
            "Watertight set"
        )
    return [
        Model(str(i), ids_by_range(i, CLASSES, PER_CLASS), path, path.name.lower())
        for i, path in sorted(chosen.items())
    ]


DATASET = Dataset(
    name="shrec07_watertight",
    title="SHREC 2007 Watertight Models track (Giorgi, Biasotti, Paraboschi; IMATI-CNR Genova)",
    homepage="http://watertight.ge.imati.cnr.it/",
    licence=(
        "Academic and research use only; redistribution prohibited (IMATI-CNR, SHREC 2007 "
        "Watertight track). Do not commit the files to any repository."
    ),
    citation=(
        "D. Giorgi, S. Biasotti, L. Paraboschi. SHREC: Shape Retrieval Contest: Watertight "
        "Models Track. In R. C. Veltkamp, F. B. ter Haar (eds.), SHREC 2007 - 3D Shape "
        "Retrieval Contest, Technical Report UU-CS-2007-015, Utrecht University, 2007."
    ),
    sources=(
        Source(
            "MeshsegBenchmark-1.0.zip",
            ("https://segeval.cs.princeton.edu/public/MeshsegBenchmark-1.0.zip",),
        ),
    ),
    collect=collect,
    files_note="meshes kept as they come (.off, or .off.gz when the copy is gzip-compressed)",
    expected_models=400,
    notes=(
        "The contest page (http://watertight.ge.imati.cnr.it/) is the official source, but the "
        "address of its archive could not be confirmed, so the download is the Princeton "
        "Segmentation Benchmark 1.0 zip, whose data/off/ holds the original files of the 380 "
        "non-spring models (ids 1-260, 281-400). For the 20 springs (261-280), pass a copy of "
        "the contest archive with --from.",
    ),
)


def main(argv: Sequence[str] | None = None) -> int:
    return main_for(DATASET, __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
