"""The report's "Many machines" section: tvcast-mpi's time decomposition on this machine (1 process x 2
threads against 2 ranks x 1 thread) and a model, from those measurements, of a whole-body dynamic PET
on 1 to 64 nodes.

    /usr/bin/python3 bench/mpi_bench.py [--large] [--out DIR]     (scripts/bench runs it too)
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TVCAST = os.path.join(ROOT, "build", "tvcast")
TVCAST_MPI = os.path.join(ROOT, "build", "tvcast-mpi")
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}

# The model's machine: nodes of 16 cores, a shared filesystem of this aggregate read bandwidth and
# a link per node of this bandwidth (stated, not measured here).
NODE_CORES = 16
SHARED_FS_GBPS = 2.0
NODE_LINK_GBPS = 1.25  # 10 GbE
# The whole-body dynamic PET of the issue: 440 x 440 x 640 float voxels, 60 frames, 512 x 512 pixels.
WHOLE_BODY = {"voxels": 440 * 440 * 640, "frames": 60, "pixels": 512 * 512}


def timed(cmd):
    """Wall seconds of a command, and its peak RSS (MiB) as the kernel counts the largest child."""
    code = ("import resource, subprocess, sys, time; t = time.time(); p = subprocess.run(sys.argv[1:], capture_output=True, "
            "text=True); w = time.time() - t; sys.stderr.write(p.stderr); "
            "sys.exit(p.returncode) if p.returncode else print(w, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    p = subprocess.run(["/usr/bin/python3", "-c", code] + cmd, capture_output=True, text=True, env=ENV)
    if p.returncode != 0:
        sys.exit("bench/mpi_bench.py: %s failed:\n%s" % (" ".join(cmd), p.stderr))
    wall, rss = p.stdout.split()
    print("  %s  (%.1f s)" % (" ".join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd), float(wall)),
          file=sys.stderr, flush=True)
    return float(wall), int(rss) / 1024.0


def measure(study, out, extra=()):
    """One process with 2 threads, then 2 ranks with 1 thread each (time decomposition)."""
    os.makedirs(out, exist_ok=True)
    one_stats, two_stats = os.path.join(out, "one.json"), os.path.join(out, "two.json")
    base = [study, "--no-gif"] + list(extra)
    wall1, rss1 = timed([TVCAST, "render"] + base + ["--threads", "2", "--stats", one_stats, "--out", os.path.join(out, "one")])
    wall2, _ = timed(["mpirun", "--oversubscribe", "-np", "2", TVCAST_MPI, "render"] + base +
                     ["--threads", "1", "--stats", two_stats, "--out", os.path.join(out, "two")])
    with open(one_stats) as f:
        one = json.load(f)
    with open(two_stats) as f:
        two = json.load(f)
    for frames in ("one", "two"):  # the frames are not the point here: the folders tvcast just wrote go
        shutil.rmtree(os.path.join(out, frames))
    return {"one": {"wall_s": wall1, "rss_mib": rss1, "stats": one}, "two": {"wall_s": wall2, "stats": two}}


def rank_rows(name, m):
    """Table rows: the single process, then each rank."""
    one, two = m["one"], m["two"]
    rows = [[name, "1 x 2 threads", "0..%d" % (len(one["stats"]["frames"]) - 1), "%.3f" % one["stats"]["preprocess_s"],
             "%.3f" % sum(f["seconds"] for f in one["stats"]["frames"]), "%.2f" % one["wall_s"], "%.0f" % one["rss_mib"]]]
    for r in two["stats"]["ranks"]:
        rows.append([name, "rank %d of 2 x 1 thread" % r["rank"], "%d..%d" % (r["first_frame"], r["last_frame"]),
                     "%.3f" % r["preprocess_s"], "%.3f" % sum(f["seconds"] for f in r["frames"]),
                     "%.2f" % two["wall_s"] if r["rank"] == 0 else "", "%.0f" % (r["peak_rss_bytes"] / 2**20)])
    return rows


def model(m, name):
    """Whole-body PET on N nodes of 16 cores. Measured here: the kernel's nanoseconds per sample and thread
    (`name`, 1 process x 2 threads). Stated: the PET is dense and changes almost everywhere at every frame, so
    every frame is cast in full (no coherence to exploit) and its store holds 4 bytes per voxel-frame (noisy
    floats barely compress); a ray crosses 440 voxels at one sample each, 60 % of the rays meet the body."""
    one = m["one"]["stats"]
    threads = one["threads"]
    ns = sum(f["seconds"] for f in one["frames"]) * threads / max(sum(f["samples"] for f in one["frames"]), 1) * 1e9
    wb = WHOLE_BODY
    samples = wb["pixels"] * 0.6 * 440  # per frame
    store = 4.0 * wb["voxels"] * wb["frames"]
    rows = []
    for nodes in (1, 2, 4, 16, 64):
        run = -(-wb["frames"] // nodes)  # frames of the longest rank's run (one rank per node)
        compute = run * samples * ns * 1e-9 / NODE_CORES
        io = store / min(SHARED_FS_GBPS * 1e9, nodes * NODE_LINK_GBPS * 1e9)
        gather = run * wb["pixels"] * 16 / (NODE_LINK_GBPS * 1e9)  # the image decomposition's, per rank
        limit = "runs of one frame" if run == 1 and compute > io else ("shared filesystem" if nodes * NODE_LINK_GBPS > SHARED_FS_GBPS
                                                                      else "node link") if io > compute else "compute"
        rows.append([nodes, nodes * NODE_CORES, run, "%.2f" % compute, "%.1f" % io, "%.2f" % gather, "%.1f" % (compute + io), limit])
    text = ("Model: the whole-body dynamic PET (440 x 440 x 640 float voxels, 60 frames, 512 x 512 pixels) out of core on "
            "nodes of %d cores, one rank per node, time decomposition, a shared filesystem of %.1f GB/s in all and %.2f GB/s "
            "per node (stated, not measured). Measured: %.2f ns per sample and thread (%s above). Stated: the PET changes "
            "almost everywhere at every frame, so every frame is cast in full (%.1e samples: 60 %% of the rays, 440 samples "
            "each) and its store is 4 bytes per voxel-frame (%.1f GB), read once in all. Where it stops scaling: the "
            "last column says what bounds each row (the reads through one node's link or the shared filesystem, the "
            "compute, or runs of one frame); the run's first frames cost nothing extra here (every frame is cast in "
            "full), and the image decomposition's gather is 16 bytes a pixel per frame to rank 0." %
            (NODE_CORES, SHARED_FS_GBPS, NODE_LINK_GBPS, ns, name, samples, store / 1e9))
    return text, rows


def md_table(header, rows):
    out = ["| " + " | ".join(str(h) for h in header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def simulated_pet_study():
    """A simulated dynamic PET of 160^3 float voxels x 24 frames (4D NIfTI, about 390 MB as floats; made once
    in out/bench-data/), in core: each rank reads only its frames of the file."""
    folder = os.path.join(ROOT, "out", "bench-data")
    os.makedirs(folder, exist_ok=True)
    nifti = os.path.join(folder, "pet-160.nii.gz")
    if not os.path.exists(nifti):
        subprocess.run([TVCAST, "simulate", "pet", "--size", "160", "--frames", "24", "--out", nifti], check=True,
                       capture_output=True)
    study = os.path.join(folder, "pet-160.json")
    with open(os.path.join(ROOT, "studies", "brain-pet-mip.json")) as f:
        s = json.load(f)
    s["name"] = "pet-160"
    s["modalities"][0]["source"] = {"nifti": nifti}
    s["camera"] = {"view": "anterior", "fov_deg": 18}
    s["render"].update({"compositing": "emission", "width": 256, "height": 256})
    with open(study, "w") as f:
        json.dump(s, f, indent=1)
    return study


def mpi_section(out, large):
    """The report's lines for "Many machines"."""
    os.makedirs(out, exist_ok=True)
    runs = [("fireball", os.path.join(ROOT, "studies", "fireball.json"), [], None),
            ("PET 160^3 x 24 (4D NIfTI)", simulated_pet_study(), [], None)]
    if large:
        store = os.path.join(ROOT, "out", "movingball-512", "store")
        runs.append(("movingball-512 (out of core)", os.path.join(ROOT, "studies", "movingball-512.json"),
                     ["--store", store], store))
    rows, measured = [], {}
    for name, study, extra, _ in runs:
        measured[name] = measure(study, os.path.join(out, name.split()[0]), extra)
        rows += rank_rows(name, measured[name])
    with open(os.path.join(out, "mpi.json"), "w") as f:
        json.dump(measured, f, indent=1)
    r = ["## Many machines", "",
         "`tvcast render STUDY --threads 2` against `mpirun -np 2 tvcast-mpi render STUDY --threads 1` (time decomposition: "
         "each rank its run of frames, out of core whole spans) on this machine's 2 cores; every rank's frames are the single "
         "process's, bit for bit (`python/tests/test_mpi.py`). The simulated PET (`tvcast simulate pet --size 160 --frames 24`) "
         "is a 4D NIfTI file of which each rank reads only its frames (and its share for the value range), so its peak RSS "
         "is about half the single process's. Wall: the whole command (loading, MPI start-up, writing the "
         "PNGs); render: the frames' seconds; peak RSS per rank.", "",
         md_table(["study", "processes", "frames", "pre-processing (s)", "render (s)", "wall (s)", "peak RSS (MiB)"], rows), ""]
    text, mrows = model(measured["fireball"], "fireball")
    r += [text, "", md_table(["nodes", "cores", "frames per rank", "compute (s)", "read (s)", "gather per rank (s)",
                              "total (s)", "limit"], mrows), ""]
    return r


def main():
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("--large", action="store_true", help="also movingball-512 out of core, and the model")
    a.add_argument("--out", default=os.path.join(ROOT, "out", "bench-mpi"))
    args = a.parse_args()
    lines = mpi_section(args.out, args.large)
    with open(os.path.join(args.out, "MPI.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
