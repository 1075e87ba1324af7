from pathlib import Path

import matplotlib
import pytest
from hypothesis import HealthCheck, settings
from hypothesis.database import DirectoryBasedExampleDatabase

matplotlib.use("Agg")

# Property tests: a fixed example budget, a fixed seed (`--hypothesis-seed=0` in pyproject's addopts: the
# same examples every run, so CI is deterministic), failures stored in tests/.hypothesis and replayed first.
settings.register_profile(
    "aemcarl", max_examples=40, deadline=None, print_blob=True,
    database=DirectoryBasedExampleDatabase(str(Path(__file__).parent / ".hypothesis" / "examples")),
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("aemcarl")


@pytest.fixture(autouse=True)
def close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")
