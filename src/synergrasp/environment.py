"""What a run ran on: the machine and the versions of the packages that move our numbers.

A demo run records this in its ``metrics.json`` so that every published number says where it came from
(``docs/status.md`` is written from it; ``constraints.txt`` pins the versions).
"""

from __future__ import annotations

import os
import platform
from datetime import datetime, timezone
from importlib import metadata

PACKAGES = ("numpy", "scipy", "scikit-learn", "mujoco", "trimesh", "coacd", "manifold3d", "h5py", "matplotlib",
            "threadpoolctl")
"""Distributions whose versions are recorded: the ones our numbers depend on."""


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gib() -> float | None:
    try:
        return round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (ValueError, OSError, AttributeError):
        return None


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _blas() -> list[dict[str, object]]:
    """The BLAS / OpenMP libraries NumPy and scikit-learn loaded, with their thread counts (threadpoolctl)."""
    import numpy  # noqa: F401  (its BLAS is loaded by the import)
    from threadpoolctl import threadpool_info

    return [{key: info.get(key) for key in ("internal_api", "version", "num_threads", "architecture")}
            for info in threadpool_info()]


def run_environment() -> dict[str, object]:
    """The machine (CPU model, cores, memory [GiB], OS), Python and the versions of :data:`PACKAGES`, now."""
    return {
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M"),
        "machine": {"cpu": _cpu_model(), "cores": os.cpu_count(), "memory_gib": _memory_gib(),
                    "os": platform.platform()},
        "python": platform.python_version(),
        "packages": {name: _version(name) for name in PACKAGES},
        "blas": _blas(),
    }
