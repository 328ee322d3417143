"""Shared fixtures of the Python tests: the CLI binary, the repository, and frames read back."""
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(os.environ.get("TVCAST_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = Path(os.environ.get("TVCAST_BINARY", ROOT / "build" / "tvcast"))
EXAMPLE4D = Path("/usr/lib/python3/dist-packages/nibabel/tests/data/example4d.nii.gz")
CH2BET = Path("/usr/share/mricron/templates/ch2bet.nii.gz")


def run_cli(*args, check=True):
    """Runs the tvcast binary; returns the CompletedProcess (text output)."""
    return subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True, check=check)


def read_png_frames(folder, frames):
    """frame_NNNN.png for each of `frames` as one (frames, height, width, 3) uint8 array."""
    from PIL import Image

    return np.stack([np.asarray(Image.open(Path(folder) / f"frame_{i:04d}.png").convert("RGB")) for i in frames])


@pytest.fixture(scope="session")
def tvcast():
    import tvcast as module

    return module
