"""Hand specs ``menagerie:NAME`` and ``menagerie:NAME/ENTRY``: a model of MuJoCo Menagerie, through the optional
``mujoco-menagerie`` package (``pip install 'synergrasp[menagerie]'``).

``NAME`` is a Menagerie model folder (``wonik_allegro``, ``shadow_hand``; ``mujoco-menagerie names`` lists them) and
``ENTRY`` one of its top-level MJCF files, by the package's entry-point name (``right_hand``) or by file name
(``right_hand.xml``). Without ``ENTRY`` the spec means the package's default model of the folder: the robot alone,
without the scene's floor and lights (``left_hand`` for the Allegro and the Shadow Hand).

The package downloads a model folder into its cache on first use (``~/.cache/mujoco_menagerie``, or
``MENAGERIE_CACHE_DIR``; ``MENAGERIE_ROOT`` points it at a Menagerie checkout instead) and reads it from there after.
:func:`menagerie_mjcf` only finds the file: :func:`synergrasp.robots.load_robot` loads it as it loads a user's MJCF
path, sidecar beside it included, and keeps the spec string as the robot's name, so that grasp files, later commands
and worker processes load the same hand again by that string.
"""

from __future__ import annotations

from pathlib import Path

from synergrasp.errors import ModelError, NotFoundError

PREFIX = "menagerie:"
"""What a hand spec of the mujoco-menagerie package starts with."""

_INSTALL = "pip install 'synergrasp[menagerie]' (or pip install mujoco-menagerie)"


def is_menagerie_spec(spec: str) -> bool:
    """Whether ``spec`` is a hand spec of the mujoco-menagerie package (starts with ``menagerie:``)."""
    return spec.startswith(PREFIX)


def parse_menagerie_spec(spec: str) -> tuple[str, str | None]:
    """``(NAME, ENTRY)`` of ``menagerie:NAME`` or ``menagerie:NAME/ENTRY`` (ENTRY None when not given).

    Raises:
        ModelError: not of that form (no name, an empty entry, more than one ``/``).
    """
    name, slash, entry = spec.removeprefix(PREFIX).partition("/")
    if not name or (slash and (not entry or "/" in entry)):
        raise ModelError(f"hand spec {spec!r} is not menagerie:NAME or menagerie:NAME/ENTRY "
                         "(e.g. menagerie:wonik_allegro/right_hand)")
    return name, entry if slash else None


def menagerie_mjcf(spec: str) -> Path:
    """The local MJCF file of hand spec ``spec`` (``menagerie:NAME`` or ``menagerie:NAME/ENTRY``), downloaded into
    the mujoco-menagerie package's cache first if it is not there yet.

    Raises:
        ModelError: a malformed spec, the package not installed, or the model folder not to be had (no network on
            first use, a checksum mismatch, a cache folder that cannot be written, ``MENAGERIE_ROOT`` without it).
        NotFoundError: an unknown model name (the message lists the package's models) or entry (it lists the
            model's entries).
    """
    name, entry = parse_menagerie_spec(spec)
    try:
        import mujoco_menagerie
    except ImportError:
        raise ModelError(f"hand spec {spec!r} needs the mujoco-menagerie package: {_INSTALL}") from None
    try:
        robot = mujoco_menagerie.get(name)
    except mujoco_menagerie.UnknownRobotError:
        raise NotFoundError("MuJoCo Menagerie model", name, mujoco_menagerie.names()) from None
    if entry is None:
        entry = robot.default_model
    else:
        by_file = {point.file: point.name for point in robot.entry_points}
        entry = by_file.get(entry, entry)
        if entry not in robot.entry_names:
            raise NotFoundError(f"{name} entry point", entry, robot.entry_names)
    try:
        return Path(robot.xml(entry))
    except (mujoco_menagerie.MenagerieError, OSError) as error:
        message = " ".join(str(error).split())
        raise ModelError(f"cannot get MuJoCo Menagerie model {name!r} (a first use downloads it, which needs the "
                         f"internet): {message}") from None
