"""Shared fixtures and the hypothesis profiles.

Two profiles, chosen by the environment variable ``ARMANGLE_HYPOTHESIS``:

* ``ci`` (the default): every property draws the same examples on every machine and every
  clone (``derandomize``), writes no example database and has no deadline, so that the test
  command passes or fails the same way each time it runs.
* ``explore``: random examples, many of them (``ARMANGLE_HYPOTHESIS_EXAMPLES`` per property,
  default 100,000), failures kept in ``.hypothesis/`` so that a rerun replays them first. A
  counterexample found this way becomes an ``@example`` of its property.
"""

import os

import pytest
from hypothesis import HealthCheck, settings
from hypothesis.database import DirectoryBasedExampleDatabase

from armangle import presets

from .helpers import HYPOTHESIS_PROFILE

settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True)
settings.register_profile(
    "explore", derandomize=False, deadline=None, print_blob=True,
    database=DirectoryBasedExampleDatabase(os.path.join(".hypothesis", "examples")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
settings.load_profile(HYPOTHESIS_PROFILE)


@pytest.fixture(params=["zhou2015", "iiwa14"])
def arm(request):
    return getattr(presets, request.param)()
