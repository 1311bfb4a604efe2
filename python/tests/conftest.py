"""pytest setup of the lt3d Python tests: where the golden vectors live (../shared beside the
repository, or $LT3D_SHARED_DIR)."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def shared_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("LT3D_SHARED_DIR", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def golden_dir() -> pathlib.Path:
    path = shared_dir() / "data" / "golden"
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: the golden vectors are missing (set LT3D_SHARED_DIR)")
    return path
