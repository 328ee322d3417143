"""tvcast: ray-casting time-varying, multimodal medical volumes with frame-to-frame coherence.

    import nibabel as nib, tvcast
    pet = tvcast.Modality.from_nifti(nib.load("sub-01_pet.nii.gz"), kind="PET", name="pet")
    mr = tvcast.Modality.from_nifti(nib.load("sub-01_T1w.nii.gz"), kind="MR", name="mr")
    study = tvcast.Study.from_modalities([mr, pet], camera={"view": "left"})
    frames = study.render(method="coh-sl3")        # (frames, height, width, 4) uint8

or `tvcast.Study.load("study.json")` for a study file. Every method gives the same frames, bit for
bit, as `tvcast render` writes for the same study. Bad input raises ValueError with the message
the command line prints. See docs/python.md.
"""

from ._core import Modality, Study, __version__  # noqa: F401

__all__ = ["Modality", "Study", "__version__"]

_SECONDS = {"sec": 1.0, "msec": 1e-3, "usec": 1e-6}


def _from_nifti(image, *, kind=None, transfer_function=None, name=None, frame_times=None, frame_durations=None):
    """A modality from a nibabel image (Nifti1Image, Nifti2Image or any with dataobj and affine).

    The voxels are read in place from np.asanyarray(image.dataobj) (scaled by the header's
    scl_slope/scl_inter, as nibabel does); the affine is image.affine (RAS+). For a 4D image the
    frame times default to pixdim[4] steps in the header's time unit (seconds, ms or us). kind
    defaults to fMRI for a 4D image and MR for a 3D one.
    """
    import numpy as np

    data = np.asanyarray(image.dataobj)
    if frame_times is None and frame_durations is None and data.ndim == 4:
        step = float(image.header.get_zooms()[3]) if len(image.header.get_zooms()) > 3 else 1.0
        try:
            unit = image.header.get_xyzt_units()[1]
        except AttributeError:  # not a NIfTI header
            unit = "sec"
        step *= _SECONDS.get(unit, 1.0)
        if not step > 0:
            step = 1.0
        frame_times = [f * step for f in range(data.shape[3])]
        frame_durations = [step] * data.shape[3]
    if kind is None:
        kind = "fMRI" if data.ndim == 4 and data.shape[3] > 1 else "MR"
    if name is None:
        filename = image.get_filename() if hasattr(image, "get_filename") else None
        name = _stem(filename) if filename else kind.lower()
    return Modality.from_array(data, image.affine, kind=kind, frame_times=frame_times, frame_durations=frame_durations,
                               transfer_function=transfer_function, name=name)


def _stem(filename):
    import os

    base = os.path.basename(filename)
    for ext in (".nii.gz", ".nii", ".img", ".hdr", ".mgz"):
        if base.endswith(ext):
            return base[: -len(ext)]
    return base


def _from_modalities(modalities, *, name="study", fusion="overlay", camera=None, render=None, size=None, output=None,
                     regions=None, transforms=None, base_dir=None):
    """A study of tvcast.Modality objects, without a study file.

    modalities: a list of Modality (each under its own name; the first is drawn under the others
      in "overlay" fusion, as in a study file's list).
    camera, render, output, regions: dicts of the study JSON's sections (default: an anterior view
      fitted to the modalities, the study defaults).
    size: (width, height) in pixels.
    transforms: {modality name: a study's "transform" dict}, e.g. {"pet": {"file": "pet-to-t1.tfm"}}
      as `tvcast register` writes it (world to the modality's physical space).
    base_dir: where relative paths (transform files, atlases) resolve; default the current folder.
    """
    modalities = list(modalities)
    names = [m.name for m in modalities]
    if len(set(names)) != len(names):
        raise ValueError("modalities: two modalities share a name (give each its own name=)")
    transforms = dict(transforms or {})
    unknown = set(transforms) - set(names)
    if unknown:
        raise ValueError(f"transforms: no modality named {sorted(unknown)[0]!r} (the modalities: {names})")
    entries = []
    for m in modalities:
        e = {"name": m.name, "kind": m.kind, "source": {"array": m.name}}
        if m.transfer_function is not None:
            e["transfer_function"] = m.transfer_function
        if m.name in transforms:
            e["transform"] = transforms[m.name]
        entries.append(e)
    d = {"name": name, "modalities": entries, "fusion": fusion}
    if camera is not None:
        d["camera"] = camera
    d["render"] = dict(render or {})
    if size is not None:
        d["render"]["width"], d["render"]["height"] = int(size[0]), int(size[1])
    if output is not None:
        d["output"] = output
    if regions is not None:
        d["regions"] = regions
    return Study.from_dict(d, base_dir=base_dir, arrays={m.name: m for m in modalities})


Modality.from_nifti = staticmethod(_from_nifti)
Study.from_modalities = staticmethod(_from_modalities)
