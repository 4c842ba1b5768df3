"""Shared test set-up: hypothesis profiles and an isolated compile cache per session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# "ci" (default): few examples and no deadline, since examples that compile a model
# take seconds on a cold cache. "thorough": many examples, on demand.
settings.register_profile(
    "ci", max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

REPOSITORY = Path(__file__).resolve().parent.parent
EXAMPLES = REPOSITORY / "assemblies" / "examples"


@pytest.fixture(scope="session", autouse=True)
def compile_cache(tmp_path_factory):
    """Keep generated models out of the user's cache unless ACAUSAL_CACHE_DIR is set (CI sets it)."""
    if "ACAUSAL_CACHE_DIR" not in os.environ:
        os.environ["ACAUSAL_CACHE_DIR"] = str(tmp_path_factory.mktemp("acausal-cache"))
    yield Path(os.environ["ACAUSAL_CACHE_DIR"])
