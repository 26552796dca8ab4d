"""ROS 1 from Debian's own archive, found and started: the Python client library and a master on loopback.

Debian 12 ships ROS 1 (Noetic's 1.15 client library) for its system Python 3.11 under
``/usr/lib/python3/dist-packages``.
:func:`import_rospy` makes it importable from any Python 3.11 (a virtual environment too) by appending that folder
(or ``$SYNERGRASP_ROS_PYTHONPATH``) to ``sys.path``, after everything else: the environment's own NumPy and
friends stay first. :class:`Master` is a ``rosmaster`` process of our own on a free loopback port, or the master
``ROS_MASTER_URI`` names when it is up.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import uuid
from types import ModuleType

from synergrasp.errors import DependencyError

ROS_PYTHONPATH = "/usr/lib/python3/dist-packages"
"""Where Debian installs the ROS 1 Python packages."""
INSTALL = ("apt-get install -y ros-core python3-rospy python3-rosbag python3-std-msgs python3-geometry-msgs "
           "python3-sensor-msgs python3-rosgraph-msgs")
"""The Debian packages the ``ros`` commands need."""
CONNECT_TIMEOUT = 60.0
"""[s] the longest a node (the experiment's, a recorder) waits for the others to start and connect."""
MASTER_TIMEOUT = 20.0
"""[s] the longest a master may take to answer after it starts."""


def import_rospy() -> ModuleType:
    """``rospy``, with the ROS 1 Python packages made importable (see the module docstring).

    Raises:
        DependencyError: ROS 1 is not installed (the message is the one line that installs it).
    """
    try:
        import rospy
    except ImportError:
        folder = os.environ.get("SYNERGRASP_ROS_PYTHONPATH", ROS_PYTHONPATH)
        if folder not in sys.path:
            sys.path.append(folder)
        try:
            import rospy
        except ImportError:
            raise DependencyError(f"ROS 1 is not installed; on Debian 12: {INSTALL}") from None
    return rospy


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def master_online(uri: str) -> bool:
    """Whether a ROS master answers at ``uri``."""
    import_rospy()
    import rosgraph

    try:
        return bool(rosgraph.Master("/synergrasp_probe", master_uri=uri).is_online())
    except Exception:  # noqa: BLE001 - any failure to talk to it means it is not there
        return False


class Master:
    """A ROS master for a run: the one ``ROS_MASTER_URI`` names if it answers (``use_existing``), else a
    ``rosmaster --core`` of our own on a free loopback port, stopped by :meth:`stop` (or on leaving a ``with``).

    Attributes:
        uri: the master's URI; ``ROS_MASTER_URI`` and ``ROS_IP`` are set to it and to loopback in this process, so
            child processes inherit them.
        own: whether this object started it.
    """

    def __init__(self, *, use_existing: bool = True):
        import_rospy()
        existing = os.environ.get("ROS_MASTER_URI")
        self.process: subprocess.Popen | None = None
        if use_existing and existing and master_online(existing):
            self.uri, self.own = existing, False
            return
        port = _free_port()
        self.uri, self.own = f"http://127.0.0.1:{port}", True
        environment = {**os.environ, "ROS_MASTER_URI": self.uri, "ROS_IP": "127.0.0.1",
                       "ROS_HOME": os.environ.get("ROS_HOME", os.path.join(os.path.expanduser("~"), ".ros"))}
        try:
            self.process = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=environment,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                            start_new_session=True)
        except FileNotFoundError:
            raise DependencyError(f"rosmaster is not installed; on Debian 12: {INSTALL}") from None
        deadline = time.monotonic() + MASTER_TIMEOUT
        while not master_online(self.uri):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise DependencyError(f"the ROS master on {self.uri} did not start")
            time.sleep(0.05)
        import rosgraph

        # roscore's run id, which roslaunch and the log folders go by (``rosmaster --core`` leaves it unset)
        rosgraph.Master("/synergrasp_master", master_uri=self.uri).setParam("/run_id", str(uuid.uuid1()))
        os.environ["ROS_MASTER_URI"], os.environ["ROS_IP"] = self.uri, "127.0.0.1"

    def stop(self) -> None:
        """Stop the master if this object started it."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process = None

    def __enter__(self) -> Master:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
