"""Princeton Segmentation Benchmark 1.0: 380 meshes with 4,300 human segmentations.

Run from the repository root::

    python datasets_scripts/psb_segmentation.py --root DATA
    python datasets_scripts/psb_segmentation.py --root DATA --from MeshsegBenchmark-1.0.zip

Writes ``meshes/<id>.off``, ``segmentations/<id>/<id>_<k>.seg`` (one segment label per face, in
the mesh's face order) and ``labels.csv`` with the extra column ``n_segmentations``. Recognises
the benchmark's own layout (``data/off/<id>.off``, ``data/seg/Benchmark/<id>/<id>_<k>.seg``) or
a ``labels.csv`` in this layout whose ``file`` may point at another folder (as in
``../shared/data/psb_segmentation_dev``, whose meshes live in ``../shrec07_watertight_dev``); the
meshes are copied so the result stands on its own. Every segmentation must have one line per
face of its mesh. The springs (ids 261-280) have no segmentations and are not part of it.
"""

from __future__ import annotations

import re
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

from _common import (
    Dataset,
    DatasetError,
    Model,
    Source,
    count_tokens,
    find_files,
    ids_by_range,
    main_for,
    off_face_count,
    read_labels,
    to_int,
)
from shrec07_watertight import CLASSES, MESH_NAME, PER_CLASS

SEG_NAME = r"(\d+)_(\d+)\.seg(\.gz)?"


def _segmentations(files: Sequence[Path], model_id: int) -> tuple[tuple[Path, str], ...]:
    """(file, name) sorted by the segmentation index k of ``<id>_<k>.seg``."""
    indexed = []
    for path in files:
        match = re.fullmatch(SEG_NAME, path.name, re.IGNORECASE)
        if int(match.group(1)) != model_id:
            raise DatasetError(f"{path}: segmentation of model {match.group(1)}, not {model_id}")
        indexed.append((int(match.group(2)), path))
    indexed.sort()
    return tuple((path, path.name.lower()) for _, path in indexed)


def _check_faces(model_id: int, mesh: Path, segs: Sequence[tuple[Path, str]]) -> None:
    n_faces = off_face_count(mesh)
    for seg, _ in segs:
        n_lines = count_tokens(seg)
        if n_lines != n_faces:
            raise DatasetError(
                f"{seg}: {n_lines} labels but mesh {mesh.name} of model {model_id} has "
                f"{n_faces} faces (truncated file, or segmentation of another mesh)"
            )


def _model(model_id: int, mesh: Path, segs: tuple[tuple[Path, str], ...]) -> Model:
    class_name = ids_by_range(model_id, CLASSES, PER_CLASS)
    if class_name is None:
        raise DatasetError(f"{mesh}: id {model_id} outside 1-400")
    _check_faces(model_id, mesh, segs)
    suffix = ".off.gz" if mesh.name.lower().endswith(".gz") else ".off"
    return Model(
        str(model_id),
        class_name,
        mesh,
        f"{model_id}{suffix}",
        segmentations=segs,
        columns=(("n_segmentations", str(len(segs))),),
    )


def _from_labels(csv_path: Path) -> list[Model]:
    folder = csv_path.parent / "segmentations"
    models = []
    for row in read_labels(csv_path):
        model_id = to_int(row["model_id"], f"{csv_path}: model_id")
        mesh = (csv_path.parent / row["file"]).resolve()
        if not mesh.is_file():
            raise DatasetError(f"{csv_path}: model {model_id}: no mesh file {mesh}")
        segs = _segmentations(find_files([folder / str(model_id)], SEG_NAME), model_id)
        declared = row.get("n_segmentations")
        n_declared = None if declared is None else to_int(declared, f"{csv_path}: n_segmentations")
        if n_declared is not None and n_declared != len(segs):
            raise DatasetError(
                f"{csv_path}: model {model_id} declares {declared} segmentations, "
                f"{folder / str(model_id)} holds {len(segs)}"
            )
        if row["class_name"] != ids_by_range(model_id, CLASSES, PER_CLASS):
            raise DatasetError(
                f"{csv_path}: model {model_id} labelled {row['class_name']!r}, expected "
                f"{ids_by_range(model_id, CLASSES, PER_CLASS)!r} from its id"
            )
        models.append(_model(model_id, mesh, segs))
    return models


def collect(roots: Sequence[Path]) -> list[Model]:
    """Models with at least one human segmentation under ``roots``.

    Parameters
    ----------
    roots : sequence of Path
        Folders of an unpacked download or a ``--from`` copy.

    Returns
    -------
    list of Model
        In ascending id, each with its segmentations.

    Raises
    ------
    DatasetError
        A segmentation without its mesh, or with a number of labels other than the face count.
    """
    for root in roots:
        labels = sorted(Path(root).rglob("labels.csv"))
        if labels:
            return sorted(_from_labels(labels[0]), key=lambda m: int(m.model_id))
    by_model: dict[int, list[Path]] = defaultdict(list)
    for path in find_files(roots, SEG_NAME):
        if "benchmark" in (part.lower() for part in path.parts[:-1]):  # human, not algorithms
            by_model[int(re.fullmatch(SEG_NAME, path.name, re.IGNORECASE).group(1))].append(path)
    meshes: dict[int, Path] = {}
    for path in find_files(roots, MESH_NAME):
        meshes.setdefault(int(re.fullmatch(MESH_NAME, path.name, re.IGNORECASE).group(1)), path)
    orphans = sorted(set(by_model) - set(meshes))
    if orphans:
        raise DatasetError(f"segmentations of models {orphans[:5]} but no <id>.off for them")
    return [_model(i, meshes[i], _segmentations(files, i)) for i, files in sorted(by_model.items())]


DATASET = Dataset(
    name="psb_segmentation",
    title="Princeton Segmentation Benchmark 1.0 (Chen, Golovinskiy, Funkhouser)",
    homepage="https://segeval.cs.princeton.edu/",
    licence=(
        "Free for research use (Princeton University); the meshes are the SHREC 2007 Watertight "
        "models (IMATI-CNR: academic use only, redistribution prohibited). Do not commit the "
        "files to any repository."
    ),
    citation=(
        "X. Chen, A. Golovinskiy, T. Funkhouser. A Benchmark for 3D Mesh Segmentation. ACM "
        "Transactions on Graphics 28(3) (Proc. SIGGRAPH), 2009."
    ),
    sources=(
        Source(
            "MeshsegBenchmark-1.0.zip",
            ("https://segeval.cs.princeton.edu/public/MeshsegBenchmark-1.0.zip",),
        ),
    ),
    collect=collect,
    files_note=(
        "meshes and .seg files kept as they come (.off/.seg, or .gz when the copy is "
        "gzip-compressed); meshes copied next to the segmentations"
    ),
    expected_models=380,
)


def main(argv: Sequence[str] | None = None) -> int:
    return main_for(DATASET, __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
