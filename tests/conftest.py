"""Shared test configuration: hypothesis profiles.

``ci`` (selected when the CI environment variable is set) is derandomized with bounded examples so the
suite is reproducible and fits CI's time; ``dev`` explores more. Choose with HYPOTHESIS_PROFILE.
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=100, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))
