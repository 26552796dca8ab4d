"""Test session set-up: import synergrasp first, so that MUJOCO_GL=egl is set before any test module imports mujoco
(MuJoCo chooses its OpenGL back end when it is imported); Ctrl-C as a terminal delivers it."""

import signal

import synergrasp  # noqa: F401

# A shell's background job (``cmd &``, nohup) starts with SIGINT ignored, and an ignored SIGINT stays ignored in
# the processes it starts (synergrasp keeps it so on purpose): the tests that press Ctrl-C would see nothing.
# Python's own handler here gives every command the tests start SIGINT's default, as at a terminal.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

from hypothesis import HealthCheck, settings  # noqa: E402

# The fuzz suite's profiles (tests/test_fuzz.py): "ci", the default, few examples a test and derandomized, so CI is
# the same every run; "long" (pytest -m fuzz --hypothesis-profile long) many random ones. Tests that set their own
# example counts keep them.
_SLOW = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much]
settings.register_profile("ci", max_examples=20, deadline=None, derandomize=True, suppress_health_check=_SLOW)
settings.register_profile("long", max_examples=1000, deadline=None, suppress_health_check=_SLOW)
settings.load_profile("ci")


import pytest  # noqa: E402


@pytest.fixture
def ctrl_c_after(monkeypatch):
    """``ctrl_c_after(n)``: from now on a command's progress bar raises KeyboardInterrupt once it shows ``n`` done,
    as Ctrl-C pressed then would; ``ctrl_c_after(None)`` takes that back."""
    from synergrasp.progress import Progress

    original = Progress.set

    def arm(count: int | None) -> None:
        if count is None:
            monkeypatch.setattr(Progress, "set", original)
            return

        def interrupting(self, done):
            original(self, done)
            if done >= count:
                raise KeyboardInterrupt

        monkeypatch.setattr(Progress, "set", interrupting)

    return arm
