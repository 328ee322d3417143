"""The same frames from Python as from `tvcast render`, bit for bit, for every method."""
import numpy as np
import pytest

from conftest import ROOT, read_png_frames, run_cli


@pytest.mark.parametrize("study,method,size,frames", [
    ("fireball.json", "coh-sl3", (96, 80), (0, 3)),
    ("brain-spect-mr.json", "coh-sl3", (96, 96), (4, 6)),
    ("movingball-ooc.json", "coh-sl1", (64, 64), (0, 2)),
])
def test_frames_equal_the_cli_pngs(tvcast, tmp_path, study, method, size, frames):
    path = ROOT / "studies" / study
    run_cli("render", path, "--method", method, "--size", f"{size[0]}x{size[1]}", "--frames", f"{frames[0]}:{frames[1]}",
            "--out", tmp_path / "cli", "--no-gif", "--store", tmp_path / "store")
    s = tvcast.Study.load(path)
    d = _json(path)
    if "out_of_core" in d:  # the store the CLI built, not one beside the study's output
        d["out_of_core"]["store"] = str(tmp_path / "store")
        s = tvcast.Study.from_dict(d, base_dir=path.parent)
    got = s.render(method=method, size=size, frames=range(frames[0], frames[1] + 1))
    assert got.shape == (frames[1] - frames[0] + 1, size[1], size[0], 4) and got.dtype == np.uint8
    pngs = read_png_frames(tmp_path / "cli", range(frames[0], frames[1] + 1))
    for i in range(got.shape[0]):
        assert np.array_equal(got[i, ..., :3], pngs[i]), f"frame {frames[0] + i} differs from the CLI's"
    assert (got[..., 3] == 255).all()


def test_float_frames_equal_the_cli_exr_frames(tvcast, tmp_path):
    import OpenImageIO as oiio

    path = ROOT / "studies" / "brain-spect-mr.json"
    run_cli("render", path, "--size", "64x64", "--frames", "5:6", "--float", "--out", tmp_path, "--no-gif")
    got = tvcast.Study.load(path).render(size=(64, 64), frames=range(5, 7), dtype=np.float32)
    for i, f in enumerate((5, 6)):
        exr = oiio.ImageInput.open(str(tmp_path / f"frame_{f:04d}.exr"))
        pixels = exr.read_image("float")
        exr.close()
        assert pixels.shape == (64, 64, 4)
        assert np.array_equal(got[i].view(np.uint32), pixels.view(np.uint32)), f"frame {f}"


def _json(path):
    import json

    return json.loads(path.read_text())


def test_every_method_and_thread_count_gives_the_same_frames(tvcast):
    s = tvcast.Study.load(ROOT / "studies" / "fireball.json")
    ref = s.render(method="bf-sl1", size=(64, 64), frames=range(0, 4), dtype=np.float32, threads=1)
    assert ref.dtype == np.float32 and ref[..., 3].max() > 0.5
    for method in ("bf-sl2", "coh-sl1", "coh-sl2", "coh-sl3", "simul"):
        got = s.render(method=method, size=(64, 64), frames=range(0, 4), dtype=np.float32, threads=2)
        assert np.array_equal(got.view(np.uint32), ref.view(np.uint32)), method


def test_float_frames_are_the_premultiplied_composite_of_the_uint8_ones(tvcast):
    s = tvcast.Study.load(ROOT / "studies" / "fireball.json")
    f = s.render(size=(48, 48), frames=2, dtype="float32")[0]
    u = s.render(size=(48, 48), frames=2, annotations=False)[0]
    assert (f[..., :3] <= f[..., 3:4] + 1e-6).all()  # premultiplied: colour never above opacity
    # Over a black background the PNG's colour is the premultiplied colour, rounded.
    assert np.abs(u[..., :3].astype(float) - 255 * np.clip(f[..., :3], 0, 1)).max() <= 1.0


def test_progress_is_called_after_every_frame_and_its_error_stops_the_render(tvcast):
    s = tvcast.Study.load(ROOT / "studies" / "fireball.json")
    seen = []
    s.render(size=(32, 32), frames=range(0, 3), progress=lambda done, total: seen.append((done, total)))
    assert seen == [(1, 3), (2, 3), (3, 3)]

    def stop(done, total):
        raise KeyboardInterrupt("stop")

    with pytest.raises(KeyboardInterrupt):
        s.render(size=(32, 32), frames=range(0, 3), progress=stop)


def test_frames_accept_an_int_a_negative_int_and_a_range(tvcast):
    s = tvcast.Study.load(ROOT / "studies" / "fireball.json")
    last = s.render(size=(24, 24), frames=-1)
    same = s.render(size=(24, 24), frames=s.frame_count - 1)
    assert np.array_equal(last, same)
    assert s.render(size=(24, 24), frames=range(2, 5)).shape[0] == 3
    with pytest.raises(ValueError, match="outside the study's frames"):
        s.render(size=(24, 24), frames=s.frame_count)
    with pytest.raises(ValueError, match="step 1"):
        s.render(size=(24, 24), frames=range(0, 4, 2))
    with pytest.raises(TypeError):
        s.render(size=(24, 24), frames="all")


def test_the_gil_is_released_while_rendering(tvcast):
    import threading
    import time

    s = tvcast.Study.load(ROOT / "studies" / "fireball.json")
    done = threading.Event()
    worker = threading.Thread(target=lambda: (s.render(size=(200, 200), frames=range(0, 6), method="bf-sl1"), done.set()))
    ticks = 0
    start = time.monotonic()
    worker.start()
    while not done.is_set():
        ticks += 1  # runs only while the render does not hold the GIL
        time.sleep(0.001)
    worker.join()
    elapsed = time.monotonic() - start
    assert elapsed > 0.05 and ticks > 0.3 * elapsed / 0.0011  # held, this loop would not advance at all
