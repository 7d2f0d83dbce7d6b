import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARED = pathlib.Path(os.environ.get("RELPLAN_SHARED", REPO.parent / "shared"))
CORPUS = SHARED / "corpus"


def pyrddlgym():
    """pyRDDLGym, or a skip (a failure where CI asks for it)."""
    try:
        import pyRDDLGym  # noqa: F401
    except ImportError:
        if os.environ.get("RELPLAN_REQUIRE_PYRDDLGYM"):
            raise
        pytest.skip("pyRDDLGym is not installed")
    import warnings

    warnings.filterwarnings("ignore")
    return pyRDDLGym


@pytest.fixture
def corpus():
    if not CORPUS.is_dir():
        pytest.fail(f"the shared corpus is not at {CORPUS} (set RELPLAN_SHARED)")
    return CORPUS
