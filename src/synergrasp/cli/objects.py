"""``synergrasp objects``: the built-in objects, what the tool makes of any object, and export as a mesh."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import print_json, print_table
from synergrasp.errors import InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "objects",
        help="list the built-in objects; --show tells what the tool makes of one; --export writes one as a mesh",
        description="List the built-in objects and parametric families. Any object (a name, a spec such as "
        "cylinder:diameter=0.05,height=0.2, a mesh path, an object MJCF/URDF or folder) can be shown (its size, "
        "volume, centre of mass, the repairs its mesh needed, the pieces MuJoCo collides) or exported as a mesh in "
        "its object frame.",
    )
    parser.add_argument("--show", metavar="OBJECT", help="object name, spec or path to describe")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--export", metavar="NAME", help="object name, spec or mesh path to export")
    parser.add_argument("--out", metavar="FILE", help="mesh file to write (.obj, .stl, .ply)")
    parser.set_defaults(handler=run_objects)


def object_summary(obj) -> dict:
    """Geometry figures of an object, as plain data."""
    box = obj.aabb
    return {
        "size_m": [round(float(v), 4) for v in box.extents],
        "bounding_radius_m": round(float(obj.bounding_radius), 4),
        "volume_m3": float(obj.volume),
    }


def object_report(spec: str) -> dict:
    """What the tool makes of one object: size, volume, centre of mass, its mesh's repairs and collision pieces."""
    from synergrasp.objects import get_object
    from synergrasp.objects.mesh import Mesh

    obj = get_object(spec)
    report = {"object": spec, "type": type(obj).__name__, **object_summary(obj),
              "center_of_mass_m": [round(float(v), 5) for v in obj.center_of_mass]}
    if isinstance(obj, Mesh):  # a mesh's decomposition is made when it is first simulated (seconds to minutes)
        collision = (f"{len(obj.pieces)} convex pieces as given" if obj.pieces is not None else
                     "the mesh itself (convex)" if obj.is_convex else
                     "a CoACD convex decomposition, made when first simulated and cached")
        report.update(closed=bool(obj.closed), repairs=list(obj.repairs), collision=collision)
    else:
        report["collision"] = f"{len(obj.mujoco_geoms())} MuJoCo geoms"
    return report


def run_objects(args: argparse.Namespace) -> int:
    from synergrasp.objects import FAMILIES, get_object, list_objects

    if args.show:
        report = object_report(args.show)
        if args.json:
            print_json(report)
        else:
            print_table([(key, ", ".join(map(str, value)) if isinstance(value, list) else value)
                         for key, value in report.items()], ("field", "value"))
        return 0

    if args.export or args.out:
        if not (args.export and args.out):
            raise InvalidParameterError("The '--export' and '--out' parameters go together.")
        path = get_object(args.export).export(args.out)
        print(path)
        return 0
    summaries = [{"name": info.name, "description": info.description, **object_summary(get_object(info.name))}
                 for info in list_objects()]
    families = [{"family": f.name, "spec": f.spec(), "description": f.description} for f in FAMILIES.values()]
    if args.json:
        print_json({"objects": summaries, "families": families})
        return 0
    print_table(
        [(s["name"], " x ".join(f"{v:.3f}" for v in s["size_m"]), s["description"]) for s in summaries],
        ("name", "size [m]", "description"),
    )
    print()
    print_table([(f["family"], f["spec"]) for f in families], ("family", "example spec"))
    return 0
