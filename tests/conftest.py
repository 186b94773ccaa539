import pytest

from armangle import models


@pytest.fixture(params=["zhou2015", "iiwa14"])
def arm(request):
    return getattr(models, request.param)()
