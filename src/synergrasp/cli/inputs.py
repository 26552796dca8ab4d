"""Input files the subcommands share, checked where they enter: a grasp file must hold grasps, and the hand and
object it names must load, before a command works on it (a file naming a hand that is not there is refused in one
line, not learned from)."""

from __future__ import annotations

from synergrasp.errors import InvalidParameterError


def read_grasp_input(path: str, *, hand: str | None = None, obj: str | None = None) -> tuple:
    """The grasp file at ``path``, its hand (``hand`` instead, if given) and its object (``obj`` instead) loaded:
    ``(grasps, robot model, object)``.

    Raises:
        FileFormatError: not a valid grasp file.
        InvalidParameterError: it holds no grasps.
        NotFoundError, ModelError, MeshError: its hand or object does not load.
    """
    from synergrasp.io import read_grasps
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot

    grasps = read_grasps(path)
    if not len(grasps):
        raise InvalidParameterError(f"{path} holds no grasps (0 rows): nothing to work on.")
    return grasps, load_robot(hand or grasps.hand), get_object(obj or grasps.object)
