"""The pipeline runs end to end on a built-in shape (real checks live in the topic test files)."""

import matplotlib.pyplot as plt
import numpy as np
import plyfile

import nodalgraph as ng


def test_sphere_fem_linear_first_eigenvalues_near_l_l_plus_1():
    spectrum = ng.eigensolve(ng.laplacian(ng.icosphere(3), "fem_linear"), k=9)
    exact = np.array([0, 2, 2, 2, 6, 6, 6, 6, 6], dtype=float)
    # P1 on a 642-vertex icosphere: relative eigenvalue error O(h^2) ~ 1e-2 at l = 2.
    assert np.allclose(spectrum.eigenvalues, exact, atol=0.1)


def _drawn_colours(path) -> np.ndarray:
    """The distinct RGB colours of a picture's pixels that are not its white background."""
    image = plt.imread(path)[..., :3]
    pixels = image.reshape(-1, 3)
    return np.unique(pixels[(pixels < 0.99).any(axis=1)], axis=0)


def test_demo_writes_pictures_segmentation_and_eigenvalues(tmp_path):
    from nodalgraph.demo import main

    assert main(["--out", str(tmp_path), "--k", "6", "--shape", "capsule", "--kind", "meyer"]) == 0
    eigenvalues = np.loadtxt(tmp_path / "eigenvalues.txt")
    assert eigenvalues.shape == (6,) and np.all(np.diff(eigenvalues) >= 0)
    assert abs(eigenvalues[0]) < 1e-8 * eigenvalues[1]  # a closed shape: the constant first
    # The pictures hold shaded surfaces: many colours, among them the reds of positive and the
    # blues of negative values (coolwarm) in the eigenfunctions.
    for name in ("eigenfunctions.png", "nodal_domains.png"):
        assert len(_drawn_colours(tmp_path / name)) > 100, name
    colours = _drawn_colours(tmp_path / "eigenfunctions.png")
    assert ((colours[:, 0] - colours[:, 2]) > 0.3).any() and (
        (colours[:, 2] - colours[:, 0]) > 0.3
    ).any()
    # The segmentation is the capsule cut by the sign of eigenfunction 6: every face coloured,
    # with two colours (positive, negative), on a closed one-piece mesh.
    ply = plyfile.PlyData.read(tmp_path / "segmentation.ply")
    face = ply["face"]
    face_colours = np.unique(np.stack([face["red"], face["green"], face["blue"]], axis=1), axis=0)
    assert len(face_colours) == 2
    mesh = ng.load_mesh(tmp_path / "segmentation.ply")
    assert mesh.is_closed and mesh.n_components == 1 and mesh.n_faces == face.count


def test_demo_rejects_bad_arguments(capsys):
    from nodalgraph.demo import main

    assert main(["--shape", "teapot"]) == 2
    assert "argument --shape: invalid choice: 'teapot'" in capsys.readouterr().err
