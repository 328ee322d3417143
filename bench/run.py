#!/usr/bin/python3
"""tvcast's benchmark report: runs tvcast on the shipped studies and on generated stability and
scaling scenes (one tvcast process per study and setting), then writes DIR/REPORT.md with tables
and PNG charts (matplotlib) and the raw figures as JSON and CSV.

    scripts/bench [--quick] [--out DIR]

Every figure in the report comes from the runs of this command on this machine.
"""
import argparse
import csv
import json
import os
import re
import statistics
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpi_bench import mpi_section  # noqa: E402
from report_page import write_report_page  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TVCAST = os.path.join(ROOT, "build", "tvcast")
LAYOUT_PROBE = os.path.join(ROOT, "build", "layout_probe")
METHODS = ["bf-sl1", "bf-sl2", "coh-sl1", "coh-sl2", "coh-sl3", "simul"]

# The paper's published figures (Tables 1-3), for the side-by-side columns.
PAPER_TABLE1 = {"fireball": (0.52, 0.52, 0.61), "movingball": (0.19, 0.03, 0.36), "brain-spect-mr": (0.19, 0.14, 0.49)}
PAPER_TABLE2 = {"bf-sl1": (0.31, 6.62, 7.38, 1.0), "bf-sl2": (2.53, 3.51, 4.29, 0.61), "coh-sl1": (0.31, 6.52, 2.74, 0.43),
                "coh-sl2": (2.53, 3.50, 2.20, 0.36), "coh-sl3": (0.48, 7.15, 1.85, 0.33), "simul": (0.47, 0.99, 0.99, 0.14)}
PAPER_TABLE3 = {"fireball": {"bf-sl1": 1.0, "bf-sl2": 0.61, "coh-sl1": 0.43, "coh-sl2": 0.36, "coh-sl3": 0.33, "simul": 0.14},
                "multiball": {"bf-sl1": 1.0, "coh-sl1": 0.04, "coh-sl3": 0.04, "simul": 0.03},
                "brain-spect-mr": {"bf-sl1": 1.0, "bf-sl2": 0.41, "coh-sl1": 0.71, "coh-sl2": 0.37, "coh-sl3": 0.34, "simul": 0.35}}


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(args):
    """Runs tvcast; a failure stops the report (a method whose frames differ fails its bench)."""
    t = time.time()
    p = subprocess.run([TVCAST] + args, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("scripts/bench: tvcast %s failed (%d):\n%s%s" % (" ".join(args), p.returncode, p.stdout, p.stderr))
    log("  tvcast %s  (%.1f s)" % (" ".join(os.path.relpath(a, ROOT) if a.startswith(ROOT) else a for a in args), time.time() - t))
    return p.stdout


def study_path(name):
    return os.path.join(ROOT, "studies", name + ".json")


def write_study(path, study):
    with open(path, "w") as f:
        json.dump(study, f, indent=1)
    return path


def bench(study, out, name, size=None, repeat=1):
    path = os.path.join(out, "raw", "bench-%s.json" % name)
    args = ["bench", study, "--json", path, "--repeat", str(repeat)]
    if size:
        args += ["--size", size]
    run(args)
    with open(path) as f:
        return json.load(f)


def table1(studies):
    rows = []
    for name in studies:
        text = run(["info", study_path(name)])
        for block in text.split("\n\n")[1:]:
            head = block.strip().split("\n")[0]
            m = re.search(r"Table 1: size (\S+)\s+nb (\d+)\s+nf (\d+)\s+r_sel ([\d.]+)\s+r_coh ([\d.]+)\s+r_occ ([\d.]+)", block)
            b = re.search(r"TRL bytes: (\d+) actual .*formula: (\d+) \(r_occ ([\d.]+)\)", block)
            if not m:
                continue
            rows.append({"study": name, "modality": head.split(" ")[0], "size": m.group(1), "nb": int(m.group(2)),
                         "nf": int(m.group(3)), "r_sel": float(m.group(4)), "r_coh": float(m.group(5)),
                         "r_occ": float(m.group(6)), "trl_bytes": int(b.group(1)), "paper_formula_bytes": int(b.group(2)),
                         "r_occ_formula": float(b.group(3))})
    return rows


def pareto(points):
    """Points (time, psnr) not dominated by a faster and at least as accurate one."""
    front, best = [], -1.0
    for t, q in sorted(points):
        if q > best:
            front.append((t, q))
            best = q
    return front


def stamp(fig, machine):
    """Every chart records the machine and the date."""
    fig.text(0.99, 0.01, "%s, %s cores, %s" % (machine["cpu"], machine["cores"], machine["date"]), ha="right", va="bottom",
             fontsize=6, color="0.4")


def chart_sweep(sweep, png):
    """Per method its points over the knob settings and its own Pareto curve; the overall front dashed."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    stamp(fig, sweep["machine"])
    allpts = []
    for m in METHODS:
        pts = [(p["total_s"], p["psnr_db"]) for p in sweep["points"] if p["method"] == m]
        if not pts:
            continue
        line, = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=4, alpha=0.6)
        own = pareto(pts)
        ax.plot([p[0] for p in own], [p[1] for p in own], "-", lw=1.2, color=line.get_color(), label=m)
        allpts += pts
    front = pareto(allpts)
    ax.plot([p[0] for p in front], [p[1] for p in front], "k--", lw=1.5, label="Pareto front (all)")
    ax.set_xscale("log")
    ax.set_xlabel("total animation time (s, log)")
    ax.set_ylabel("mean PSNR against the reference (dB)")
    ax.set_title("%s: speed against accuracy (%dx%d)" % (sweep["study"], sweep["width"], sweep["height"]))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return front


def chart_scaling(series, xlabel, png, title, machine, logx=False):
    fig, ax = plt.subplots(figsize=(6.5, 4))
    stamp(fig, machine)
    for m in METHODS:
        pts = [(x, r[m]) for x, r in series if m in r]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=4, label=m)
    if logx:
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("total animation time (s, log)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


MACHINE = {}


def totals(b):
    MACHINE.update(b["machine"])
    return {m["method"]: m["total_s"] for m in b["methods"]}


def fireball_variant(out, name, frames=10, size=100):
    s = json.load(open(study_path("fireball")))
    s["name"] = name
    s["modalities"][0]["source"] = {"phantom": "fireball", "size": size, "frames": frames}
    return write_study(os.path.join(out, "studies", name + ".json"), s)


def noise_study(out, name, change=1.0, dims=(48, 48, 48), spacing=(1, 1, 1), frames=8, tf=None, camera=None, render=None):
    tf = tf or {"colormap": "hot", "colormap_range": [0, 255], "empty_threshold": 1, "opacity": [[1, 0.0], [255, 0.3]]}
    s = {"name": name,
         "modalities": [{"name": "noise", "kind": "SPECT", "transfer_function": tf,
                         "source": {"phantom": "noise", "dims": list(dims), "spacing": list(spacing), "frames": frames,
                                    "change": change, "empty": 0.5, "seed": 7}}],
         "camera": camera or {"view": "oblique"},
         "render": render or {"step_mm": 0.5, "width": 400, "height": 400}}
    return write_study(os.path.join(out, "studies", name + ".json"), s)


def stability_scenes(out, quick):
    fb = json.load(open(study_path("fireball")))
    scenes = []

    def variant(name, what, edit, size=None):
        s = json.loads(json.dumps(fb))
        s["name"] = name
        s["modalities"][0]["source"]["size"] = 64
        edit(s)
        scenes.append((name, what, write_study(os.path.join(out, "studies", name + ".json"), s), size))

    scenes.append(("every-voxel-changes", "noise, every voxel redrawn at every frame (r_coh about 1)",
                   noise_study(out, "every-voxel-changes", 1.0), None))
    scenes.append(("noisy-30", "noise, 30% of the voxels redrawn per frame", noise_study(out, "noisy-30", 0.3), None))
    variant("empty-selection", "a selection no value reaches", lambda s: s["modalities"][0]["transfer_function"].update(selection=[[300, 400]]))
    variant("all-opaque", "opacity 1 for every non-empty value",
            lambda s: s["modalities"][0]["transfer_function"].update(opacity=[[1, 1.0], [255, 1.0]], selection=[[1, 255]]))
    variant("one-frame", "a single frame", lambda s: s["modalities"][0]["source"].update(frames=1))
    variant("camera-orbit", "the camera turning 10 degrees at every frame",
            lambda s: s["camera"].update(orbit_deg_per_frame=10))
    scattered = json.load(open(study_path("multiball")))
    scattered["name"] = "multiball-orbit"
    scattered.setdefault("camera", {})["orbit_deg_per_frame"] = 10
    scenes.append(("multiball-orbit", "multiball (balls scattered in two modalities), the camera turning 10 degrees at every frame",
                   write_study(os.path.join(out, "studies", "multiball-orbit.json"), scattered), None))
    variant("tf-change", "the selection and opacity changing at frame 5",
            lambda s: s["modalities"][0].update(transfer_function_changes=[
                {"frame": 5, "transfer_function": {"selection": [[120, 255]], "opacity": [[1, 0.0], [120, 0.1], [255, 0.9]]}}]))
    variant("camera-inside", "the eye at the centre of the volume",
            lambda s: s.update(camera={"eye": [1, 2, 3], "center": [30, 10, 5], "fov_deg": 90}))
    scenes.append(("one-voxel-slab", "a slab one voxel thick (64 x 64 x 1)",
                   noise_study(out, "one-voxel-slab", 0.3, dims=(64, 64, 1), camera={"view": "superior"}), None))
    scenes.append(("anisotropic", "spacing 0.3 x 0.3 x 8 mm",
                   noise_study(out, "anisotropic", 0.3, dims=(96, 96, 6), spacing=(0.3, 0.3, 8)), None))
    variant("tiny-image", "a 4 x 4 image", lambda s: None, "4x4")
    variant("huge-image", "a 1600 x 1600 image" if not quick else "a 1024 x 1024 image", lambda s: None,
            "1600x1600" if not quick else "1024x1024")
    scenes.append(("noisy-brain-spect", "the simulated SPECT with Poisson noise, over the MR",
                   study_path("brain-spect-mr-noisy"), "128x128" if quick else "256x256"))
    return scenes


def run_vtk_peer(build, export, vtk_out, threads, name):
    """VTK's peer over the frames exported to `export`, its frames into `vtk_out`; returns its peer.json."""
    t = time.time()
    p = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1920x1080x24", os.path.join(build, "vtk_peer"), export, vtk_out,
                        "--threads", str(threads)], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("scripts/bench: the VTK peer failed on %s:\n" % name + p.stdout + p.stderr)
    log("  vtk_peer %s (%.1f s)" % (name, time.time() - t))
    return json.load(open(os.path.join(vtk_out, "peer.json")))


def peer_rounds(out, build, size, threads, rounds):
    """tvcast and VTK on fireball in alternation, so that the machine's drift falls on both alike: per round
    `tvcast bench` of every method (--repeat 2, as Table 2), then VTK's peer over the frames peer_compare
    exported. Per round: {method: seconds per frame (total / frames)} and VTK's seconds per frame."""
    export = os.path.join(out, "peer", "fireball", "export")
    result = []
    for r in range(rounds):
        b = bench(study_path("fireball"), out, "peer-fireball-%d" % r, size, 2)
        ours = {m["method"]: m["total_s"] / b["frames"] for m in b["methods"]}
        peer = run_vtk_peer(build, export, os.path.join(out, "peer", "fireball", "vtk-round-%d" % r), threads, "fireball")
        result.append((ours, sum(peer["seconds"]) / len(peer["seconds"])))
    return result


def peer_compare(out, build, name, size, threads, method):
    """Exports a study, renders it with tvcast and with VTK's peer; returns VTK's seconds per frame, the
    mean absolute difference (of 255), the PSNR and the image folders."""
    import matplotlib.image as mpimg
    import numpy as np

    export, vtk_out, ours = (os.path.join(out, "peer", name, d) for d in ("export", "vtk", "tvcast"))
    for d in (export, ours):
        if os.path.isdir(d):
            subprocess.run(["rm", "-rf", d], check=True)
    # The bare frames (no annotations), as VTK's are.
    bare = json.load(open(study_path(name)))
    bare.setdefault("output", {})["annotations"] = False
    for m in bare["modalities"]:
        src = m["source"]
        if "nifti" in src and not os.path.isabs(src["nifti"]):
            src["nifti"] = os.path.normpath(os.path.join(ROOT, "studies", src["nifti"]))
    bare_study = write_study(os.path.join(out, "studies", name + "-bare.json"), bare)
    run(["export", study_path(name), "--out", export, "--size", size])
    run(["render", bare_study, "--method", method, "--out", ours, "--size", size, "--no-gif"])
    peer = run_vtk_peer(build, export, vtk_out, threads, name)
    diffs, psnrs = [], []
    for f in range(len(peer["seconds"])):
        a_img = mpimg.imread(os.path.join(vtk_out, "frame_%04d.png" % f))[..., :3].astype(float)
        b_img = mpimg.imread(os.path.join(ours, "frame_%04d.png" % f))[..., :3].astype(float)
        d = np.abs(a_img - b_img)
        if f == 0:
            mpimg.imsave(os.path.join(out, "peer", name, "difference.png"), np.clip(d * 4, 0, 1))
        diffs.append(d.mean() * 255)
        mse = (d ** 2).mean()
        psnrs.append(10 * np.log10(1 / mse) if mse > 0 else 100)
    return (peer, sum(peer["seconds"]) / len(peer["seconds"]), sum(diffs) / len(diffs), sum(psnrs) / len(psnrs))


def peers_section(out, fb_bench, rounds):
    """VTK's vtkFixedPointVolumeRayCastMapper on fireball (time per frame in rounds alternated with tvcast's,
    image difference) and on the shaded ch2bet MR (pictures side by side)."""
    log("Peers")
    build = os.path.join(ROOT, "build-peers")
    subprocess.run(["cmake", "-S", os.path.join(ROOT, "bench", "peers"), "-B", build, "-DCMAKE_BUILD_TYPE=Release"],
                   check=True, capture_output=True)
    subprocess.run(["cmake", "--build", build, "-j", "2"], check=True, capture_output=True)
    size = "%dx%d" % (fb_bench["width"], fb_bench["height"])
    peer, _, diff, psnr = peer_compare(out, build, "fireball", size, fb_bench["threads"], "simul")
    alternated = peer_rounds(out, build, size, fb_bench["threads"], rounds)
    vtk_s = statistics.median(v for _, v in alternated)
    rows = [["VTK vtkFixedPointVolumeRayCastMapper (%d threads)" % peer["threads"], "%.4f" % vtk_s, "1.00",
             ", ".join("%.4f" % v for _, v in alternated)]]
    for m in METHODS:
        per = statistics.median(ours[m] for ours, _ in alternated)
        rel = statistics.median(ours[m] / v for ours, v in alternated)
        rows.append(["tvcast " + m + " (total / frames, pre-processing included)", "%.4f" % per, "%.2f" % rel,
                     ", ".join("%.4f (%.2fx)" % (ours[m], v / ours[m]) for ours, v in alternated)])
    _, mr_vtk_s, mr_diff, mr_psnr = peer_compare(out, build, "ch2bet-mr", "512x512", fb_bench["threads"], "bf-sl1")
    mr = os.path.join("peer", "ch2bet-mr")
    return ["## Peers", "",
            "VTK 9.1 (Debian libvtk9-dev), vtkFixedPointVolumeRayCastMapper, offscreen under Xvfb, fireball at %s: the "
            "frames tvcast exports (`tvcast export`), the same transfer function tabulated on 256 values (selection and "
            "empty threshold applied), camera, step and image size; the data changed at every frame. VTK re-casts every ray "
            "of every frame." % size, "",
            "tvcast and VTK run in %d alternated rounds (`tvcast bench` of every method with `--repeat 2`, then VTK's "
            "peer; raw `raw/bench-peer-fireball-R.json`, `peer/fireball/vtk-round-R/peer.json`), so that the machine's "
            "drift falls on both alike; the table gives the medians over the rounds (relative to VTK: the median of the "
            "rounds' ratios) and each round's seconds per frame with VTK's over tvcast's in that round." % rounds, "",
            md_table(["renderer", "seconds per frame", "relative to VTK", "rounds (VTK's / tvcast's)"], rows), "",
            "Image difference, VTK against tvcast's frames (8-bit PNG): mean absolute %.2f of 255, PSNR %.1f dB (mean over "
            "frames). VTK composites its own way (fixed-point, its own sample placement and opacity correction), so the images "
            "agree in content, not bit for bit." % (diff, psnr), "",
            "### Shaded MR (ch2bet, 512x512)", "",
            "The MR preset's lighting (ambient, diffuse, specular, shininess) given to VTK (`ShadeOn`, its default "
            "headlight); VTK %.3f s per frame. VTK (left), tvcast BF-SL1 (middle), their difference x4 (right): mean "
            "absolute %.2f of 255, PSNR %.1f dB. VTK's gradients are its own (encoded normals of its own scale), so the "
            "lighting agrees in form, not in value." % (mr_vtk_s, mr_diff, mr_psnr), "",
            "![VTK](%s/vtk/frame_0000.png) ![tvcast](%s/tvcast/frame_0000.png) ![difference](%s/difference.png)" % (mr, mr, mr),
            ""]


def shading_section(out, size, repeat, rounds):
    """The cost of shading: brain-spect-mr with the MR shaded (as shipped) and unshaded, every method, benched in
    alternation for `rounds` rounds (so that the machine's drift hits both alike); per method the median cost."""
    log("Shading")
    s = json.load(open(study_path("brain-spect-mr")))
    s["name"] = "brain-spect-mr-unshaded"
    for m in s["modalities"]:
        if m["kind"] in ("MR", "CT"):
            m.setdefault("transfer_function", {})["shading"] = False
        src = m["source"]
        if "nifti" in src and not os.path.isabs(src["nifti"]):
            src["nifti"] = os.path.normpath(os.path.join(ROOT, "studies", src["nifti"]))
    plain_study = write_study(os.path.join(out, "studies", s["name"] + ".json"), s)
    lit_runs, plain_runs = [], []
    for r in range(rounds):
        lit_runs.append(bench(study_path("brain-spect-mr"), out, "brain-spect-mr-shaded-%d" % r, size, repeat))
        plain_runs.append(bench(plain_study, out, "brain-spect-mr-unshaded-%d" % r, size, repeat))

    def per_method(runs, key):
        return {m["method"]: [next(x[key] for x in b["methods"] if x["method"] == m["method"]) for b in runs]
                for m in runs[0]["methods"]}

    rows = []
    lit_next, plain_next = per_method(lit_runs, "next_frames_s"), per_method(plain_runs, "next_frames_s")
    lit_total, plain_total = per_method(lit_runs, "total_s"), per_method(plain_runs, "total_s")
    for method in lit_next:
        cost = [100 * (a / b - 1) for a, b in zip(lit_next[method], plain_next[method])]
        total = [100 * (a / b - 1) for a, b in zip(lit_total[method], plain_total[method])]
        rows.append([method, "%.4f" % statistics.median(plain_next[method]), "%.4f" % statistics.median(lit_next[method]),
                     "%+.0f%%" % statistics.median(cost), "%+.0f..%+.0f%%" % (min(cost), max(cost)),
                     "%+.0f%%" % statistics.median(total)])
    lit = lit_runs[0]
    return ["## Shading", "",
            "brain-spect-mr (%dx%d, %d frames) with its MR shaded, as shipped, and with `\"shading\": false`: `tvcast bench` "
            "of each in alternation, %d rounds (so that the machine's drift hits both alike). Next fr.: mean of the frames "
            "after the first, the median over the rounds; cost: the median of the rounds' costs, and their range; total: the "
            "animation, pre-processing (the MR's normals, once per study) included. Issue 16's target: at most +30 %%." %
            (lit["width"], lit["height"], lit["frames"], rounds), "",
            md_table(["method", "next fr. unshaded (s)", "next fr. shaded (s)", "cost", "cost, rounds", "total cost"], rows), ""]


def out_of_core_section(out, large):
    """Out-of-core benches: the CI study (many blocks, small budget) and, with --large, movingball 512^3."""
    log("Out of core")
    rows = []
    runs = [("movingball-ooc", [], None)]
    if large:
        runs.append(("movingball-512", ["--memory-budget", "2G"], None))
        runs.append(("multiball-512", [], None))
    for name, extra, size in runs:
        path = os.path.join(out, "raw", "bench-%s.json" % name)
        args = ["bench", study_path(name), "--json", path, "--repeat", "2"] + extra
        if size:
            args += ["--size", size]
        run(args)
        with open(path) as f:
            b = json.load(f)
        for m in b["methods"]:
            rows.append([name, "%dx%d, %d fr." % (b["width"], b["height"], b["frames"]),
                         "%d blocks, %d spans, %.1f MiB" % (b["store"]["blocks"], b["store"]["spans"], b["store"]["bytes"] / 2**20),
                         "%.0f MiB" % (b["memory_budget_bytes"] / 2**20), "%.0f MiB" % (b["peak_rss_bytes"] / 2**20),
                         m["method"], "%.3f" % m["total_s"], "%.3f" % m["gain"], m["blocks_read"], m["blocks_rendered"],
                         "%d / %d" % (m["blocks_skipped_opaque"], m["blocks_skipped_unchanged"]),
                         "yes" if m["identical_to_bf_sl1"] else "NO"])
    r = ["## Out of core", "",
         "`tvcast bench STUDY [--memory-budget SIZE]` from the study's block store (time spans x BON-octree blocks). Gains are "
         "relative to out-of-core BF-SL1 from the same store; each method runs twice, in two rounds of every method "
         "(BF-SL1 first, so that the machine's drift falls on all alike), and keeps its faster run (`--repeat 2`); "
         "peak RSS is the whole process's (store build included when it was built in the run). Paper (Table 3, out of core): multiball Coh-SL1 0.04, Coh-SL3 0.04, Simul 0.03." +
         ("" if large else " `scripts/bench --large` adds movingball-512 and multiball-512 under 2 GiB."), "",
         md_table(["study", "render", "store", "budget", "peak RSS", "method", "total (s)", "gain", "blocks read",
                   "rendered", "skipped opaque / unchanged", "= BF-SL1"], rows), ""]
    return r


def peak_rss_mib(args):
    """Runs tvcast in a child process of its own and returns its peak resident memory in MiB."""
    code = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:], capture_output=True); "
            "sys.exit(p.returncode) if p.returncode else print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    t = time.time()
    p = subprocess.run(["/usr/bin/python3", "-c", code, TVCAST] + args, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("scripts/bench: tvcast %s failed (%d)" % (" ".join(args), p.returncode))
    log("  tvcast %s  (%.1f s, peak RSS measured)" % (" ".join(args), time.time() - t))
    return int(p.stdout.strip()) / 1024.0


def large_in_core_section(out):
    """movingball 512^3 x 10 frames in core: the TRL build against memory bandwidth, each method's own
    pre-processing, its frames against BF-SL1's, and `tvcast render`'s peak RSS."""
    log("In core, 512^3")
    study = os.path.join(ROOT, "bench", "studies", "movingball-512-10f.json")
    rounds = 3
    b = bench(study, out, "movingball-512-10f", repeat=rounds)
    trl, vf = b["trl_s"], b["trl_voxel_frames"]
    frames_bf = None
    rows = []
    for m in b["methods"]:
        fr = m["total_s"] - m["preprocess_s"]
        frames_bf = frames_bf if frames_bf is not None else fr
        rows.append([m["method"], "%.3f" % (m["preprocess_s"] - trl), "%.3f" % fr, "%.2f" % (fr / frames_bf),
                     "%.4f" % m["next_frames_s"], "%.4f" % m["next_frames_step_s"],
                     "%.3f" % m["total_s"], "%.3f" % m["gain"], "%.2f" % m["ns_per_sample_thread"],
                     "yes" if m["identical_to_bf_sl1"] else "NO"])
    o = b["oracle"]
    rows.append(["oracle", "—", "%.3f" % o["total_s"], "%.2f" % (o["total_s"] / frames_bf), "%.4f" % o["next_frames_s"],
                 "%.4f" % o["next_frames_step_s"], "—", "—", "—", "—"])
    rss = []
    frame_bytes = 512 ** 3  # one 8-bit frame
    for method in ("bf-sl1", "coh-sl3"):
        frames = os.path.join(ROOT, "out", "bench-render-512", method)  # the frames are not kept with the report
        mib = peak_rss_mib(["render", study, "--method", method, "--out", frames, "--no-gif"])
        rss.append([method, "%.0f MiB" % mib])
    return ["## In core, movingball 512³ × 10 frames (400x400)", "",
            "`tvcast bench bench/studies/movingball-512-10f.json` (sources in memory). The TRL build, which every method "
            "pays, took %.3f s: %.2f G voxel-frames per second on %d threads; the machine reads memory at %.1f GB/s "
            "(measured in the same run, the limit of a pass that streams the frames: %.1f GB of 8-bit frames here), "
            "and its first writes to fresh memory ran at %.1f GB/s in 4 KiB pages, %.1f GB/s in 2 MiB pages (the TRL "
            "and the cell activity keep their large arrays in the latter; pre-processing that fills new arrays "
            "varies with it from run to run). "
            "Own PP: the method's pre-processing beyond the TRL. %d rounds of every method in turn, each method's "
            "best round (`--repeat %d`). Step: the part of a next frame spent bringing the data to it before any ray "
            "is cast (the coherent methods' TRL cursors and cell activity; brute force and the oracle decode the "
            "frame); it follows the data's changes, not the image. The oracle casts exactly the changed rays, "
            "without pre-processing." % (trl, vf / trl * 1e-9 if trl > 0 else 0, b["threads"],
                                       b["read_bandwidth_GBps"], vf * 1e-9,
                                       b["first_touch_GBps"]["small_pages"], b["first_touch_GBps"]["huge_pages"],
                                       rounds, rounds), "",
            md_table(["method", "own PP (s)", "frames (s)", "frames / BF-SL1's", "next fr. (s)", "of it step (s)",
                      "total (s)", "gain", "ns/sample/thread", "= BF-SL1"], rows), "",
            "Peak resident memory of `tvcast render` on this study (frames of %.0f MiB each):" % (frame_bytes / 2**20), "",
            md_table(["method", "peak RSS"], rss), ""]


def layout_section(out):
    """The bricked voxel layout against the linear one (bench/layout/layout_probe.cpp): the kernel's
    sampling steps over the same rays of a 512^3 uint8 volume in each layout."""
    log("Voxel layout probe")
    t = time.time()
    p = subprocess.run([LAYOUT_PROBE, "--size", "512", "--image", "512", "--threads", "2"], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("scripts/bench: layout_probe failed (%d): %s" % (p.returncode, p.stderr.strip()))
    log("  layout_probe --size 512 --image 512 --threads 2  (%.1f s)" % (time.time() - t))
    with open(os.path.join(out, "raw", "layout-probe.txt"), "w") as f:
        f.write(p.stdout)
    lines = p.stdout.splitlines()
    rows, linear = [], {}
    for line in lines[2:]:
        view, rest = line[:18].strip(), line[18:].split()
        layout, spr, ns, checksum = " ".join(rest[:-3]), rest[-3], float(rest[-2]), rest[-1]
        if layout == "linear":
            linear[view] = (ns, checksum)
        base, same = linear[view]
        rows.append([view, layout, spr, "%.2f" % ns, "%.2f" % (ns / base), "yes" if checksum == same else "NO"])
    return ["## Voxel layout: bricks against the linear grid", "",
            "`build/layout_probe --size 512 --image 512 --threads 2` (%s): the sampling kernel's steps (locate, "
            "trilinear interpolation from 32-bit gathers of voxel pairs, the classifier's interpolated table) over "
            "the same rays, 16x16 tiles of them as tvcast schedules, of a 512³ uint8 volume stored linearly (x "
            "fastest, as tvcast keeps its frames) or in bricks of B³ cells with a one-voxel apron (every cell's "
            "corners in one brick; 2.0x (4³) and 1.5x (8³) the bytes). Best of 3 rounds; time / linear's below 1: "
            "faster than the linear layout on that view." % lines[0].split(": ", 1)[1], "",
            md_table(["view", "layout", "samples/ray", "ns/sample/thread", "time / linear's", "same values"], rows), ""]


def study_frames(out, benches):
    """A middle frame of each benched study at 256 x 256 (frames/NAME/frame_NNNN.png), for the page."""
    frames = []
    for name, b in benches.items():
        f = b["frames"] // 2
        folder = os.path.join(out, "frames", name)
        run(["render", study_path(name), "--size", "256x256", "--frames", "%d:%d" % (f, f), "--no-gif", "--out", folder])
        for other in os.listdir(folder):  # the page shows the frame; a study's video and viewer are not kept
            if other != "frame_%04d.png" % f:
                os.remove(os.path.join(folder, other))
        frames.append((name, os.path.relpath(os.path.join(folder, "frame_%04d.png" % f), out),
                       "%s, frame %d of %d" % (name, f + 1, b["frames"])))
    return frames


def md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller images and fewer settings (about 3 minutes)")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench"), help="report folder (out/bench)")
    ap.add_argument("--peers", action="store_true", help="also build and run the VTK peer (bench/peers)")
    ap.add_argument("--sweep-charts", action="store_true", help="only redraw the speed-accuracy charts from DIR/raw")
    ap.add_argument("--out-of-core-only", action="store_true",
                    help="only the out-of-core benches, written to DIR/OUT_OF_CORE.md")
    ap.add_argument("--shading-only", action="store_true",
                    help="only the cost of shading (alternated rounds on brain-spect-mr), written to DIR/SHADING.md")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of the shading cost and of the VTK peer's fireball timing (3)")
    ap.add_argument("--large", action="store_true",
                    help="also the out-of-core movingball-512 and multiball-512 under 2 GiB (about a minute, three more to build their stores)")
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    if a.sweep_charts:
        for name in ("fireball", "brain-spect-mr", "brain-spect-mr-noisy"):
            chart_sweep(json.load(open(os.path.join(out, "raw", "sweep-%s.json" % name))),
                        os.path.join(out, "charts", "speed-accuracy-%s.png" % name))
        return
    for d in ("raw", "studies", "charts"):
        os.makedirs(os.path.join(out, d), exist_ok=True)
    t0 = time.time()
    if a.out_of_core_only:
        section = out_of_core_section(out, a.large)
        with open(os.path.join(out, "raw", "bench-movingball-ooc.json")) as f:
            machine = json.load(f)["machine"]
        r = ["# tvcast out-of-core benchmark", "", "Made by `scripts/bench --out-of-core-only%s --out DIR` on %s (%s cores), %s, "
             "in %.0f s." % (" --large" if a.large else "", machine["cpu"], machine["cores"], machine["date"], time.time() - t0),
             ""] + section
        with open(os.path.join(out, "OUT_OF_CORE.md"), "w") as f:
            f.write("\n".join(r))
        log("wrote %s (%.0f s)" % (os.path.join(out, "OUT_OF_CORE.md"), time.time() - t0))
        return
    if a.shading_only:
        r = ["# tvcast shading cost", "", "Made by `scripts/bench --shading-only --rounds %d --out DIR` (%s)." %
             (a.rounds, time.strftime("%Y-%m-%d"))] + [""] + shading_section(out, None, 2, a.rounds)
        with open(os.path.join(out, "SHADING.md"), "w") as f:
            f.write("\n".join(r))
        log("wrote %s (%.0f s)" % (os.path.join(out, "SHADING.md"), time.time() - t0))
        return
    quick = a.quick
    size = "400x400" if quick else None  # the studies' own 800x800 / 512x512 in the full run
    repeat = 1 if quick else 2

    log("Table 1")
    t1 = table1(["fireball", "movingball", "multiball", "brain-spect-mr", "fmri-over-mr"])

    log("Tables 2 and 3, ray accounting, oracle")
    gains = {}
    benches = {}
    for name in ["fireball", "movingball", "multiball", "brain-spect-mr", "brain-spect-mr-noisy", "brain-spect-left-hemisphere"]:
        if quick and name in ("movingball", "brain-spect-left-hemisphere"):
            continue
        benches[name] = bench(study_path(name), out, name, size, repeat)
        gains[name] = {m["method"]: m["gain"] for m in benches[name]["methods"]}

    shading = shading_section(out, size, repeat, 1 if quick else a.rounds)

    log("Speed against accuracy")
    sweeps = {}
    for name in ["fireball", "brain-spect-mr", "brain-spect-mr-noisy"]:
        path = os.path.join(out, "raw", "sweep-%s.json" % name)
        args = ["bench", study_path(name), "--sweep", "--json", path]
        if quick:
            args += ["--quick", "--size", "200x200"]
        run(args)
        sweeps[name] = json.load(open(path))
    fronts = {n: chart_sweep(s, os.path.join(out, "charts", "speed-accuracy-%s.png" % n)) for n, s in sweeps.items()}

    log("Stability")
    stability = []
    for name, what, path, sz in stability_scenes(out, quick):
        b = bench(path, out, "stability-" + name, sz if sz else ("200x200" if quick else None))
        bf = b["methods"][0]["total_s"]
        stability.append((name, what, {m["method"]: (m["total_s"] / bf, m["identical_to_bf_sl1"]) for m in b["methods"]}))

    log("Scaling")
    scaling = {}
    sizes = [100, 200, 400] if quick else [200, 400, 800, 1600]
    scaling["image"] = [(s, totals(bench(study_path("fireball"), out, "scale-image-%d" % s, "%dx%d" % (s, s)))) for s in sizes]
    frames = [5, 10, 20] if quick else [5, 10, 20, 40]
    scaling["frames"] = [(f, totals(bench(fireball_variant(out, "fireball-%df" % f, frames=f), out, "scale-frames-%d" % f,
                                          "200x200" if quick else "400x400"))) for f in frames]
    vols = [32, 64, 96] if quick else [64, 128, 256, 512]
    mb = json.load(open(study_path("movingball")))
    series = []
    for n in vols:
        s = json.loads(json.dumps(mb))
        s["name"] = "movingball-%d" % n
        s["modalities"][0]["source"] = {"phantom": "movingball", "size": n, "frames": 10}
        series.append((n, totals(bench(write_study(os.path.join(out, "studies", s["name"] + ".json"), s), out,
                                       "scale-volume-%d" % n, "200x200" if quick else "400x400"))))
    scaling["volume"] = series
    changes = [0.01, 0.1, 1.0] if quick else [0.01, 0.03, 0.1, 0.3, 1.0]
    scaling["r_coh"] = [(c, totals(bench(noise_study(out, "noise-%g" % c, c), out, "scale-change-%g" % c,
                                         "200x200" if quick else None))) for c in changes]
    chart_scaling(scaling["image"], "image side (pixels)", os.path.join(out, "charts", "scaling-image.png"), "fireball: image size", MACHINE, True)
    chart_scaling(scaling["frames"], "frames", os.path.join(out, "charts", "scaling-frames.png"), "fireball: frame count", MACHINE, True)
    chart_scaling(scaling["volume"], "movingball side (voxels)", os.path.join(out, "charts", "scaling-volume.png"), "movingball: volume size", MACHINE, True)
    chart_scaling(scaling["r_coh"], "share of voxels redrawn per frame", os.path.join(out, "charts", "scaling-coherence.png"),
                  "noise: temporal coherence", MACHINE, True)

    # ---- the report ----
    fb = benches["fireball"]
    machine = fb["machine"]
    r = ["# tvcast benchmark report", "",
         "Machine: %s, %s cores; date %s; %s threads. Command: `scripts/bench%s`; %.0f s in all. "
         "Every figure below comes from this run; times vary by about 30%% on this shared VM, ratios less."
         % (machine["cpu"], machine["cores"], machine["date"], fb["threads"], " --quick" if quick else "", time.time() - t0), ""]
    r += ["## Table 1 — datasets", "",
          "r_sel, r_coh and r_occ as the paper defines them; TRL bytes: this layout's actual bytes and the paper's "
          "Occup(TRL) formula. Paper columns: the paper's dataset of the same kind (Fireball, Movingball 512³, SPECT of MR-SPECT).", "",
          md_table(["study", "modality", "size", "nb", "nf", "r_sel", "r_coh", "r_occ", "TRL bytes", "formula bytes",
                    "paper r_sel / r_coh / r_occ"],
                   [[x["study"], x["modality"], x["size"], x["nb"], x["nf"], "%.2f" % x["r_sel"], "%.2f" % x["r_coh"],
                     "%.2f" % x["r_occ"], x["trl_bytes"], x["paper_formula_bytes"],
                     " / ".join("%.2f" % v for v in PAPER_TABLE1[x["study"]]) if x["study"] in PAPER_TABLE1 else "—"]
                    for x in t1]), ""]
    r += ["## Table 2 — fireball (%dx%d, %d frames)" % (fb["width"], fb["height"], fb["frames"]), "",
          "ns/sample: the frames' time times the threads over the samples taken, per thread (the sampling kernel's "
          "speed, and for the coherent methods their per-ray and per-sample bookkeeping too); SIMD target %s." %
          fb["machine"].get("simd", "?"), "",
          md_table(["method", "PP (s)", "first fr. (s)", "next fr. (s)", "gain", "ns/sample", "paper PP / first / next",
                    "paper gain"],
                   [[m["method"], "%.3f" % m["preprocess_s"], "%.4f" % m["first_frame_s"], "%.4f" % m["next_frames_s"],
                     "%.3f" % m["gain"], "%.2f" % m.get("ns_per_sample_thread", 0.0),
                     " / ".join("%.2f" % v for v in PAPER_TABLE2[m["method"]][:3]),
                     "%.2f" % PAPER_TABLE2[m["method"]][3]] for m in fb["methods"]]), ""]
    r += ["## Table 3 — gain per method per dataset (total animation time relative to BF-SL1)", "",
          md_table(["method"] + list(gains) + ["paper fireball", "paper multiball", "paper MR-SPECT"],
                   [[m] + ["%.3f" % gains[n].get(m, float("nan")) for n in gains] +
                    [("%.2f" % PAPER_TABLE3[p][m]) if m in PAPER_TABLE3[p] else "—" for p in ("fireball", "multiball", "brain-spect-mr")]
                    for m in METHODS]), ""]
    r += ["## Ray accounting and the oracle", "",
          "Over the frames after the first: rays recast (share of all pixels), the prediction's precision (of the rays "
          "recast, the share whose pixel changed in BF-SL1's frames) and recall (of the changed pixels, the share recast: "
          "1 for an exact method). The paper skips 60–88 % of the rays. The oracle casts the first frame in full and then "
          "exactly the changed rays over their BF-SL2 intervals, without pre-processing: a lower bound. "
          "`x oracle`: total time over the oracle's.", ""]
    rows = []
    for n, b in benches.items():
        for m in b["methods"]:
            rows.append([n, m["method"], "%.1f%%" % (100 * (1 - m["recast_share"])), "%.1f%%" % (100 * m["recast_share"]),
                         "%.1f%%" % (100 * m["precision"]), "%.3f" % m["recall"], "%.2f" % m["vs_oracle"],
                         "yes" if m["identical_to_bf_sl1"] else "NO"])
    r += [md_table(["study", "method", "skipped", "recast", "precision", "recall", "x oracle", "= BF-SL1"], rows), ""]
    r += [md_table(["study", "oracle total (s)", "changed pixels per frame"],
                   [[n, "%.3f" % b["oracle"]["total_s"], "%.1f%%" % (100 * b["oracle"]["changed_share"])] for n, b in benches.items()]), ""]
    r += shading
    r += ["## Speed against accuracy", "",
          "Reference: BF-SL1 on the raw frames (no TRL), step 1/8 of the finest voxel spacing, no early termination, trilinear. "
          "Knobs, one at a time around each study's settings: step, early-termination opacity, interpolation, image size "
          "(rendered smaller, compared after nearest-pixel enlargement), the jitter of the sample lattice and the lossy TRL's "
          "epsilon (changes of at most epsilon times the value range are not coded; new here, the paper has none). At one setting "
          "every method gives the same frames (checked), so the methods differ in time only. Dashed: the Pareto front. "
          "Structured: the share of the error's energy left in its 8x8-pixel block means (noise averages out, bands and "
          "rings do not). brain-spect-mr's MR is shaded (the MR preset), so its jitter figures are those of a lit surface.", ""]
    for n, s in sweeps.items():
        r += ["### %s (%dx%d)" % (n, s["width"], s["height"]), "", "![%s](charts/speed-accuracy-%s.png)" % (n, n), ""]
        rows = []
        for p in s["points"]:
            if p["method"] in ("bf-sl1", "coh-sl3", "simul"):
                rows.append([p["knob"], p["value"], p["method"], "%.3f" % p["total_s"], "%.2f" % p["psnr_db"],
                             "%.2f" % p["min_psnr_db"], "%.4f" % p["ssim"], "%.3f" % p.get("structured_error", 0.0),
                             "%.3f" % p["max_abs"]])
        r += [md_table(["knob", "value", "method", "total (s)", "PSNR (dB)", "min PSNR", "SSIM", "structured", "max abs"],
                       rows), ""]
        errors = os.path.join("raw", "%s-errors" % s["study"])
        if all(os.path.exists(os.path.join(out, errors, "error-jitter-%s.png" % j)) for j in ("off", "on")):
            r += ["BF-SL1's error against the reference at the first frame (8x), the lattice at t = k step (left) and "
                  "jittered per pixel (right):", "",
                  "![jitter off](%s/error-jitter-off.png) ![jitter on](%s/error-jitter-on.png)" % (errors, errors), ""]
        r += ["Pareto front (time s, PSNR dB): " + ", ".join("(%.3f, %.2f)" % p for p in fronts[n]), ""]
    r += ["## Stability where methods fail", "",
          "Each scene with every method: `=` the frames equal BF-SL1's bit for bit; the figure is the total time relative to "
          "BF-SL1. Where the coherent methods cannot win they fall back to plain casts (a prediction that leaves at least 95 % "
          "of the rays due is not repeated for a while; Simul casts every frame in full when 95 % of its spans split at the "
          "second frame). Bold: more than 1.1x brute force.", ""]
    rows = []
    for name, what, res in stability:
        row = [name, what]
        for m in METHODS:
            ratio, same = res[m]
            cell = "%.2f" % ratio
            row.append(("**%s**" % cell if ratio > 1.1 else cell) + (" =" if same else " DIFFERS"))
        rows.append(row)
    r += [md_table(["scene", "what"] + METHODS, rows), "",
          "A camera or transfer function that changes cuts the animation into runs of frames with one view; each run has its "
          "own renderer (and pre-processing), and a run of one frame is cast as brute force casts it — nothing is left to "
          "predict — by one renderer kept across such runs; for the TRL methods it casts each ray only in the box of the bricks "
          "active at that frame and, in the tiles where that pays, between its first and last run of samples that may meet "
          "one. The TRL methods keep their cell activity per transfer function across runs.", ""]
    r += ["## Scaling", "",
          "![image size](charts/scaling-image.png) ![frames](charts/scaling-frames.png)", "",
          "![volume size](charts/scaling-volume.png) ![coherence](charts/scaling-coherence.png)", ""]
    for key, label in (("image", "image side"), ("frames", "frames"), ("volume", "movingball side"), ("r_coh", "voxels redrawn per frame")):
        r += [md_table([label] + METHODS, [[x] + ["%.3f" % t.get(m, float("nan")) for m in METHODS] for x, t in scaling[key]]), ""]
    if a.large:
        r += large_in_core_section(out)
        r += layout_section(out)
    r += out_of_core_section(out, a.large)
    r += mpi_section(os.path.join(out, "mpi"), a.large)
    r += peers_section(out, benches["fireball"], 1 if quick else a.rounds) if a.peers else [
        "## Peers", "", "Not measured in this run: `scripts/bench --peers` builds and runs the VTK harness (`bench/peers/`).", ""]
    with open(os.path.join(out, "REPORT.md"), "w") as f:
        f.write("\n".join(r))
    write_report_page(out, "\n".join(r), study_frames(out, benches))
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["study", "method", "preprocess_s", "first_frame_s", "next_frames_s", "total_s", "gain", "recast_share",
                    "precision", "recall", "vs_oracle", "identical"])
        for n, b in benches.items():
            for m in b["methods"]:
                w.writerow([n, m["method"], m["preprocess_s"], m["first_frame_s"], m["next_frames_s"], m["total_s"], m["gain"],
                            m["recast_share"], m["precision"], m["recall"], m["vs_oracle"], m["identical_to_bf_sl1"]])
    with open(os.path.join(out, "raw", "stability.json"), "w") as f:
        json.dump([{"scene": n, "what": w, "ratios": {m: v[0] for m, v in res.items()},
                    "identical": {m: v[1] for m, v in res.items()}} for n, w, res in stability], f, indent=1)
    with open(os.path.join(out, "raw", "scaling.json"), "w") as f:
        json.dump(scaling, f, indent=1)
    log("wrote %s (%.0f s)" % (os.path.join(out, "REPORT.md"), time.time() - t0))


if __name__ == "__main__":
    main()
