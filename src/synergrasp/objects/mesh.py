"""Triangle-mesh objects: loading OBJ/STL/PLY files, repair, exact batched signed distance, MuJoCo geometry."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from synergrasp._validation import check_choice, check_int, check_positive
from synergrasp.errors import InvalidParameterError, MeshError
from synergrasp.objects._frames import IDENTITY_QUAT, ORIGIN, check_pose, homogeneous
from synergrasp.objects.base import AABB, GraspObject, SurfaceSamples
from synergrasp.objects.decomposition import convex_decomposition
from synergrasp.objects.mesh_distance import MeshDistanceField
from synergrasp.objects.mesh_repair import repair_surface
from synergrasp.objects.mujoco_geometry import GeomRecord
from synergrasp.objects.winding import WindingNumber

if TYPE_CHECKING:  # trimesh is imported where it is used: it takes seconds to load and most runs never need it
    import trimesh

MESH_FORMATS = ("obj", "stl", "ply")
"""File formats :meth:`Mesh.from_file` reads."""
CONVEXITY_TOLERANCE = 1e-4
"""A mesh counts as convex when its convex hull is larger by at most this fraction of its volume."""
VOLUME_GRID = 32
"""Cells along each axis of the bounding box over which the volume and centre of mass of an open or multi-shell
surface are summed (its winding number at each cell centre; one closed shell has exact ones)."""
MIN_ENCLOSURE = 0.75
"""An open surface must reach at least this mean winding number over the cells it encloses: a tube without caps
reaches 0.79, a box without one face 0.83, three faces of a box 0.67 (too open to say what it holds)."""
RECENTER_CHOICES = ("none", "bbox", "com")


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


@dataclass(frozen=True, eq=False)
class Mesh(GraspObject):
    """A triangle-mesh solid: ``vertices`` (V, 3) [m, object frame], ``faces`` (F, 3) int (counter-clockwise seen
    from outside), repaired as :func:`~synergrasp.objects.mesh_repair.repair_surface` says (:attr:`repairs`). A
    surface that stays open (:attr:`closed` False) or has several shells is the solid its winding number encloses.
    ``source`` names where it came from (a file path, for messages).

    Signed distance: exact (closest point on the closest triangle; sign from angle-weighted pseudo-normals, or from
    the winding number as above; :mod:`synergrasp.objects.mesh_distance`). The distance is to the surface there is:
    a hole's missing patch is inside the solid but not part of its surface.
    MuJoCo: one mesh geom if the mesh is convex, else one per CoACD convex piece (never the hull of a
    non-convex mesh), or one per given convex piece (``pieces``: vertices (V, 3) [m], faces (F, 3), each convex;
    the decomposition an object ships with).
    """

    vertices: np.ndarray
    faces: np.ndarray
    source: str = "<arrays>"
    pieces: tuple[tuple[np.ndarray, np.ndarray], ...] | None = field(default=None, repr=False)
    _solid: trimesh.Trimesh = field(init=False, repr=False)
    closed: bool = field(init=False)
    signed_by_normals: bool = field(init=False, repr=False)
    repairs: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        import trimesh
        vertices = np.array(self.vertices, dtype=np.float64)
        faces = np.array(self.faces, dtype=np.int64)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
            raise InvalidParameterError(
                f"The 'vertices' and 'faces' parameters must have shapes (V, 3) and (F, 3). "
                f"Got {vertices.shape} and {faces.shape} instead."
            )
        repaired = repair_surface(trimesh.Trimesh(vertices, faces, process=False), self.source)
        solid = repaired.mesh
        vertices = np.asarray(solid.vertices, dtype=np.float64).copy()
        faces = np.asarray(solid.faces, dtype=np.int64).copy()
        vertices.flags.writeable = False
        faces.flags.writeable = False
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        object.__setattr__(self, "_solid", solid)
        object.__setattr__(self, "closed", repaired.closed)
        object.__setattr__(self, "signed_by_normals", repaired.signed_by_normals)
        object.__setattr__(self, "repairs", repaired.repairs)
        if not repaired.signed_by_normals:
            volume, _, enclosure = self._open_mass
            if not volume > 0:
                raise MeshError(f"mesh {self.source} encloses no volume (an open surface with nothing inside it)")
            if enclosure < MIN_ENCLOSURE:
                raise MeshError(f"mesh {self.source} is too open to tell its inside (mean winding number "
                                f"{enclosure:.2f} over what it encloses, under {MIN_ENCLOSURE})")

    def __repr__(self) -> str:
        return f"Mesh(source={self.source!r}, vertices={len(self.vertices)}, faces={len(self.faces)})"

    # ------------------------------------------------------------------------------------------ constructors
    @classmethod
    def from_trimesh(cls, mesh: trimesh.Trimesh, source: str = "<trimesh>") -> Mesh:
        """A Mesh from a trimesh mesh (repaired if needed; MeshError if it is not a solid)."""
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), source=source)

    @classmethod
    def from_file(
        cls, path: str | os.PathLike, *, scale: float = 1.0, recenter: str = "none"
    ) -> Mesh:
        """Load an OBJ, STL or PLY file as a solid.

        ``scale`` multiplies the file's coordinates (e.g. 0.001 for a file in millimetres). ``recenter``:
        ``"none"`` keeps the file's frame as the object frame, ``"bbox"`` moves the bounding-box centre and
        ``"com"`` the centre of mass to the origin. A mesh that is not watertight is repaired
        (:func:`~synergrasp.objects.mesh_repair.repair_surface`); MeshError names the file if the file is missing,
        unreadable, empty or encloses no volume. An OBJ's material library is not read (scans often ship without
        it).
        """
        import trimesh
        path = Path(path)
        scale = check_positive("scale", scale)
        check_choice("recenter", recenter, RECENTER_CHOICES)
        suffix = path.suffix.lower().lstrip(".")
        if suffix not in MESH_FORMATS:
            raise MeshError(f"mesh file {path}: unsupported format {path.suffix!r} (use .obj, .stl or .ply)")
        if not path.is_file():
            raise MeshError(f"mesh file {path} does not exist")
        try:
            options = {"skip_materials": True} if suffix == "obj" else {}
            loaded = trimesh.load(path, file_type=suffix, force="mesh", process=False, **options)
        except Exception as error:  # trimesh raises many kinds on malformed input
            raise MeshError(f"cannot read mesh file {path}: {_one_line(error) or type(error).__name__}") from error
        if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
            raise MeshError(f"mesh file {path} holds no triangles")
        mesh = loaded.copy()
        mesh.apply_scale(scale)
        solid = cls.from_trimesh(mesh, source=str(path))
        if recenter == "none":
            return solid
        centre = solid.aabb.center if recenter == "bbox" else solid.center_of_mass
        return solid.transformed(-np.asarray(centre))

    # ----------------------------------------------------------------------------------------- signed distance
    @cached_property
    def _field(self) -> MeshDistanceField:
        return MeshDistanceField(self.vertices, self.faces, winding=self._winding)

    @cached_property
    def _winding(self) -> WindingNumber | None:
        """The winding number that says inside from outside for an open or multi-shell surface (None for one closed
        shell, whose pseudo-normals do)."""
        return None if self.signed_by_normals else WindingNumber(self.vertices, self.faces)

    @cached_property
    def _open_mass(self) -> tuple[float, np.ndarray, float]:
        """Volume [m^3], centre of mass [m] and mean winding number of the inside cells of a VOLUME_GRID^3 grid
        over the bounding box of an open or multi-shell surface (inside: winding number > 1/2 at the cell
        centre)."""
        lower, upper = self.vertices.min(axis=0), self.vertices.max(axis=0)
        cell = (upper - lower) / VOLUME_GRID
        axes = [lower[i] + cell[i] * (np.arange(VOLUME_GRID) + 0.5) for i in range(3)]
        centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        winding = self._winding(centres)
        inside = winding > 0.5
        if not inside.any():
            return 0.0, np.zeros(3), 0.0
        return float(inside.sum() * np.prod(cell)), centres[inside].mean(axis=0), float(winding[inside].mean())

    def _sdf_flat(self, points: np.ndarray) -> np.ndarray:
        return self._field.query(points)[0]

    def _sdf_and_gradient_flat(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        distance, closest, normal = self._field.query(points)
        offsets = points - closest
        length = np.linalg.norm(offsets, axis=1)
        on_surface = length < 1e-12
        gradient = np.where(
            on_surface[:, None], normal, offsets * (np.sign(distance) / np.where(on_surface, 1.0, length))[:, None]
        )
        return distance, gradient

    def sample_surface(self, n: int, seed: int | None = 0) -> SurfaceSamples:
        """``n`` area-weighted random points on the mesh (n, 3) [m] and their face normals (n, 3)."""
        import trimesh
        n = check_int("n", n, minimum=0)
        points, face_index = trimesh.sample.sample_surface(self._solid, n, seed=seed)
        return SurfaceSamples(np.asarray(points), np.asarray(self._solid.face_normals[face_index]))

    # ------------------------------------------------------------------------------------ geometric properties
    @property
    def volume(self) -> float:
        return float(self._solid.volume) if self.signed_by_normals else self._open_mass[0]

    @property
    def center_of_mass(self) -> np.ndarray:
        centre = self._solid.center_mass if self.signed_by_normals else self._open_mass[1]
        return np.asarray(centre, dtype=np.float64).copy()

    @property
    def bounding_radius(self) -> float:
        return float(np.max(np.linalg.norm(self.vertices, axis=1)))

    @property
    def aabb(self) -> AABB:
        return AABB(self.vertices.min(axis=0), self.vertices.max(axis=0))

    @cached_property
    def is_convex(self) -> bool:
        """Whether the mesh equals its convex hull within :data:`CONVEXITY_TOLERANCE` of its volume."""
        hull_volume = self._solid.convex_hull.volume
        return self.signed_by_normals and bool(hull_volume <= (1.0 + CONVEXITY_TOLERANCE) * self.volume)

    def transformed(self, position: object = ORIGIN, quat: object = IDENTITY_QUAT) -> Mesh:
        transform = homogeneous(*check_pose(position, quat))
        mesh = self._solid.copy()
        mesh.apply_transform(transform)
        pieces = None if self.pieces is None else tuple(
            (v @ transform[:3, :3].T + transform[:3, 3], f) for v, f in self.pieces)
        moved = Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), source=self.source, pieces=pieces)
        object.__setattr__(moved, "repairs", self.repairs)  # what was done to the file, not to the moved copy
        return moved

    def _build_trimesh(self) -> trimesh.Trimesh:
        return self._solid.copy()

    # ---------------------------------------------------------------------------------------------- MuJoCo
    def convex_pieces(self, threshold: float | None = None) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """The convex pieces (vertices (V, 3) [m], faces (F, 3)) MuJoCo gets: the mesh itself if convex, else its
        CoACD decomposition (``threshold`` defaults to :data:`~.decomposition.COACD_THRESHOLD`); the given
        ``pieces`` if the mesh has them."""
        if self.pieces is not None:
            return self.pieces
        if self.is_convex:
            return ((self.vertices, self.faces),)
        options = {} if threshold is None else {"threshold": threshold}
        return tuple(convex_decomposition(self.vertices, self.faces, **options))

    def mujoco_geoms(self) -> tuple[GeomRecord, ...]:
        return tuple(
            GeomRecord("mesh", (0.0, 0.0, 0.0), vertices=np.asarray(v), faces=np.asarray(f))
            for v, f in self.convex_pieces()
        )
