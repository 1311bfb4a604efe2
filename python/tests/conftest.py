"""pytest setup of the lt3d Python tests: where the golden vectors live (../shared beside the
repository, or $LT3D_SHARED_DIR)."""

import os
import pathlib

import pytest

import lt3d

REPO = pathlib.Path(__file__).resolve().parents[2]


def shared_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("LT3D_SHARED_DIR", REPO.parent / "shared"))


@pytest.fixture(scope="session")
def golden_dir() -> pathlib.Path:
    path = shared_dir() / "data" / "golden"
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: the golden vectors are missing (set LT3D_SHARED_DIR)")
    return path


@pytest.fixture(scope="session")
def lt3d_binary() -> pathlib.Path:
    """The lt3d binary of the same build: $LT3D_BIN (scripts/pytest.sh sets it), else the one
    beside the extension (BUILD_DIR/apps/lt3d)."""
    binary = pathlib.Path(os.environ.get(
        "LT3D_BIN", pathlib.Path(lt3d.__file__).resolve().parents[2] / "apps" / "lt3d"))
    if not binary.exists():
        pytest.fail(f"{binary}: the lt3d binary is not built (build the target lt3d, or set LT3D_BIN)")
    return binary
