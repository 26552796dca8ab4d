"""``synergrasp robots``: the built-in robots, or what the tool makes of one robot (``--hand``)."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import add_sidecar_argument, print_json, print_table


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "robots", help="list the built-in hands and arms, or show what the tool makes of one (--hand)",
        description="Without --hand: the built-in robots. With --hand (a built-in name, an MJCF path or "
        "menagerie:NAME[/ENTRY], a MuJoCo Menagerie model through the mujoco-menagerie package): its joints and "
        "limits, couplings (joint equalities and fixed tendons), actuators with the way each closes (posture "
        "actuators are held), the palm frame and approach axis at the open hand (root body frame), fingertip and "
        "contact sites, the sidecar's traits, the joints above the root (held) and what was inferred from the MJCF.")
    parser.add_argument("--hand", help="a built-in name, an MJCF path or menagerie:NAME[/ENTRY] to describe")
    add_sidecar_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.set_defaults(handler=run_robots)


def robot_summary(name: str) -> dict:
    """Name, kind, joints, actuators and MJCF path of a built-in robot, as plain data."""
    from synergrasp.robots import load_robot

    model = load_robot(name)
    return {
        "name": name,
        "kind": model.kind,
        "joints": model.nj,
        "actuators": len(model.actuator_names),
        "joint_names": list(model.joint_names),
        "actuator_names": list(model.actuator_names),
        "mjcf": str(model.mjcf_path),
        "description": model.description,
    }


def robot_description(name: str) -> dict:
    """What the tool makes of robot ``name`` (a built-in name or an MJCF path), as plain data: the model's joints,
    couplings and actuators, the closing direction of each actuator, the palm frame at the open hand (root body
    frame, [m]) and the sidecar's traits."""
    import numpy as np

    from synergrasp.robots import load_robot, site_poses
    from synergrasp.robots.hand_closing import closing_directions, open_hand, opposition

    model = load_robot(name)
    joints = [{"name": n, "lower": float(lo), "upper": float(hi)}
              for n, lo, hi in zip(model.joint_names, model.joint_lower, model.joint_upper)]
    leader = np.argmax(np.abs(model.coupling), axis=1)  # a coupled joint follows one actuated coordinate
    couplings = [{"joint": model.joint_names[j], "follows": model.actuated_names[leader[j]],
                  "gain": float(model.coupling[j, leader[j]]), "offset": float(model.coupling_offset[j])}
                 for j in range(model.nj) if j not in model.actuated_joints]
    description: dict = {"name": name, "kind": model.kind, "mjcf": str(model.mjcf_path),
                         "sidecar": None if model.sidecar_path is None else str(model.sidecar_path),
                         "root_body": model.root_body,
                         "mount_joints": list(model.mount_joints), "inferred": list(model.inferred),
                         "joints": joints, "actuated": list(model.actuated_names), "couplings": couplings,
                         "linkage": None if model.linkage_closure is None else {
                             "equalities": list(model.linkage_equalities), "closure_m": model.linkage_closure}}
    if model.kind == "arm":
        return {**description, "flange_site": model.flange_site}
    direction = closing_directions(model)
    description["actuators"] = [
        {"name": a, "coordinate": model.actuated_names[k], "closing": int(direction[k]),
         "posture": a in model.posture_actuators, "length_gain": float(gain)}
        for a, k, gain in zip(model.actuator_names, model.actuator_coordinates, model.actuator_gain)]
    if model.palm_site is not None:
        palm = site_poses(model, model.joints_from_actuated(open_hand(model)), [model.palm_site])
        description["palm"] = {"site": model.palm_site, "position_m": palm.position[0].tolist(),
                               "rotation": palm.rotation[0].tolist(),
                               "approach_axis": (palm.rotation[0] @ model.approach_axis).tolist()}
    else:
        description["palm"] = None
    opposed = opposition(model)
    description["opposition"] = None if opposed is None else {
        "coordinate": model.actuated_names[opposed.coordinate], "opposed_value": opposed.value,
        "distance_m": opposed.distance, "fingertips": opposed.fingertips, "inferred": opposed.inferred}
    return {**description, "fingertip_sites": list(model.fingertip_sites), "contact_sites": list(model.contact_sites),
            "backdrivable": model.backdrivable, "clutch_couplings": list(model.clutch_couplings),
            "digit_bases": list(model.digit_bases), "opposition_actuator": model.opposition_actuator,
            "home": model.home.tolist(), "sidecar_sites": [site for site, *_ in model.sidecar_sites]}


def _print_description(d: dict) -> None:
    print(f"{d['name']} ({d['kind']}): {d['mjcf']}, root body {d['root_body']}")
    print(f"sidecar: {d['sidecar'] or 'none (everything it could say is inferred from the MJCF)'}")
    if d["mount_joints"]:
        print(f"mount (above the root, held at the MJCF's rest pose): {', '.join(d['mount_joints'])}")
    if d["inferred"]:
        print(f"inferred from the MJCF (a sidecar overrides): {', '.join(d['inferred'])}")
    print_table([(j["name"], f"{j['lower']:.4g}", f"{j['upper']:.4g}") for j in d["joints"]],
                ("joint", "lower", "upper"))
    if d["couplings"]:
        print_table([(c["joint"], c["follows"], f"{c['gain']:g}", f"{c['offset']:g}") for c in d["couplings"]],
                    ("coupled joint", "follows", "gain", "offset"))
    if d["linkage"] is not None:
        print(f"closed-chain linkage: {', '.join(d['linkage']['equalities'])}; the couplings above are its free "
              f"motion, fitted from MuJoCo's equilibrium (loops open by at most "
              f"{d['linkage']['closure_m'] * 1e3:.3f} mm under them)")
    if "actuators" not in d:
        print(f"flange site: {d['flange_site']}")
        return
    print_table([(a["name"], a["coordinate"] + (f" x {a['length_gain']:g}" if a["length_gain"] != 1 else ""),
                  "held (posture)" if a["posture"] else {1: "closes +", -1: "closes -", 0: "held"}[a["closing"]])
                 for a in d["actuators"]], ("actuator", "drives", "when closing"))
    palm = d["palm"]
    if palm is None:
        print("palm: no palm site (the root body frame is used; none could be inferred); name one in the sidecar")
    else:
        position = ", ".join(f"{v:.4f}" for v in palm["position_m"])
        approach = ", ".join(f"{v:.3f}" for v in palm["approach_axis"])
        print(f"palm: site {palm['site']} at ({position}) m, approach axis ({approach}), root body frame, open hand")
    print(f"fingertips: {', '.join(d['fingertip_sites']) or 'none'}; contact sites: {len(d['contact_sites'])}")
    opposed = d["opposition"]
    if opposed is None:
        print("opposition: none (no held coordinate moves the thumb alone)")
    else:
        print(f"opposition: {opposed['coordinate']} ({'inferred' if opposed['inferred'] else 'sidecar'}), opposed at "
              f"{opposed['opposed_value']:+.3f}: the closing thumb passes {opposed['distance_m'] * 1e3:.1f} mm from "
              "the grasp centre")
    print(f"backdrivable: {d['backdrivable']}; clutches: {', '.join(d['clutch_couplings']) or 'none'}; "
          f"digit bases: {', '.join(d['digit_bases']) or 'none'}")


def run_robots(args: argparse.Namespace) -> int:
    from synergrasp.robots import builtin_robot_names

    if args.hand is not None:
        description = robot_description(args.hand)
        if args.json:
            print_json(description)
        else:
            _print_description(description)
        return 0
    summaries = [robot_summary(name) for name in builtin_robot_names()]
    if args.json:
        print_json(summaries)
    else:
        print_table(
            [(s["name"], s["kind"], s["joints"], s["actuators"], s["mjcf"]) for s in summaries],
            ("name", "kind", "joints", "actuators", "mjcf"),
        )
    return 0
