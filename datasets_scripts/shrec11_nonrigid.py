"""SHREC 2011 non-rigid track: 600 watertight meshes in 30 classes of 20 (Lian et al., NIST).

Run from the repository root::

    python datasets_scripts/shrec11_nonrigid.py --root DATA
    python datasets_scripts/shrec11_nonrigid.py --root DATA --from SHREC11_test_database_new.zip

The distribution is ``SHREC11_test_database_new.zip`` (encrypted; password ``SHREC11@NIST``,
published with the data) holding ``T<id>.off`` for ids 0-599 and a classification file in the
Princeton Shape Benchmark ``.cla`` format (``PSB 1``; ``<classes> <models>``; then per class
``<name> <parent> <count>`` followed by its model ids). Class names are taken from the ``.cla``
file as written.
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
    main_for,
    to_int,
)

MESH_NAME = r"(T?)(\d+)\.off(\.gz)?"
PASSWORD = b"SHREC11@NIST"


def read_cla(path: Path) -> dict[int, str]:
    """{model id: class name} from a PSB ``.cla`` classification file.

    Parameters
    ----------
    path : Path

    Returns
    -------
    dict of int to str

    Raises
    ------
    DatasetError
        Not a ``PSB 1`` file, counts that do not add up, or a model in two classes.
    """
    tokens = path.read_text(errors="replace").split()
    if tokens[:2] != ["PSB", "1"] or len(tokens) < 4:
        raise DatasetError(f"{path}: not a PSB classification file (expected 'PSB 1' first)")
    n_classes, n_models = (to_int(token, f"{path}: header count") for token in tokens[2:4])
    position, classes = 4, {}
    for _ in range(n_classes):
        try:
            name, count = tokens[position], int(tokens[position + 2])
            ids = [int(t) for t in tokens[position + 3 : position + 3 + count]]
        except (IndexError, ValueError):
            raise DatasetError(f"{path}: malformed class entry at token {position}") from None
        if len(ids) != count:
            raise DatasetError(f"{path}: class {name} announces {count} ids, has {len(ids)}")
        for model_id in ids:
            if model_id in classes:
                raise DatasetError(f"{path}: model {model_id} in {classes[model_id]} and {name}")
            classes[model_id] = name
        position += 3 + count
    if len(classes) != n_models:
        raise DatasetError(
            f"{path}: header announces {n_models} models, classes list {len(classes)}"
        )
    return classes


def collect(roots: Sequence[Path]) -> list[Model]:
    """The models of the ``.cla`` file under ``roots``.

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
        No ``.cla`` file, or a classified model without its mesh.
    """
    cla_files = find_files(roots, r".+\.cla")
    if not cla_files:
        raise DatasetError("no classification file (*.cla) found: is this the SHREC 2011 set?")
    classes = read_cla(cla_files[0])
    meshes: dict[int, Path] = {}
    for path in find_files(roots, MESH_NAME):
        match = re.fullmatch(MESH_NAME, path.name, re.IGNORECASE)
        model_id = int(match.group(2))
        if model_id in classes and (model_id not in meshes or match.group(1)):
            meshes[model_id] = path  # T<id>.off, the distribution's name, wins over <id>.off
    missing = sorted(set(classes) - set(meshes))
    if missing:
        raise DatasetError(
            f"{cla_files[0]}: {len(missing)} classified models have no mesh file, e.g. "
            f"T{missing[0]}.off"
        )
    return [
        Model(str(i), classes[i], meshes[i], f"T{i}{''.join(meshes[i].suffixes).lower()}")
        for i in sorted(classes)
    ]


DATASET = Dataset(
    name="shrec11_nonrigid",
    title="SHREC 2011 Shape Retrieval on Non-rigid 3D Watertight Meshes (Lian et al.; NIST)",
    homepage="https://www.nist.gov/itl/iad/shrec-2011-datasets",
    licence=(
        "Research use (NIST SHREC 2011 contest data; models collected from public repositories "
        "under their own terms). No redistribution. Do not commit the files to any repository."
    ),
    citation=(
        "Z. Lian, A. Godil, B. Bustos, M. Daoudi, J. Hermans, S. Kawamura, Y. Kurita, G. Lavoue, "
        "H. V. Nguyen, R. Ohbuchi, Y. Ohkita, Y. Ohishi, F. Porikli, M. Reuter, I. Sipiran, "
        "D. Smeets, P. Suetens, H. Tabia, D. Vandermeulen. SHREC'11 Track: Shape Retrieval on "
        "Non-rigid 3D Watertight Meshes. Eurographics Workshop on 3D Object Retrieval, 2011."
    ),
    sources=(
        Source(
            "SHREC11_nist_page.zip",
            (
                "https://drive.usercontent.google.com/download?"
                "id=1O_P03aAxhjCOKQH2n71j013-EfSmEp5e&export=download&confirm=t",
            ),
            password=PASSWORD,
        ),
    ),
    collect=collect,
    files_note="meshes kept as they come (.off); written as meshes/T<id>.off",
    expected_models=600,
    notes=(
        "NIST's page for the data set is gone; the download is the copy of that page (with "
        "SHREC11_test_database_new.zip inside) kept by the DiffusionNet authors (Sharp et al., "
        "github.com/nmwsharp/diffusion-net, experiments/classification_shrec11). Python's "
        "zipfile decrypts the encrypted inner zip slowly (minutes).",
    ),
)


def main(argv: Sequence[str] | None = None) -> int:
    return main_for(DATASET, __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
