#!/usr/bin/python3
"""A 4D NIfTI (nibabel's example4d fMRI) rendered over the Colin27 MR (ch2bet), without a study file.

Run after `scripts/setup` (which builds the module, installs it for /usr/bin/python3 and registers
example4d onto ch2bet):

    /usr/bin/python3 examples/fmri_over_mr.py [--out fmri-over-mr.png]

It loads both images with nibabel, makes a tvcast study of them in memory, renders every frame
with Coh-SL3 and shows one with matplotlib (saved to --out when there is no display).
"""
import argparse
import os
from pathlib import Path

import matplotlib
import nibabel as nib

import tvcast

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE4D = "/usr/lib/python3/dist-packages/nibabel/tests/data/example4d.nii.gz"
CH2BET = "/usr/share/mricron/templates/ch2bet.nii.gz"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fmri-over-mr.png", help="where to save the frame shown")
    parser.add_argument("--size", type=int, default=384, help="image side in pixels")
    args = parser.parse_args()

    mr = tvcast.Modality.from_nifti(nib.load(CH2BET), kind="MR", name="mr", transfer_function={
        "colormap": "grey", "empty_threshold": 20, "opacity": [[20, 0.0], [60, 0.01], [133, 0.04]]})
    fmri = tvcast.Modality.from_nifti(nib.load(EXAMPLE4D), kind="fMRI", name="fmri", transfer_function={
        "colormap": "hot", "colormap_range": [600, 1162], "empty_threshold": 300,
        "opacity": [[720, 0.2], [1162, 0.9]], "selection": [[720, 65535]]})
    # The fMRI's registration onto the MR, as `tvcast register` wrote it during the set-up.
    transform = ROOT / "data" / "registration" / "example4d-to-ch2bet.tfm"
    study = tvcast.Study.from_modalities(
        [mr, fmri], name="fmri-over-mr", size=(args.size, args.size),
        camera={"view": "left", "distance_mm": 450}, transforms={"fmri": {"file": str(transform)}})

    frames = study.render(method="coh-sl3", progress=lambda done, total: print(f"frame {done}/{total}"))
    print(f"{frames.shape[0]} frames of {frames.shape[2]}x{frames.shape[1]} pixels")

    if not os.environ.get("DISPLAY"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.imshow(frames[-1])
    ax.set_axis_off()
    ax.set_title(f"{study.name}: frame {frames.shape[0]} of {frames.shape[0]}")
    fig.savefig(args.out, dpi=100, bbox_inches="tight")
    print(f"saved {args.out}")
    if os.environ.get("DISPLAY"):
        plt.show()


if __name__ == "__main__":
    main()
