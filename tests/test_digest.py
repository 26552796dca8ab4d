"""Digests of files and compiled models: the same in every process, changed by an edit of what a spec loads."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import trimesh

from synergrasp.objects.collection import source_digest
from synergrasp.robots import load_robot

SHADOW = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands" / "shadow_hand" / "right_hand.xml"


def test_a_robot_s_digest_is_the_same_in_another_process():
    """A dataset's re-run keeps its shards only if the digest of an unchanged hand comes out the same."""
    specs = ["barrett", *([str(SHADOW)] if SHADOW.is_file() else [])]
    script = ("import sys; from synergrasp.robots import load_robot; "
              "print(' '.join(load_robot(s).content_digest() for s in sys.argv[1:]))")
    there = subprocess.run([sys.executable, "-c", script, *specs], capture_output=True, text=True, check=True)
    assert there.stdout.split() == [load_robot(spec).content_digest() for spec in specs]


def test_a_hand_s_digest_follows_its_mjcf_and_its_sidecar(tmp_path):
    models = Path(load_robot("barrett").mjcf_path).parent
    mjcf, sidecar = tmp_path / "hand.xml", tmp_path / "hand.toml"
    mjcf.write_text((models / "barrett.xml").read_text())
    sidecar.write_text((models / "barrett.toml").read_text())
    spec = f"{mjcf}?sidecar={sidecar}"
    before = load_robot(spec).content_digest()
    assert load_robot(spec).content_digest() == before  # loading again changes nothing
    sidecar.write_text(sidecar.read_text() + "\n# a comment is an edit too\n")
    edited = load_robot(spec).content_digest()
    assert edited != before
    mjcf.write_text(mjcf.read_text().replace('<worldbody>', '<worldbody>\n<site name="extra" pos="1 0 0"/>', 1))
    assert load_robot(spec).content_digest() not in (before, edited)


def test_an_object_s_digest_follows_the_files_it_loads_and_is_empty_for_a_family_spec(tmp_path):
    assert source_digest("sphere:diameter=0.05") == "" and source_digest("spray_flask") == ""
    mesh = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=2, radius=0.03).export(mesh)
    (tmp_path / "object.xml").write_text(
        '<mujoco><asset><mesh name="visual" file="ball.obj"/></asset><worldbody><body name="ball"><freejoint/>'
        '<geom type="mesh" mesh="visual"/></body></worldbody></mujoco>')
    (tmp_path / "object.urdf").write_text(
        '<robot name="ball"><link name="base"><visual><geometry><mesh filename="ball.obj"/></geometry></visual>'
        '</link></robot>')
    folder = tmp_path / "dgb"
    (folder / "mesh").mkdir(parents=True)
    (folder / "mesh" / "simplified.obj").write_bytes(mesh.read_bytes())
    specs = [str(mesh), f"{mesh}?scale=2", str(tmp_path / "object.xml"), str(tmp_path / "object.urdf"), str(folder)]
    before = [source_digest(spec) for spec in specs]
    assert all(before) and before[0] == before[1]  # the scale is in the spec's text, not the file's digest
    assert [source_digest(spec) for spec in specs] == before
    trimesh.creation.icosphere(subdivisions=2, radius=0.04).export(mesh)  # the mesh file every spec reads
    (folder / "mesh" / "simplified.obj").write_bytes(mesh.read_bytes())
    after = [source_digest(spec) for spec in specs]
    assert all(a != b for a, b in zip(after, before))
