"""nodalgraph: discrete Laplace-Beltrami operators, nodal domains and shape descriptors.

The pipeline, one stage a function::

    mesh = ng.load_mesh("bunny.off")                 # Mesh
    op = ng.laplacian(mesh, "fem_cubic")             # Operator
    spec = ng.eigensolve(op, k=50)                   # Spectrum
"""

from .baselines import kmeans_segmentation
from .composition import cut_ratio, protrusion_composition
from .critical import CriticalCounts, CriticalPoints, critical_counts, critical_points
from .descriptors import (
    DESCRIPTOR_KINDS,
    DISTANCE_ARRAYS,
    DISTANCE_METRICS,
    Descriptor,
    DescriptorError,
    describe,
    descriptor_distance,
    descriptor_distances,
    distance_features,
    feature_distances,
)
from .eigen import Spectrum, eigensolve
from .errors import (
    MeshError,
    MeshWarning,
    NodalGraphError,
    OperatorError,
    RenderError,
    SolverError,
)
from .graphs import GraphSequence, decomposition_graph, graph_sequence
from .mesh import CleanReport, Mesh, VertexRings, clean_mesh
from .mesh_io import load_mesh
from .nodal import (
    CourantReport,
    NodalDecomposition,
    NodalError,
    NodalSet,
    courant_report,
    nodal_domains,
    nodal_set,
)
from .operators import Operator, laplacian, operator_kinds
from .perturb import add_noise, simplify, transfer_face_labels
from .refine import dof_mesh, subdivide
from .render import (
    render_eigenfunctions,
    render_functions,
    render_graph_sequence,
    render_nodal_domains,
    render_segmentations,
)
from .segmentation import (
    CutMesh,
    Segmentation,
    compose_segmentation,
    cut_along_nodal_lines,
    nodal_segmentation,
    overlay_segmentations,
    write_ply,
)
from .segmentation_metrics import (
    SegmentationErrors,
    consistency_errors,
    cut_discrepancy,
    match_labels,
    rand_index,
    segmentation_errors,
)
from .shapes import icosphere, rectangle
from .synthetic import (
    SyntheticCollection,
    synthetic_classes,
    synthetic_collection,
    synthetic_shape,
    write_collection,
)

# isort: split
# The correctness study (ng.validation.run_study) and the nodal-domain studies
# (ng.studies.make_figures), imported after the stages they use.
from . import studies, validation

__version__ = "0.2.0"

__all__ = [
    "DESCRIPTOR_KINDS",
    "DISTANCE_ARRAYS",
    "DISTANCE_METRICS",
    "Descriptor",
    "DescriptorError",
    "describe",
    "descriptor_distance",
    "descriptor_distances",
    "distance_features",
    "feature_distances",
    "CleanReport",
    "CourantReport",
    "CriticalCounts",
    "CriticalPoints",
    "CutMesh",
    "GraphSequence",
    "Mesh",
    "MeshError",
    "MeshWarning",
    "NodalDecomposition",
    "NodalError",
    "NodalGraphError",
    "NodalSet",
    "Operator",
    "OperatorError",
    "RenderError",
    "SolverError",
    "Segmentation",
    "Spectrum",
    "SyntheticCollection",
    "VertexRings",
    "clean_mesh",
    "compose_segmentation",
    "courant_report",
    "critical_counts",
    "critical_points",
    "cut_along_nodal_lines",
    "decomposition_graph",
    "dof_mesh",
    "eigensolve",
    "graph_sequence",
    "icosphere",
    "laplacian",
    "load_mesh",
    "nodal_domains",
    "nodal_segmentation",
    "nodal_set",
    "operator_kinds",
    "overlay_segmentations",
    "rectangle",
    "render_eigenfunctions",
    "render_functions",
    "render_graph_sequence",
    "render_nodal_domains",
    "render_segmentations",
    "subdivide",
    "synthetic_classes",
    "synthetic_collection",
    "synthetic_shape",
    "write_collection",
    "write_ply",
    "validation",
    "studies",
    "consistency_errors",
    "cut_discrepancy",
    "rand_index",
    "segmentation_errors",
    "SegmentationErrors",
    "match_labels",
    "protrusion_composition",
    "cut_ratio",
    "kmeans_segmentation",
    "add_noise",
    "simplify",
    "transfer_face_labels",
]
