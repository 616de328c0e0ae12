"""Test-suite settings: hypothesis profiles.

The property-based tests draw their examples from a fixed seed by default (profile ``ci``), so that a run is
reproducible: the same examples on every machine, and a failure shows again on a rerun. Random exploration,
which has found real bugs here (a refinement that never certified, a missed minimum between samples), is a
separate, explicit run: ``HYPOTHESIS_PROFILE=explore python -m pytest -q``, new examples each time (as many
as each test asks for); a failure prints the blob that reproduces it (``@reproduce_failure``).
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
