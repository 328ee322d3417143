"""The example script runs as the README says; Debian's python3 imports this build after the set-up."""
import os
import subprocess
from pathlib import Path

from conftest import ROOT


def test_the_example_renders_fmri_over_mr_and_saves_a_frame(tmp_path):
    out = tmp_path / "frame.png"
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    r = subprocess.run(["/usr/bin/python3", str(ROOT / "examples" / "fmri_over_mr.py"), "--out", str(out), "--size", "96"],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "2 frames of 96x96 pixels" in r.stdout
    from PIL import Image

    assert Image.open(out).size[0] > 96  # the figure around the frame


def test_debians_python_imports_this_build_without_a_pythonpath():
    from conftest import BINARY

    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run(["/usr/bin/python3", "-c", "import tvcast; print(tvcast.__file__)"], capture_output=True, text=True,
                       env=env, cwd="/")
    assert r.returncode == 0, "scripts/setup puts build/python on /usr/bin/python3's path: " + r.stderr
    assert Path(r.stdout.strip()).resolve().parents[1] == (BINARY.parent / "python").resolve()
