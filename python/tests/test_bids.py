"""tvcast study --bids: studies written from BIDS datasets the tests make, which then render."""
import json
import shutil

import nibabel as nib
import numpy as np
import pytest

from conftest import CH2BET, EXAMPLE4D, ROOT, read_png_frames, run_cli

PET = ROOT / "data" / "simulated" / "brain-pet.nii.gz"  # made by the set-up (tvcast simulate pet)


def _description(root, name="test dataset"):
    root.mkdir(parents=True, exist_ok=True)
    (root / "dataset_description.json").write_text(json.dumps({"Name": name, "BIDSVersion": "1.8.0"}))


def _pet_sidecar():
    side = json.loads(PET.with_name("brain-pet.json").read_text())
    return {"FrameTimesStart": side["FrameTimesStart"], "FrameDuration": side["FrameDuration"], "Units": "Bq/mL",
            "TracerName": "FDG (simulated)"}


def _pet_dataset(root, sessions=None):
    """sub-01's simulated PET and ch2bet as its T1w, in one session or in each of `sessions`."""
    _description(root)
    for ses in sessions or [None]:
        base = root / "sub-01" / (f"ses-{ses}" if ses else "")
        prefix = "sub-01" + (f"_ses-{ses}" if ses else "")
        (base / "pet").mkdir(parents=True)
        (base / "anat").mkdir(parents=True)
        shutil.copy(PET, base / "pet" / f"{prefix}_pet.nii.gz")
        (base / "pet" / f"{prefix}_pet.json").write_text(json.dumps(_pet_sidecar()))
        shutil.copy(CH2BET, base / "anat" / f"{prefix}_T1w.nii.gz")
    return root


def _render(study, out, frames="0:1"):
    run_cli("render", study, "--size", "96x96", "--frames", frames, "--out", out, "--no-gif")
    return read_png_frames(out, range(int(frames.split(":")[0]), int(frames.split(":")[1]) + 1))


def _listing(root):
    return sorted((p.relative_to(root), p.stat().st_mtime_ns) for p in root.rglob("*"))


def test_a_pet_dataset_gives_a_registered_study_that_renders(tmp_path):
    ds = _pet_dataset(tmp_path / "ds")
    before = _listing(ds)
    r = run_cli("study", "--bids", ds, "--subject", "01", "-o", tmp_path / "s" / "pet.json", check=False)
    assert r.returncode == 0, r.stderr
    assert _listing(ds) == before  # the dataset is only read
    study = json.loads((tmp_path / "s" / "pet.json").read_text())
    anat, pet = study["modalities"]
    assert anat["kind"] == "MR" and anat["source"]["nifti"].endswith("sub-01_T1w.nii.gz")
    assert pet["kind"] == "PET" and pet["source"]["frame_times_s"] == _pet_sidecar()["FrameTimesStart"]
    assert pet["source"]["units"] == "Bq/mL"
    assert (tmp_path / "s" / pet["transform"]["file"]).exists()
    frames = _render(tmp_path / "s" / "pet.json", tmp_path / "out", "10:11")
    assert (frames.max(axis=-1) > 60).mean() > 0.1  # the head and its uptake are drawn
    info = run_cli("info", tmp_path / "s" / "pet.json").stdout
    assert "frame 1: start 10.000 s, duration 10.000 s" in info


def test_two_sessions_are_listed_and_one_is_chosen(tmp_path):
    ds = _pet_dataset(tmp_path / "ds", sessions=["1", "2"])
    r = run_cli("study", "--bids", ds, "--subject", "sub-01", "-o", tmp_path / "s.json", check=False)
    assert r.returncode == 1
    assert "2 PET images match; choose with --session" in r.stderr
    assert "sub-01/ses-1/pet/sub-01_ses-1_pet.nii.gz" in r.stderr and "sub-01/ses-2/pet/sub-01_ses-2_pet.nii.gz" in r.stderr
    assert not (tmp_path / "s.json").exists()
    r = run_cli("study", "--bids", ds, "--subject", "01", "--session", "2", "--register", "none", "-o", tmp_path / "s.json",
                check=False)
    assert r.returncode == 0, r.stderr
    study = json.loads((tmp_path / "s.json").read_text())
    assert "ses-2" in study["modalities"][0]["source"]["nifti"] and "ses-2" in study["modalities"][1]["source"]["nifti"]
    assert "transform" not in study["modalities"][1]
    assert _render(tmp_path / "s.json", tmp_path / "out").shape == (2, 96, 96, 3)


def test_a_func_dataset_takes_the_repetition_time_of_an_inherited_sidecar(tmp_path):
    ds = tmp_path / "ds"
    _description(ds)
    (ds / "sub-01" / "func").mkdir(parents=True)
    (ds / "sub-01" / "anat").mkdir(parents=True)
    img = nib.load(EXAMPLE4D)
    nib.save(nib.Nifti1Image(np.asanyarray(img.dataobj), img.affine, img.header),
             ds / "sub-01" / "func" / "sub-01_task-rest_bold.nii.gz")
    (ds / "task-rest_bold.json").write_text(json.dumps({"RepetitionTime": 2.5, "TaskName": "rest"}))  # top level: inherited
    shutil.copy(CH2BET, ds / "sub-01" / "anat" / "sub-01_T1w.nii.gz")
    r = run_cli("study", "--bids", ds, "--subject", "01", "--task", "rest", "-o", tmp_path / "bold.json", check=False)
    assert r.returncode == 0, r.stderr
    bold = json.loads((tmp_path / "bold.json").read_text())["modalities"][1]
    assert bold["kind"] == "fMRI" and bold["source"]["frame_times_s"] == [0.0, 2.5]
    assert bold["source"]["frame_durations_s"] == [2.5, 2.5]
    frames = _render(tmp_path / "bold.json", tmp_path / "out")
    assert (frames.max(axis=-1) > 30).mean() > 0.05


@pytest.mark.parametrize("make,args,message", [
    (lambda d: d.mkdir(), [], "not a BIDS dataset: it has no dataset_description.json"),
    (lambda d: (d.mkdir(), (d / "dataset_description.json").write_text('{"Name": "x"}')), [], "/BIDSVersion: missing"),
    (lambda d: _description(d), [], "no subject sub-01 (the dataset has: none)"),
    (lambda d: _pet_dataset(d), ["--modality", "func"], "no BOLD"),
    (lambda d: _pet_dataset(d), ["--anat", "T2w"], "no anat/*_T2w.nii[.gz] image of sub-01"),
])
def test_what_is_not_there_is_an_error_naming_it(tmp_path, make, args, message):
    ds = tmp_path / "ds"
    make(ds)
    r = run_cli("study", "--bids", ds, "--subject", "01", *args, "-o", tmp_path / "s.json", check=False)
    assert r.returncode == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "s.json").exists()


def test_a_pet_sidecar_without_frame_times_is_an_error_naming_it(tmp_path):
    ds = _pet_dataset(tmp_path / "ds")
    side = ds / "sub-01" / "pet" / "sub-01_pet.json"
    side.write_text(json.dumps({"Units": "Bq/mL"}))
    r = run_cli("study", "--bids", ds, "--subject", "01", "--register", "none", "-o", tmp_path / "s.json", check=False)
    assert r.returncode == 1
    assert f"{side}: /FrameTimesStart: missing" in r.stderr
