"""One torch thread for these tests: the machine is shared, and two threads on two busy cores are slower."""

import pytest

from nodgaze.redirection.threads import torch_threads


@pytest.fixture(autouse=True)
def _one_torch_thread():
    with torch_threads(1):
        yield
