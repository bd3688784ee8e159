"""Type stubs for mortonmesh (see the docstrings of the package)."""

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
BORDER_TAG: int

class InputError(ValueError):
    """A bad layout; the message is the command line's. ``kind``: the rule's name."""

    kind: str

class MeshError(RuntimeError):
    """The engine refused, or Mesh.validate found a fault (a bug)."""

class Mesh:
    """A mesh and the layout it came from. Arrays are read-only views, no copies."""

    @property
    def vertices(self) -> npt.NDArray[np.uint32]:
        """(V, 2) x, y per vertex, grid units."""
    @property
    def triangles(self) -> npt.NDArray[np.uint32]:
        """(T, 3) vertex indices, counter-clockwise."""
    @property
    def regions(self) -> npt.NDArray[np.uint32]:
        """(T,) material of the feature holding each triangle, 0 outside all."""
    @property
    def boundary_edges(self) -> npt.NDArray[np.uint32]:
        """(B, 2) vertex indices per boundary edge."""
    @property
    def boundary_tags(self) -> npt.NDArray[np.uint32]:
        """(B,) 0 on the border (BORDER_TAG), feature + 1 on feature edges."""
    @property
    def leaf_offsets(self) -> npt.NDArray[np.uint32]:
        """(L + 1,) triangles of leaf j are leaf_offsets[j]:leaf_offsets[j + 1]."""
    @property
    def size(self) -> int:
        """U, the side of Q = [0, U]^2."""
    @property
    def feature_names(self) -> List[str]: ...
    @property
    def feature_materials(self) -> List[int]: ...
    def physical_names(self) -> List[Tuple[int, int, str]]:
        """(dimension, tag, name) of the MSH physical groups."""
    def locate(self, points: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """(N, 2) points -> (N,) triangle indices, -1 outside; lowest index on shared edges."""
    def write(self, path: Union[str, "os.PathLike[str]"], binary: bool = False) -> None:
        """.msh / .vtu / .svg by extension, atomically."""
    def validate(self) -> None:
        """Raises MeshError if the mesh is not conforming, 45/90 degree, region-correct."""

def mesh(
    path: Union[str, "os.PathLike[str]"], balance: str = "edge", threads: Optional[int] = None
) -> Mesh: ...
def mesh_geojson(
    text: Union[str, bytes, Mapping[str, Any]], balance: str = "edge", threads: Optional[int] = None
) -> Mesh: ...
def mesh_kicad(
    path: Union[str, "os.PathLike[str]"],
    layers: Sequence[str] = ("F.Cu",),
    grid: str = "25um",
    nets: Sequence[str] = (),
    balance: str = "edge",
    threads: Optional[int] = None,
) -> Tuple[Dict[str, Mesh], str]: ...
def mesh_polygons(
    size: int,
    features: Iterable[Mapping[str, Any]],
    domain: Optional[Iterable[Sequence[Any]]] = None,
    balance: str = "edge",
    threads: Optional[int] = None,
) -> Mesh: ...
def tree(path: Union[str, "os.PathLike[str]"], balance: str = "edge") -> npt.NDArray[np.uint32]:
    """(N, 3) x, y, level per leaf in Morton order; balance "edge", "corner" or "none"."""
def gen_board(size_log2: int, components: int, seed: int) -> str:
    """A PCB-like board as GeoJSON text."""
