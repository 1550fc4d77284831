"""Test configuration: under CI (``CI`` set), hypothesis draws the same examples
on every run, so that a run is reproducible; locally it explores freely."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
