import pytest

from armangle import presets


@pytest.fixture(params=["zhou2015", "iiwa14"])
def arm(request):
    return getattr(presets, request.param)()
