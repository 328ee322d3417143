"""MP4 and WebM through FFmpeg's libraries: what FFmpeg's demuxer reads back, and how close a frame is."""
import json
import shutil
import subprocess

import numpy as np
import pytest

from conftest import ROOT, read_png_frames, run_cli

FFPROBE, FFMPEG = shutil.which("ffprobe"), shutil.which("ffmpeg")


def _need_ffmpeg():
    assert FFPROBE and FFMPEG, "ffprobe and ffmpeg (Debian's ffmpeg, installed by scripts/setup) are missing"


def probe(path):
    """Stream and per-frame facts as FFmpeg's demuxer and decoder see them."""
    _need_ffmpeg()
    out = subprocess.run([FFPROBE, "-v", "error", "-select_streams", "v:0", "-show_streams", "-show_frames", "-of", "json",
                          str(path)], capture_output=True, text=True, check=True).stdout
    j = json.loads(out)
    return j["streams"][0], j["frames"]


def decoded(path, width, height):
    """Every frame decoded to RGB24, (frames, height, width, 3)."""
    raw = subprocess.run([FFMPEG, "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def psnr(a, b):
    mse = np.mean((a.astype(float) - b.astype(float)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def _study(tmp_path, base, output, name="s.json"):
    d = json.loads((ROOT / "studies" / base).read_text())
    d.setdefault("output", {}).update(output)
    for m in d["modalities"]:  # a NIfTI path relative to the shipped study
        if "nifti" in m["source"]:
            m["source"]["nifti"] = str((ROOT / "studies" / m["source"]["nifti"]).resolve())
    (tmp_path / name).write_text(json.dumps(d))
    return tmp_path / name


def test_an_mp4_has_the_frames_size_and_rate_asked(tmp_path):
    run_cli("render", ROOT / "studies" / "fireball.json", "--size", "160x120", "--frames", "0:5", "--video", "mp4",
            "--out", tmp_path, "--no-gif")
    stream, frames = probe(tmp_path / "animation.mp4")
    assert stream["codec_name"] == "h264" and stream["pix_fmt"] == "yuv420p"
    assert (stream["width"], stream["height"]) == (160, 120)
    assert len(frames) == 6
    starts = [float(f["best_effort_timestamp_time"]) for f in frames]
    assert np.allclose(np.diff(starts), 0.2, atol=1e-3)  # fps 5 by default


@pytest.mark.parametrize("container,codec", [("mp4", "h264"), ("webm", "vp9")])
def test_the_flagships_video_at_the_default_quality_is_close_to_its_pngs(tmp_path, container, codec):
    # The flagship at its own 512 x 512. (yuv420p halves the colour's resolution: small frames of
    # fine colour detail lose more; see the next test.)
    study = _study(tmp_path, "brain-spect-mr.json", {"video": container, "fps": 10, "gif": False})
    run_cli("render", study, "--frames", "4:7", "--out", tmp_path / "out")
    stream, frames = probe(tmp_path / "out" / f"animation.{container}")
    assert stream["codec_name"] == codec and len(frames) == 4
    starts = [float(f["best_effort_timestamp_time"]) for f in frames]
    assert np.allclose(np.diff(starts), 0.1, atol=1e-3)
    video = decoded(tmp_path / "out" / f"animation.{container}", 512, 512)
    values = [psnr(video[i], p) for i, p in enumerate(read_png_frames(tmp_path / "out", range(4, 8)))]
    print(f"\n{container} at 512x512, frames 4..7: PSNR " + ", ".join(f"{v:.1f}" for v in values) + " dB")  # pytest -s
    worst = min(values)
    assert worst >= 35.0, f"PSNR {worst:.1f} dB"


def test_true_time_shows_each_frame_for_its_real_duration(tmp_path):
    study = _study(tmp_path, "brain-spect-mr.json", {"video": "mp4", "time_true": True, "length_s": 12, "gif": False})
    run_cli("render", study, "--size", "128x128", "--out", tmp_path / "out")
    _, frames = probe(tmp_path / "out" / "animation.mp4")
    assert len(frames) == 12
    starts = np.array([float(f["best_effort_timestamp_time"]) for f in frames])
    # The SPECT's frames: durations from its BIDS sidecar (the simulator's 30, 60 and 120 s frames).
    side = json.loads((ROOT / "data" / "simulated" / "brain-spect.json").read_text())
    real = np.array(side["FrameDuration"], float)
    expect = np.concatenate([[0], np.cumsum(12.0 * real / real.sum())])[:-1]
    assert np.allclose(starts - starts[0], expect, atol=2e-3)
    length = subprocess.run([FFPROBE, "-v", "error", "-show_entries", "format=duration", "-of", "csv=p=0",
                             str(tmp_path / "out" / "animation.mp4")], capture_output=True, text=True, check=True).stdout
    assert abs(float(length) - 12.0) < 2e-3  # the video lasts the length asked


def test_chroma_444_keeps_colour_and_odd_sides_are_padded(tmp_path):
    study = _study(tmp_path, "fireball.json", {"video": "mp4", "chroma": "444", "gif": False})
    run_cli("render", study, "--size", "257x193", "--frames", "3:4", "--out", tmp_path / "a")
    stream, _ = probe(tmp_path / "a" / "animation.mp4")
    assert stream["pix_fmt"] == "yuv444p" and (stream["width"], stream["height"]) == (257, 193)
    p444 = psnr(decoded(tmp_path / "a" / "animation.mp4", 257, 193)[0], read_png_frames(tmp_path / "a", [3])[0])
    study = _study(tmp_path, "fireball.json", {"video": "mp4", "gif": False}, "t.json")
    run_cli("render", study, "--size", "257x193", "--frames", "3:4", "--out", tmp_path / "b")
    stream, _ = probe(tmp_path / "b" / "animation.mp4")
    assert stream["pix_fmt"] == "yuv420p" and (stream["width"], stream["height"]) == (258, 194)
    p420 = psnr(decoded(tmp_path / "b" / "animation.mp4", 258, 194)[0, :193, :257], read_png_frames(tmp_path / "b", [3])[0])
    print(f"\nfireball at 257x193, frame 3: PSNR 4:4:4 {p444:.1f} dB, 4:2:0 {p420:.1f} dB")  # pytest -s
    assert p444 >= 35.0 and p444 > p420 + 2  # 4:4:4 keeps the colour 4:2:0 halves
    assert p420 >= 30.0  # the padding is outside the frame: the frame itself is there


@pytest.mark.parametrize("output,message", [
    ({"video": "avi"}, "/output/video: unknown value 'avi' (expected one of: mp4, webm)"),
    ({"video": "mp4", "crf": 99}, "/output/crf"),
    ({"video": "mp4", "length_s": 10}, "/output/length_s: only with"),
    ({"video": "webm", "chroma": "422"}, "/output/chroma"),
    ({"fps": 10}, "/output/fps: a video setting without"),
    ({"video": "mp4", "fps": 0}, "/output/fps"),
])
def test_bad_video_settings_are_errors_before_rendering(tmp_path, output, message):
    study = _study(tmp_path, "fireball.json", output)
    r = run_cli("render", study, "--size", "32x32", "--out", tmp_path / "out", check=False)
    assert r.returncode == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
