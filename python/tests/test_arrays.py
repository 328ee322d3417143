"""Modalities made from numpy arrays and nibabel images, rendered without a study file."""
import json

import nibabel as nib
import numpy as np
import pytest

from conftest import CH2BET, EXAMPLE4D, read_png_frames, run_cli

MARKER_TF = {"colormap": "grey", "empty_threshold": 100, "opacity": [[100, 0.0], [250, 1.0]]}


def test_a_nibabel_4d_image_renders_without_a_study_file(tvcast):
    img = nib.load(EXAMPLE4D)
    m = tvcast.Modality.from_nifti(img)
    assert m.kind == "fMRI" and m.shape == (128, 96, 24, 2) and m.name == "example4d"
    assert m.frame_times == [0.0, 2000.0]  # pixdim[4] in the header's unit
    frames = tvcast.Study.from_modalities([m], size=(80, 64)).render(annotations=False)
    assert frames.shape == (2, 64, 80, 4)
    assert (frames[..., :3].max(axis=-1) > 0).mean() > 0.02  # the head is drawn
    assert not np.array_equal(frames[0], frames[1])  # and it changes


def test_a_nibabel_image_gives_the_frames_the_cli_gives_for_its_file(tvcast, tmp_path):
    study = {"name": "ex4d", "modalities": [{"name": "example4d", "kind": "fMRI", "source": {"nifti": str(EXAMPLE4D)}}],
             "render": {"width": 64, "height": 64}}
    (tmp_path / "s.json").write_text(json.dumps(study))
    run_cli("render", tmp_path / "s.json", "--out", tmp_path / "out", "--no-gif")
    cli = read_png_frames(tmp_path / "out", range(2))
    got = tvcast.Study.from_modalities([tvcast.Modality.from_nifti(nib.load(EXAMPLE4D))], name="ex4d",
                                       size=(64, 64)).render()[..., :3]
    # nibabel's affine and ITK's geometry of the same header agree to float rounding (~1e-7 mm),
    # so a sample on a cell's edge may fall on the other side: at most a step of one level.
    print(f"\nnibabel against ITK, example4d at 64x64: {100 * (got == cli).mean():.3f} % of the values equal, "
          f"largest difference {np.abs(got.astype(int) - cli).max()}")  # pytest -s
    assert np.abs(got.astype(int) - cli).max() <= 1
    assert (got == cli).mean() > 0.999


def _marker(shape=(20, 20, 20)):
    d = np.zeros(shape, np.uint8)
    d[2:18, 2:18, 2:18] = 40
    d[15:19, 15:19, 15:19] = 250  # the marker: the corner of highest i, j, k
    return d


@pytest.mark.parametrize("view,expect_left,expect_top", [("anterior", True, True), ("posterior", False, True)])
def test_a_marker_at_a_ras_corner_lands_where_the_cli_puts_it(tvcast, tmp_path, view, expect_left, expect_top):
    affine = np.diag([2.0, 2.0, 2.0, 1.0])
    affine[:3, 3] = -19.0  # RAS+: index i to the Right, j Anterior, k Superior
    nib.save(nib.Nifti1Image(_marker(), affine), tmp_path / "marker.nii.gz")
    spec = {"name": "marker", "camera": {"view": view}, "render": {"width": 64, "height": 64},
            "output": {"annotations": False},
            "modalities": [{"name": "m", "kind": "MR", "source": {"nifti": "marker.nii.gz"}, "transfer_function": MARKER_TF}]}
    (tmp_path / "marker.json").write_text(json.dumps(spec))
    run_cli("render", tmp_path / "marker.json", "--out", tmp_path / "out", "--no-gif")
    cli = read_png_frames(tmp_path / "out", [0])[0]
    m = tvcast.Modality.from_array(_marker(), affine, kind="MR", name="m", transfer_function=MARKER_TF)
    got = tvcast.Study.from_modalities([m], camera={"view": view}, size=(64, 64), output={"annotations": False}).render()[0]
    assert np.array_equal(got[..., :3], cli)
    ys, xs = np.nonzero(got[..., 0] > 30)
    assert len(xs) > 0
    # Seen from the front the patient's right is on the viewer's left; superior is up.
    assert (xs.mean() < 32) == expect_left and (ys.mean() < 32) == expect_top


def test_strides_and_types_do_not_change_the_frames(tvcast):
    affine = np.diag([2.0, 2.0, 2.0, 1.0])
    ref = tvcast.Study.from_modalities([tvcast.Modality.from_array(_marker(), affine, kind="MR", name="m")],
                                       size=(48, 48)).render()
    for data in (np.asfortranarray(_marker()), np.ascontiguousarray(_marker()), _marker().astype(np.int16),
                 _marker().astype(np.float64), _marker()[::1, ::1, ::1].copy(order="K")):
        m = tvcast.Modality.from_array(data, affine, kind="MR", name="m")
        got = tvcast.Study.from_modalities([m], size=(48, 48)).render()
        assert np.array_equal(got, ref), data.dtype
    assert tvcast.Modality.from_array(_marker().astype(np.int16), affine).voxel_type == "uint16"
    assert tvcast.Modality.from_array(_marker().astype(np.float64) - 1, affine).voxel_type == "float32"


def test_a_study_dict_fuses_an_array_over_a_file(tvcast):
    mr = tvcast.Modality.from_nifti(nib.load(CH2BET), kind="MR", name="mr")
    spect = np.zeros((40, 40, 40, 3), np.float32)
    for t in range(3):
        spect[10:30, 10:30, 10 + 5 * t:20 + 5 * t, t] = 1000.0
    affine = np.diag([4.0, 4.0, 4.0, 1.0])
    affine[:3, 3] = [-80, -110, -60]
    pet = tvcast.Modality.from_array(spect, affine, kind="PET", name="pet", frame_times=[0, 60, 120])
    study = tvcast.Study.from_modalities([mr, pet], size=(64, 64), camera={"view": "left"})
    a = study.render(method="coh-sl3")
    b = study.render(method="bf-sl1")
    assert a.shape == (3, 64, 64, 4) and np.array_equal(a, b)
    assert study.info()["modalities"][1]["frame_times"][2]["start_s"] == 120


@pytest.mark.parametrize("data,affine,match", [
    (np.zeros((4, 4)), np.eye(4), "3D .* or 4D"),
    (np.zeros((2, 2, 2, 2, 2)), np.eye(4), "3D .* or 4D"),
    (np.full((4, 4, 4), np.nan, np.float32), np.eye(4), "not a finite float32"),
    (np.array([[[np.inf]]]), np.eye(4), "not a finite float32"),
    (np.array([[[1e300]]]), np.eye(4), "not a finite float32"),
    (np.zeros((4, 4, 4)), np.diag([1.0, 1.0, 0.0, 1.0]), "cannot place voxels"),
    (np.zeros((4, 4, 4)), np.full((4, 4), np.nan), "not finite"),
    (np.zeros((4, 4, 4)), np.eye(3), "4x4"),
    (np.zeros((4, 4, 4)), np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1.0]]), "last row"),
    (np.zeros((4, 4, 4), dtype=np.complex64), np.eye(4), "dtype"),
    (np.zeros((0, 4, 4)), np.eye(4), "axis x"),
])
def test_bad_arrays_raise_value_error(tvcast, data, affine, match):
    with pytest.raises(ValueError, match=match):
        tvcast.Modality.from_array(data, affine)


def test_bad_frame_times_and_kinds_raise_value_error(tvcast):
    data = np.zeros((4, 4, 4, 3), np.uint8)
    with pytest.raises(ValueError, match="3 times for 3 frames|2 times for 3 frames"):
        tvcast.Modality.from_array(data, np.eye(4), frame_times=[0, 1])
    with pytest.raises(ValueError, match="comes before"):
        tvcast.Modality.from_array(data, np.eye(4), frame_times=[0, 2, 1])
    with pytest.raises(ValueError, match="positive finite duration"):
        tvcast.Modality.from_array(data, np.eye(4), frame_times=[0, 1, 2], frame_durations=[1, 0, 1])
    with pytest.raises(ValueError, match="unknown modality kind"):
        tvcast.Modality.from_array(data, np.eye(4), kind="XRAY")
