"""Learning tests run single-threaded: the machine is shared and the nets are tiny."""

import pytest
import torch


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread():
    torch.set_num_threads(1)
