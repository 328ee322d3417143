"""tvcast-mpi on loopback: every frame of 3 ranks equals one process's, bit for bit, for every method."""
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, run_cli

MPIRUN = shutil.which("mpirun")
MPI_BINARY = Path(os.environ.get("TVCAST_MPI_BINARY") or ROOT / "build" / "tvcast-mpi")
# Open MPI refuses root unless told (CI runs as root); the ranks share the machine's cores.
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMPI_MCA_rmaps_base_oversubscribe": "1"}
ALL = ["bf-sl1", "bf-sl2", "coh-sl1", "coh-sl2", "coh-sl3", "simul"]
OOC = ["bf-sl1", "coh-sl1", "coh-sl3", "simul"]  # the methods out of core


def mpirun(*args, ranks=3, check=True):
    assert MPIRUN and MPI_BINARY.exists(), ("the MPI tests need Open MPI's mpirun (openmpi-bin, installed by scripts/setup) "
                                           f"and {MPI_BINARY}; they are missing, so tvcast-mpi is untested")
    return subprocess.run([MPIRUN, "--oversubscribe", "-np", str(ranks), str(MPI_BINARY), *map(str, args)],
                          capture_output=True, text=True, env=ENV, check=check, timeout=600)


def exr_frames(folder):
    import OpenImageIO as oiio

    out = {}
    for f in sorted(Path(folder).glob("frame_*.exr")):
        image = oiio.ImageInput.open(str(f))
        out[f.name] = image.read_image("float").view(np.uint32)
        image.close()
    return out


def assert_same_frames(single, ranks, what):
    a, b = exr_frames(single), exr_frames(ranks)
    assert a and sorted(a) == sorted(b), what
    for name in a:
        assert np.array_equal(a[name], b[name]), f"{what}: {name}"


CASES = [("fireball.json", ALL, ["--size", "64x48", "--frames", "1:8"]),
         ("movingball-ooc.json", OOC, ["--size", "48x48"]),
         ("brain-spect-mr.json", ALL, ["--size", "64x64", "--frames", "3:9"])]


@pytest.mark.parametrize("study,methods,args", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("decompose", ["time", "image"])
def test_three_ranks_give_one_process_frames(tmp_path, study, methods, args, decompose):
    store = ["--store", tmp_path / "store"] if "ooc" in study else []
    for m in methods:
        common = [ROOT / "studies" / study, "--method", m, "--float", "--no-gif", "--threads", "1", *args, *store]
        run_cli("render", *common, "--out", tmp_path / m / "one")
        r = mpirun("render", *common, "--decompose", decompose, "--out", tmp_path / m / "ranks", "--stats",
                   tmp_path / m / "stats.json")
        assert "on 3 ranks" in r.stdout
        assert_same_frames(tmp_path / m / "one", tmp_path / m / "ranks", f"{study} {m} {decompose}")
        stats = json.loads((tmp_path / m / "stats.json").read_text())
        assert [r["rank"] for r in stats["ranks"]] == [0, 1, 2]
        assert all(r["peak_rss_bytes"] > 0 for r in stats["ranks"])
        frames = [f["frame"] for f in stats["frames"]]
        assert frames == sorted(frames) and len(frames) == len(exr_frames(tmp_path / m / "one"))


def store_files(store):
    """Every file of a store but its manifest, and the manifest without what differs between builds."""
    files = {str(f.relative_to(store)): f.read_bytes() for f in sorted(store.rglob("*")) if f.is_file()}
    manifest = json.loads(files.pop("manifest.json"))
    for key in ("build_seconds", "manifest_checksum"):
        manifest.pop(key)
    return files, manifest


def test_the_time_decomposition_gives_whole_spans_and_the_other_outputs(tmp_path):
    # The ranks build the store together (each its span), into the files one process writes.
    mpirun("render", ROOT / "studies" / "movingball-ooc.json", "--size", "48x48", "--store", tmp_path / "ranks-store",
           "--out", tmp_path / "ranks", "--stats", tmp_path / "stats.json", "--viewer")
    run_cli("render", ROOT / "studies" / "movingball-ooc.json", "--size", "48x48", "--store", tmp_path / "store",
            "--out", tmp_path / "one")
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert [(r["first_frame"], r["last_frame"]) for r in stats["ranks"]] == [(0, 3), (4, 7), (8, 11)]  # spans of 4
    assert [r["store_spans_encoded"] for r in stats["ranks"]] == [1, 1, 1]
    assert store_files(tmp_path / "ranks-store") == store_files(tmp_path / "store")
    assert not list(tmp_path.glob("ranks-store.partial-*"))
    # The GIF rank 0 makes from every rank's PNGs is the single process's, byte for byte.
    assert (tmp_path / "one" / "animation.gif").read_bytes() == (tmp_path / "ranks" / "animation.gif").read_bytes()
    assert (tmp_path / "ranks" / "index.html").exists()


def test_a_rank_that_fails_fails_the_run_naming_it_and_leaves_no_output(tmp_path):
    study = ROOT / "studies" / "movingball-ooc.json"
    run_cli("store", study, "--store", tmp_path / "store")
    for block in (tmp_path / "store" / "m0" / "s0002").iterdir():  # the last span's files: rank 2's
        data = bytearray(block.read_bytes())
        data[len(data) // 2] ^= 0xFF
        block.write_bytes(bytes(data))
    r = mpirun("render", study, "--size", "48x48", "--store", tmp_path / "store", "--out", tmp_path / "out", check=False)
    assert r.returncode != 0
    assert "tvcast-mpi: error: rank 2 (frames 8..11)" in r.stderr, r.stderr
    assert "rank 0 (" not in r.stderr and "rank 1 (" not in r.stderr  # the others did their spans
    assert not (tmp_path / "out").exists()
    # Image decomposition: every rank reads span 2 and fails there; none waits for ever at a gather.
    r = mpirun("render", study, "--size", "48x48", "--store", tmp_path / "store", "--out", tmp_path / "out",
               "--decompose", "image", check=False)
    assert r.returncode != 0
    for rank, rows in ((0, "0..15"), (1, "16..31"), (2, "32..47")):
        assert f"tvcast-mpi: error: rank {rank} (frames 0..11, rows {rows}): " in r.stderr, r.stderr
    assert "checksum mismatch" in r.stderr and not (tmp_path / "out").exists()


def test_each_rank_reads_only_its_frames_of_a_4d_nifti(tmp_path):
    # A NaN in frame 10 of 12: one process refuses the file; of 3 ranks (runs 0..3, 4..7, 8..11) only
    # rank 2 reads that frame, so only rank 2 fails on it; the file's value range is agreed by all.
    import nibabel as nib

    rng = np.random.default_rng(3)
    data = rng.uniform(0, 1000, size=(12, 10, 9, 12)).astype(np.float32)
    nib.save(nib.Nifti1Image(data, np.diag([2.0, 2.0, 2.5, 1.0])), tmp_path / "good.nii.gz")
    data[4, 5, 6, 10] = np.nan
    nib.save(nib.Nifti1Image(data, np.diag([2.0, 2.0, 2.5, 1.0])), tmp_path / "nan.nii.gz")
    for t in range(12):  # the same frames as a list of 3D files, integers (uint16) but for frame 7's floats
        frame = np.nan_to_num(data[..., t]) if t == 7 else np.round(np.nan_to_num(data[..., t]))
        nib.save(nib.Nifti1Image(frame.astype(np.float32), np.diag([2.0, 2.0, 2.5, 1.0])), tmp_path / f"f{t}.nii.gz")
    for name, file in (("good", "good"), ("nan", "nan"), ("good-ooc", "good"), ("good-ooc1", "good"), ("good-list", None)):
        source = {"nifti": f"{file}.nii.gz"} if file else {"frames": [f"f{t}.nii.gz" for t in range(12)]}
        study = {"name": name, "modalities": [{"name": "pet", "kind": "PET", "source": source}],
                 "render": {"width": 32, "height": 24}}
        if "ooc" in name:  # out of core: the ranks also encode their spans (and read the frame before)
            study["out_of_core"] = {"memory_budget": "1G", "block_bytes": "4K", "store": f"{name}-store"}
            if name == "good-ooc":
                study["out_of_core"]["span_frames"] = 3  # else one span of every frame, rank 0's
        (tmp_path / f"{name}.json").write_text(json.dumps(study))
    common = ["--float", "--no-gif", "--threads", "1", "--method", "coh-sl3", "--frames", "2:9"]
    for name in ("good", "good-ooc", "good-ooc1", "good-list"):
        run_cli("render", tmp_path / f"{name}.json", *common, "--out", tmp_path / name / "one", "--store", tmp_path / "one-store")
        mpirun("render", tmp_path / f"{name}.json", *common, "--out", tmp_path / name / "ranks")
        assert_same_frames(tmp_path / name / "one", tmp_path / name / "ranks", f"{name}: a 4D NIfTI read by windows")
    r = mpirun("render", tmp_path / "nan.json", *common[:-2], "--out", tmp_path / "nan", check=False)
    assert r.returncode != 0
    assert "tvcast-mpi: error: rank 2 (frames 8..11): " in r.stderr and "of frame 10 is NaN" in r.stderr, r.stderr
    assert "rank 0 (" not in r.stderr and "rank 1 (" not in r.stderr, r.stderr
    assert not (tmp_path / "nan").exists()


def test_a_store_folder_that_is_not_a_store_fails_the_build_naming_rank_zero_and_is_kept(tmp_path):
    (tmp_path / "store").mkdir()
    (tmp_path / "store" / "notes.txt").write_text("mine")
    r = mpirun("render", ROOT / "studies" / "movingball-ooc.json", "--size", "48x48", "--store", tmp_path / "store",
               "--out", tmp_path / "out", check=False)
    assert r.returncode != 0
    assert "tvcast-mpi: error: rank 0 (frames 0..3): building the block store: " in r.stderr, r.stderr
    assert "it is not a block store; not overwriting it" in r.stderr and "rank 1 (" not in r.stderr
    assert (tmp_path / "store" / "notes.txt").read_text() == "mine" and not (tmp_path / "out").exists()


def test_batch_spreads_studies_over_the_ranks_and_names_a_failed_one(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": "bad", "modalities": [{"kind": "PET", "source": {"nifti": "missing.nii.gz"}}]}))
    studies = [ROOT / "studies" / "fireball.json", ROOT / "studies" / "movingball.json", ROOT / "studies" / "multiball.json", bad]
    r = mpirun("batch", *studies, "--out", tmp_path / "out", "--threads", "1", "--no-gif", check=False)
    assert r.returncode != 0
    for name in ("fireball", "movingball", "multiball"):
        assert (tmp_path / "out" / name / "frame_0000.png").exists(), r.stdout + r.stderr
    assert "(study " + str(bad) + "): " in r.stderr and "missing.nii.gz" in r.stderr
    assert not (tmp_path / "out" / "bad").exists()
