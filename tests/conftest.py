"""Test session set-up: import synergrasp first, so that MUJOCO_GL=egl is set before any test module imports mujoco
(MuJoCo chooses its OpenGL back end when it is imported)."""

import synergrasp  # noqa: F401

from hypothesis import HealthCheck, settings  # noqa: E402

# The fuzz suite's profiles (tests/test_fuzz.py): "ci", the default, few examples a test and derandomized, so CI is
# the same every run; "long" (pytest -m fuzz --hypothesis-profile long) many random ones. Tests that set their own
# example counts keep them.
_SLOW = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much]
settings.register_profile("ci", max_examples=20, deadline=None, derandomize=True, suppress_health_check=_SLOW)
settings.register_profile("long", max_examples=1000, deadline=None, suppress_health_check=_SLOW)
settings.load_profile("ci")
