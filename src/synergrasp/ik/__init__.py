"""Closed-loop inverse kinematics: the batched CLIK solver (:mod:`synergrasp.ik.clik`) and its tasks on a
robot's sites (:mod:`synergrasp.ik.tasks`)."""
