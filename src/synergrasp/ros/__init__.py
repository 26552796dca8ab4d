"""Paper 1's reach-to-grasp over ROS 1 (optional: Debian's ros-core and python3-rospy; nothing else imports it).

* :mod:`~synergrasp.ros.runtime`: finding rospy, a master on loopback.
* :mod:`~synergrasp.ros.messages`: our message types, built by genpy at run time.
* :mod:`~synergrasp.ros.nodes`: the planner, arm controller, hand controller and sim nodes.
* :mod:`~synergrasp.ros.experiment`: paper 1's experiment over the nodes.
* :mod:`~synergrasp.ros.recorder`: a bag recorder that drops nothing.
* :mod:`~synergrasp.ros.bags`: ROS 1 bags written for ROS 2 tools (rosbags).
"""
