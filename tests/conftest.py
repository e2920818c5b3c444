"""Shared pytest configuration."""

import os

from hypothesis import settings

# Hypothesis profiles: "ci" is what `make test` runs (HYPOTHESIS_PROFILE=ci), "dev" is quick.
settings.register_profile("ci", max_examples=10_000, deadline=None)
settings.register_profile("dev", max_examples=300, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))
