"""Convex decomposition of non-convex meshes with CoACD, for MuJoCo (which collides each mesh as its hull).

Results are memoized in the process and cached on disk by a hash of the mesh and the settings, in
:func:`cache_directory` (``$SYNERGRASP_CACHE_DIR``, else ``$XDG_CACHE_HOME/synergrasp``, else
``~/.cache/synergrasp``), sub-folder ``coacd``. Nothing is cached inside the package. An unwritable cache
directory only costs the recomputation.
"""

from __future__ import annotations


import hashlib
import os
import tempfile
from importlib.metadata import version
from pathlib import Path
from typing import NamedTuple

import numpy as np

from synergrasp._validation import check_positive
from synergrasp.errors import MeshError


COACD_THRESHOLD = 0.08
"""CoACD's concavity threshold (smaller: more, tighter pieces; slower)."""
COACD_SETTINGS = {"preprocess_resolution": 30, "resolution": 1000, "mcts_iterations": 60, "mcts_nodes": 10, "seed": 0}
"""Other CoACD settings, chosen for speed (about a second for a torus)."""

_memo: dict[str, tuple[ConvexPiece, ...]] = {}


class ConvexPiece(NamedTuple):
    """One convex piece: ``vertices`` (V, 3) [m] and outward ``faces`` (F, 3), in the input mesh's frame."""

    vertices: np.ndarray
    faces: np.ndarray


def cache_directory() -> Path:
    """The user cache directory of synergrasp (not created here)."""
    if os.environ.get("SYNERGRASP_CACHE_DIR"):
        return Path(os.environ["SYNERGRASP_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "synergrasp"


def _key(vertices: np.ndarray, faces: np.ndarray, threshold: float) -> str:
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    digest.update(repr((threshold, sorted(COACD_SETTINGS.items()), version("coacd"))).encode())
    return digest.hexdigest()


def _load(path: Path) -> tuple[ConvexPiece, ...] | None:
    try:
        with np.load(path) as data:
            count = int(data["count"])
            return tuple(ConvexPiece(data[f"vertices{i}"], data[f"faces{i}"]) for i in range(count))
    except (OSError, KeyError, ValueError):
        return None


def _store(path: Path, pieces: tuple[ConvexPiece, ...]) -> None:
    arrays = {"count": np.array(len(pieces))}
    for i, piece in enumerate(pieces):
        arrays[f"vertices{i}"] = piece.vertices
        arrays[f"faces{i}"] = piece.faces
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
        with os.fdopen(handle, "wb") as file:
            np.savez(file, **arrays)
        os.replace(temporary, path)
    except OSError:
        return


def _run_coacd(vertices: np.ndarray, faces: np.ndarray, threshold: float) -> tuple[ConvexPiece, ...]:
    import trimesh
    import coacd

    coacd.set_log_level("error")
    try:
        parts = coacd.run_coacd(coacd.Mesh(vertices, faces), threshold=threshold, **COACD_SETTINGS)
    except Exception as error:  # CoACD raises plain runtime errors
        raise MeshError(f"convex decomposition (CoACD) failed: {error}".replace("\n", " ")) from error
    pieces = []
    for part_vertices, _ in parts:
        hull = trimesh.convex.convex_hull(np.asarray(part_vertices, dtype=np.float64))
        if hull.volume > 0:
            pieces.append(ConvexPiece(np.asarray(hull.vertices), np.asarray(hull.faces)))
    if not pieces:
        raise MeshError("convex decomposition (CoACD) returned no solid piece")
    return tuple(pieces)


def convex_decomposition(
    vertices: np.ndarray, faces: np.ndarray, *, threshold: float = COACD_THRESHOLD, use_cache: bool = True
) -> tuple[ConvexPiece, ...]:
    """Convex pieces whose union approximates the watertight mesh (``vertices`` (V, 3) [m], ``faces`` (F, 3)).

    ``threshold``: CoACD's concavity threshold (relative to the mesh size). Raises MeshError if CoACD fails.
    """
    threshold = check_positive("threshold", threshold)
    key = _key(vertices, faces, threshold)
    if key in _memo:
        return _memo[key]
    path = cache_directory() / "coacd" / f"{key}.npz"
    pieces = _load(path) if use_cache and path.exists() else None
    if pieces is None:
        pieces = _run_coacd(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), threshold)
        if use_cache:
            _store(path, pieces)
    _memo[key] = pieces
    return pieces
