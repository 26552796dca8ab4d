"""A ROS 1 bag recorder that drops nothing (``synergrasp ros record``).

``rosbag record`` subscribes with queues of 100 messages and drops the oldest when its thread falls behind: under
the load of a lock-stepped experiment on two cores it lost 6 and 64 of 128,376 states. :func:`record` subscribes to
each topic as ``rospy.AnyMsg`` (the bytes as they came, never deserialized) with no queue limit, so a message is
either written or still on its TCP connection, where it holds its publisher back; each is written raw, with its
type's definition from the connection header, into ``BAG.partial``, renamed to the bag once closed. Stamps are the
wall time a message came, as ``rosbag record``'s.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from synergrasp.ros.runtime import CONNECT_TIMEOUT, import_rospy

QUIET = 0.5
"""[s] without a message after which a stopped recorder takes its topics to be drained and closes the bag."""
DRAIN_TIMEOUT = 30.0
"""[s] the longest a stopped recorder waits for its topics to go quiet."""


class _Definition:
    """What ``rosbag.Bag.write(raw=True)`` asks of a message class: its MD5 sum and full definition text (here from
    a connection header, so a type this process has no class for is recorded too)."""

    def __init__(self, header: dict[str, str]) -> None:
        self._md5sum, self._full_text = header["md5sum"], header["message_definition"]


def partial_path(bag: str | os.PathLike[str]) -> Path:
    """Where the bag is written until it is closed."""
    return Path(f"{bag}.partial")


def record(bag: str | os.PathLike[str], topics: Sequence[str], *, ready: Callable[[], None] | None = None,
           stop: threading.Event | None = None, wait_for_publishers: bool = False) -> int:
    """Record ``topics`` (resolved names) into the ROS 1 bag ``bag`` until ``stop`` is set (default: until SIGINT
    or SIGTERM), then until no message has come for :data:`QUIET` seconds; the number of messages written.
    ``ready`` is called once the recorder is connected to every publisher the master lists for the topics (and,
    with ``wait_for_publishers``, once every topic has one); later publishers are connected as they come, but
    what they publish before that is not recorded."""
    rospy = import_rospy()
    import rosbag
    import rosgraph

    if stop is None:
        stop = threading.Event()
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda *_: stop.set())
    rospy.init_node("synergrasp_recorder", anonymous=True, disable_signals=True)
    partial = partial_path(bag)
    with rosbag.Bag(str(partial), "w") as out:
        writer = _Writer(out, rospy)
        subscribers = [rospy.Subscriber(topic, rospy.AnyMsg, writer.callback(topic), queue_size=None,
                                        tcp_nodelay=True) for topic in topics]
        _wait_connected(rosgraph.Master(rospy.get_name()), subscribers, 1 if wait_for_publishers else 0)
        if ready is not None:
            ready()
        stop.wait()
        deadline = time.monotonic() + DRAIN_TIMEOUT
        while time.monotonic() - writer.last < QUIET and time.monotonic() < deadline:
            time.sleep(QUIET / 5)
        for subscriber in subscribers:
            subscriber.unregister()
        count = writer.close()
    os.replace(partial, bag)
    return count


class _Writer:
    """The messages of every topic into one open bag, one at a time (rospy calls back from a thread per
    connection): how many were written and when the last came; none after :meth:`close`."""

    def __init__(self, out, rospy) -> None:
        self._out, self._rospy, self._lock = out, rospy, threading.Lock()
        self._definitions: dict[str, _Definition] = {}
        self.written, self.last, self._closed = 0, time.monotonic(), False

    def callback(self, topic: str) -> Callable[[object], None]:
        """The subscriber callback of ``topic``: writes each message's bytes as they came."""
        def write(message) -> None:
            header = message._connection_header
            with self._lock:
                if self._closed:
                    return
                definition = self._definitions.setdefault(topic, _Definition(header))
                self._out.write(topic, (header["type"], message._buff, header["md5sum"], definition),
                                t=self._rospy.Time.from_sec(time.time()), raw=True)
                self.written += 1
                self.last = time.monotonic()
        return write

    def close(self) -> int:
        """Stop writing; the number of messages written."""
        with self._lock:
            self._closed = True
            return self.written


def _wait_connected(master, subscribers: list, least: int) -> None:
    """Wait until each subscriber is connected to as many publishers as the master lists for its topic, and to at
    least ``least``."""
    deadline = time.monotonic() + CONNECT_TIMEOUT
    while True:
        publishers = {topic: len(nodes) for topic, nodes in master.getSystemState()[0]}
        if all(s.get_num_connections() >= max(least, publishers.get(s.resolved_name, 0)) for s in subscribers):
            return
        if time.monotonic() > deadline:
            raise TimeoutError(f"the recorder did not connect to the publishers within {CONNECT_TIMEOUT:g} s")
        time.sleep(0.05)
