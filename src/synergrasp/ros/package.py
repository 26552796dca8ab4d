"""A ROS 1 package of the nodes for roslaunch: ``synergrasp ros package FOLDER`` writes ``FOLDER/synergrasp_ros``.

roslaunch starts the nodes of packages it finds on ``ROS_PACKAGE_PATH``; synergrasp is a pip package, so the
package is written out, without catkin: a ``package.xml``, the executable ``nodes/synergrasp_node`` (it runs
``python -m synergrasp ros NODE`` with the Python that wrote it, a virtual environment's too) and the launch files:

- ``launch/robot.launch``: one robot's arm controller, hand controller and (``sim:=true``, the default) the MuJoCo
  sim, in the namespace ``robot`` (default: the launch's own);
- ``launch/paper1.launch``: the planner and one robot (``robot.launch``), with ``model:=MODEL.h5``.

    synergrasp ros package ~/ros
    ROS_PACKAGE_PATH=~/ros roslaunch synergrasp_ros paper1.launch model:=$PWD/mnn.h5

Facing a real robot: ``sim:=false`` and the robot's drivers (remapped to the robot's ``synergrasp/...`` topics)
in its place.
"""

from __future__ import annotations

import os
import shlex
import shutil
import sys
from pathlib import Path

from synergrasp import __version__
from synergrasp.errors import FileFormatError

PACKAGE = "synergrasp_ros"
EXECUTABLE = "synergrasp_node"

_PACKAGE_XML = f"""<?xml version="1.0"?>
<package format="2">
  <name>{PACKAGE}</name>
  <version>{__version__}</version>
  <description>synergrasp's paper-1 nodes (planner, arm_controller, hand_controller, sim) for roslaunch;
    written by 'synergrasp ros package'.</description>
  <maintainer email="synergrasp@localhost">synergrasp</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
</package>
"""

_ROBOT_LAUNCH = f"""<launch>
  <!-- One robot of synergrasp's paper 1: arm controller, hand controller and the MuJoCo sim, in one namespace. -->
  <arg name="model" doc="model file written by 'synergrasp mnn train' (an absolute path)"/>
  <arg name="robot" default="" doc="the robot's namespace (topics synergrasp/... in it)"/>
  <arg name="sim" default="true" doc="start the MuJoCo sim as the robot (false: the robot's drivers take its place)"/>
  <group ns="$(arg robot)">
    <node pkg="{PACKAGE}" type="{EXECUTABLE}" name="synergrasp_arm_controller" args="arm_controller"
          required="true"/>
    <node pkg="{PACKAGE}" type="{EXECUTABLE}" name="synergrasp_hand_controller"
          args="hand_controller --model $(arg model)" required="true"/>
    <node if="$(arg sim)" pkg="{PACKAGE}" type="{EXECUTABLE}" name="synergrasp_sim" args="sim" required="true"/>
  </group>
</launch>
"""

_PAPER1_LAUNCH = f"""<launch>
  <!-- synergrasp's paper 1: the planner and one robot (launch/robot.launch). -->
  <arg name="model" doc="model file written by 'synergrasp mnn train' (an absolute path)"/>
  <arg name="robot" default="" doc="the robot's namespace"/>
  <arg name="sim" default="true" doc="start the MuJoCo sim as the robot"/>
  <node pkg="{PACKAGE}" type="{EXECUTABLE}" name="synergrasp_planner" args="planner --model $(arg model)"
        required="true"/>
  <include file="$(find {PACKAGE})/launch/robot.launch">
    <arg name="model" value="$(arg model)"/>
    <arg name="robot" value="$(arg robot)"/>
    <arg name="sim" value="$(arg sim)"/>
  </include>
</launch>
"""


def _node_script(python: str) -> str:
    return ("#!/bin/sh\n# synergrasp's ROS nodes: roslaunch runs this with a node's name, its arguments and its "
            f"remappings.\nexec {shlex.quote(python)} -m synergrasp ros \"$@\"\n")


def write_package(folder: str | os.PathLike[str], python: str | None = None) -> Path:
    """Write the package ``folder/synergrasp_ros`` (module docstring) whose node runs ``python`` (default: this
    process's interpreter); written beside and moved into place whole. Returns the package's folder.

    Raises:
        FileFormatError: ``folder`` is not a folder, or the package is in it already.
    """
    parent = Path(folder)
    if not parent.is_dir():
        raise FileFormatError(f"{parent} is not a folder")
    target = parent / PACKAGE
    if target.exists():
        raise FileFormatError(f"{target} exists; remove it or give another folder")
    partial = parent / f".{PACKAGE}.partial"
    shutil.rmtree(partial, ignore_errors=True)
    try:
        (partial / "launch").mkdir(parents=True)
        (partial / "nodes").mkdir()
        (partial / "package.xml").write_text(_PACKAGE_XML)
        (partial / "launch" / "robot.launch").write_text(_ROBOT_LAUNCH)
        (partial / "launch" / "paper1.launch").write_text(_PAPER1_LAUNCH)
        script = partial / "nodes" / EXECUTABLE
        script.write_text(_node_script(python or sys.executable))
        script.chmod(0o755)
        partial.rename(target)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return target
