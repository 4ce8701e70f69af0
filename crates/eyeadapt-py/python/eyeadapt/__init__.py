"""A human eye's view of an HDR scene: the local eye-adaptation model of Ledda, Santos and Chalmers (2004).

numpy in and out over the same Rust crates as the ``eyeadapt`` command line, so the results are the CLI's:
``read`` -> ``tonemap(image.rgb * image.scale)`` -> ``to_sdr`` gives the pixels ``eyeadapt map`` writes, and
``map_file`` / ``sequence`` run the CLI's own code in-process (the same bytes).

Arrays are H×W×3, linear Rec. 709 RGB; scene and display values in cd/m². Every call releases the GIL while it
computes and runs on all cores, or on ``threads`` threads. Bad options (and an output that exists, without
``overwrite=True``) raise ``ValueError``; a file that cannot be read or written raises ``OSError``
(``FileNotFoundError`` and the like, with ``filename``, where the system said why).
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Optional, Sequence, Union

import numpy as np

from . import _eyeadapt

__all__ = [
    "Adapter",
    "Image",
    "command",
    "map_file",
    "read",
    "sequence",
    "simulate",
    "to_hdr",
    "to_sdr",
    "tonemap",
    "validate_tvi",
]

__version__: str = _eyeadapt.__version__

Image = _eyeadapt.Image
PathLike = Union[str, "os.PathLike[str]"]

# The model's defaults: the CLI's own (`eyeadapt map --help`), read from the native module.
_DEFAULT = _eyeadapt.MODEL_DEFAULTS


def _before(value: Any) -> Any:
    """What the eye saw before: a luminance (any number, numpy's scalars too) as a float, else an H×W×3 scene."""
    if isinstance(value, (str, bytes, os.PathLike)):
        return _rgb(value, "what the eye saw before")  # a path: the TypeError that says to read it
    return float(value) if np.ndim(value) == 0 else _rgb(value, "what the eye saw before")


def _rgb(array: Any, what: str = "rgb") -> np.ndarray:
    """An H×W×3 C-contiguous float32 array of ``array`` (a copy only where needed)."""
    if isinstance(array, (str, bytes, os.PathLike)):
        raise TypeError(
            f"{what} must be an H×W×3 array of cd/m², not the path {os.fspath(array)!r}: read the file first, "
            "image = eyeadapt.read(path), and pass image.rgb * image.scale"
        )
    a = np.ascontiguousarray(array, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"{what} must be an H×W×3 array, not shape {a.shape}")
    return a


def read(
    path: PathLike,
    *,
    part: Optional[str] = None,
    view: Optional[str] = None,
    layer: Optional[str] = None,
    crop: Optional[str] = None,
    scale: Optional[float] = None,
    scene_luminance: Optional[float] = None,
    max_pixels: Optional[int] = None,
) -> Image:
    """Read an HDR file (Radiance .hdr, OpenEXR .exr, PFM, float TIFF, PQ or HLG PNG; the format is taken from its
    first bytes).

    Returns an ``Image``: ``.rgb`` (H×W×3 float32, linear Rec. 709 in file units, owned by numpy without a copy),
    ``.scale`` (cd/m² per unit, resolved as ``eyeadapt map`` resolves it: ``scale`` or ``scene_luminance`` if
    given, else the file's metadata, else Radiance's 179), ``.calibration`` (where the scale came from) and
    ``.info`` (a dict: what ``eyeadapt info --json`` says of the file).

    ``part``, ``view`` and ``layer`` choose what to read of an OpenEXR file, as ``--part``, ``--view`` and
    ``--layer`` do; ``crop`` is ``"display"`` (the default: the display window, black outside the data window) or
    ``"data"``.
    """
    kwargs: dict = {}
    if max_pixels is not None:
        kwargs["max_pixels"] = max_pixels
    return _eyeadapt.read(
        os.fspath(path),
        part=part,
        view=view,
        layer=layer,
        crop=crop,
        scale=scale,
        scene_luminance=scene_luminance,
        **kwargs,
    )


def tonemap(
    rgb: Any,
    *,
    sigma_s: float = _DEFAULT["sigma_s"],
    sigma_s_px: Optional[float] = None,
    sigma_g: float = _DEFAULT["sigma_g"],
    display_adaptation: Optional[float] = None,
    display_peak: Optional[float] = None,
    display: str = _DEFAULT["display"],
    filter: str = _DEFAULT["filter"],
    hdr: Optional[str] = None,
    fov: float = _DEFAULT["fov"],
    acuity: bool = _DEFAULT["acuity"],
    glare: bool = _DEFAULT["glare"],
    glare_age: Optional[float] = None,
    glare_pigment: Optional[float] = None,
    blue_shift: bool = _DEFAULT["blue_shift"],
    human: bool = _DEFAULT["human"],
    threads: Optional[int] = None,
    return_adaptation: bool = False,
    device: str = "auto",
) -> Any:
    """Tone map a scene in cd/m² (H×W×3) as a locally adapted eye sees it: display luminance, H×W×3 float32 cd/m².

    The static model (Eq. 1-13): local adaptation from the bilateral filter (``sigma_s`` a fraction of the larger
    side, or ``sigma_s_px`` pixels; ``sigma_g`` relative to the centre), cones and rods, the mesopic blend and the
    display's inverse response for a viewer adapted to ``display_adaptation`` cd/m² on a display of ``display_peak``
    cd/m² (default 40 and 100: an SDR display), then the display stage, ``--display``'s: ``"adapted"`` (the
    display's viewer adapted to the picture, docs/model.md §13), ``"anchored"`` (the same, its brightest 1.5% at most
    at the shoulder's knee: daylight) or ``"paper"`` (Eq. 12-13 alone). ``hdr="pq"`` or ``"hlg"`` makes it an HDR display, as ``--hdr`` does:
    default peak 1000 and viewer at 80 cd/m²; the result is still working-space (Rec. 709) display luminance, not
    limited to the peak, and ``to_hdr`` turns it into the BT.2020 PQ or HLG codes within the peak
    (``map_file(..., hdr="pq")`` writes the file). ``filter`` is ``"fast"`` (the bilateral grid) or
    ``"exact"``. Negative and NaN values count as 0.

    Beyond the paper, as ``--acuity`` and ``--fov``: ``acuity=True`` blurs away detail finer than the eye resolves at
    each pixel's adaptation luminance (Shaler 1937 as fitted by Ward Larson et al. 1997; docs/model.md §10), for an
    image spanning ``fov`` degrees horizontally (default 60; 360 for an equirectangular panorama). ``glare=True``
    adds the veil of the eye's scatter that the display cannot show (the CIE General Disability Glare equation,
    docs/model.md §11) for an eye of ``glare_age`` years (default 25) and pigmentation ``glare_pigment`` (0 very
    dark eyes, 0.5 brown, the default, 1 blue-green, 1.2 very light); ``human=True`` is ``acuity`` and ``glare``
    together. ``blue_shift=True`` draws the rods' light blue, CIE (0.25, 0.25): a depiction convention of night
    scenes, not physiology (docs/model.md §12).

    With ``return_adaptation``, returns ``(display, maps)``: ``maps`` holds ``cone`` and ``rod`` (I_A, cd/m², H×W)
    and ``mesopic`` (the mesopic factor, Eq. 11).

    ``device`` is ``map --device``'s: ``"auto"`` (a hardware GPU for a megapixel or more with options it does, else
    the CPU), ``"cpu"``, or ``"gpu"``, which refuses what the GPU path does not do (``filter="exact"``, ``acuity``,
    ``glare``, ``return_adaptation``) with a ``ValueError``. Each call opens the device (a few hundred milliseconds);
    the result agrees with the CPU's within a step of 8-bit sRGB at the 99th percentile (docs/gpu.md).
    """
    return _eyeadapt.tonemap(
        _rgb(rgb),
        sigma_s=None if sigma_s_px is not None else sigma_s,
        sigma_s_px=sigma_s_px,
        sigma_g=sigma_g,
        display_adaptation=display_adaptation,
        display_peak=display_peak,
        display=display,
        filter=filter,
        hdr=hdr,
        fov=fov,
        acuity=acuity,
        glare=glare,
        glare_age=glare_age,
        glare_pigment=glare_pigment,
        blue_shift=blue_shift,
        human=human,
        threads=threads,
        return_adaptation=return_adaptation,
        device=device,
    )


def to_sdr(
    display: Any,
    *,
    peak: float = _DEFAULT["display_peak"],
    highlights: str = _DEFAULT["highlights"],
    knee: float = _DEFAULT["knee"],
    depth: int = 8,
    threads: Optional[int] = None,
) -> np.ndarray:
    """Display luminance (H×W×3 cd/m²) to sRGB codes: H×W×3 uint8 (``depth=8``) or uint16 (``depth=16``).

    Divides by the display's ``peak``; above ``knee`` × peak, ``highlights="shoulder"`` rolls off towards white and
    ``"clip"`` clips. The codes are those ``eyeadapt map`` writes to PNG.
    """
    return _eyeadapt.to_sdr(_rgb(display, "display"), peak=peak, highlights=highlights, knee=knee, depth=depth, threads=threads)


def to_hdr(
    display: Any,
    *,
    transfer: str = "pq",
    peak: Optional[float] = None,
    highlights: str = _DEFAULT["highlights"],
    knee: float = _DEFAULT["knee"],
    threads: Optional[int] = None,
) -> np.ndarray:
    """Display luminance of an HDR display (``tonemap(..., hdr=transfer)``, H×W×3 cd/m²) to the 16-bit codes of
    ``transfer`` (``"pq"``: SMPTE ST 2084, ``"hlg"``: BT.2100 HLG), BT.2020 RGB: H×W×3 uint16, the pixels of
    ``eyeadapt map --hdr TRANSFER -o out.png``. ``peak`` is the HDR display's (default 1000 cd/m²); above ``knee`` ×
    peak the highlights roll off towards it (``highlights="clip"`` clips)."""
    return _eyeadapt.to_hdr(
        _rgb(display, "display"), transfer=transfer, peak=peak, highlights=highlights, knee=knee, threads=threads
    )


def _options(options: dict) -> list:
    """Keyword arguments as CLI options: ``sigma_s=0.03`` -> ``--sigma-s 0.03``, ``True`` a flag, lists joined by
    commas, ``None`` and ``False`` left out."""
    argv: list = []
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        if value is True:
            argv.append(flag)
        elif isinstance(value, (list, tuple)):
            argv += [flag, ",".join(str(v) for v in value)]
        else:
            argv += [flag, os.fspath(value) if isinstance(value, os.PathLike) else str(value)]
    return argv


def command(*argv: str, overwrite: bool = False, threads: Optional[int] = None) -> Union[int, str]:
    """Run one ``eyeadapt`` command line in-process, without the program's name: ``command("map", "a.exr", "-o",
    "a.png")``. Returns the number of files that failed (``map``, ``info``) or the command's summary (``sequence``,
    ``simulate``, ``validate``)."""
    head = ["--overwrite"] if overwrite else []
    return _eyeadapt.run_cli(head + [os.fspath(a) for a in argv], threads=threads)


def map_file(src: PathLike, dst: PathLike, *, overwrite: bool = False, threads: Optional[int] = None, **options: Any) -> None:
    """Do what ``eyeadapt map SRC -o DST`` does, with the same bytes: ``options`` are the CLI's options of ``map``
    (``scale=``, ``scene_luminance=``, ``layer=``, ``sigma_s=``, ``display_peak=``, ``highlights=``, ``depth=16``,
    ``quality=``, ``save_adaptation=``, ...). The output type follows ``dst``'s extension; an existing ``dst`` is
    refused unless ``overwrite``."""
    command("map", os.fspath(src), "-o", os.fspath(dst), *_options(options), overwrite=overwrite, threads=threads)


def sequence(
    inputs: Union[PathLike, Iterable[PathLike]],
    output: PathLike,
    *,
    overwrite: bool = False,
    threads: Optional[int] = None,
    **options: Any,
) -> str:
    """Do what ``eyeadapt sequence INPUTS -o OUTPUT`` does: frames (files in order, a folder, or a printf pattern)
    adapted over time, written as images (``out/frame.%04d.png``) or a video. ``options`` are the CLI's options of
    ``sequence`` (``fps=``, ``start_adapted_to=``, ``time_course=``, ...). Returns the CLI's summary."""
    paths = [inputs] if isinstance(inputs, (str, os.PathLike)) else list(inputs)
    files = [os.fspath(p) for p in paths]
    return command("sequence", *files, "-o", os.fspath(output), *_options(options), overwrite=overwrite, threads=threads)


class Adapter(_eyeadapt.Adapter):
    """The time-dependent model (Eq. 14-17) for frames of ``width`` × ``height``: each pixel's cones and rods adapt
    over time, dark adaptation slower than light adaptation.

    ``Adapter(width, height, *, time_course="paper", start_adapted_to=None, pre_adaptation_time=300, sigma_s=0.02,
    sigma_s_px=None, sigma_g=0.15, display_adaptation=40, display_peak=100, filter="fast", threads=None)``.
    ``time_course`` is ``"paper"`` or ``"fitted"``; ``start_adapted_to`` a luminance in cd/m² or an H×W×3 scene the
    eye saw for ``pre_adaptation_time`` seconds before the first frame (default: the first frame itself).
    ``no_fast_gain=True`` is ``--no-fast-gain``: the printed light adaptation (Eq. 15) alone, without the fast gain
    that keeps a frame from showing the eye more than 4 times more sensitive than adapted to its own light.

    ``process(rgb, t)``: the frame (H×W×3 cd/m²) seen at ``t`` seconds, as display luminance.
    ``pre_adapt(before, duration, t0=0)``: adapt to ``before`` for ``duration`` s ending at ``t0``.
    ``state_bytes``: the size of the per-pixel state.
    """

    def __new__(cls, width: int, height: int, **options: Any) -> "Adapter":
        if options.get("start_adapted_to") is not None:
            options["start_adapted_to"] = _before(options["start_adapted_to"])
        return super().__new__(cls, width, height, **options)

    def process(self, rgb: Any, t: float) -> np.ndarray:
        """The frame ``rgb`` (H×W×3, cd/m²) seen at time ``t`` seconds: display luminance, H×W×3 float32 cd/m²."""
        return super().process(_rgb(rgb), t)

    def pre_adapt(self, before: Any, duration: float, t0: float = 0.0) -> None:
        """Adapt to ``before`` (cd/m², or an H×W×3 scene in cd/m²) for ``duration`` seconds ending at ``t0``, when
        the light changes: the next frame, at ``t >= t0``, shows the eye ``t - t0`` seconds after the change."""
        super().pre_adapt(_before(before), duration, t0)


def simulate(
    scene: Any,
    before: Any,
    *,
    at: Sequence[float],
    before_duration: float = 300.0,
    time_course: str = "paper",
    threads: Optional[int] = None,
    **model: Any,
) -> list:
    """How ``scene`` (H×W×3 cd/m²) looks ``at`` seconds after the light changes, having seen ``before`` (a luminance
    in cd/m², or a scene) for ``before_duration`` seconds: one display frame (H×W×3 cd/m²) per time, in the order
    of ``at``. Each frame depends only on its own time since the change, as in ``eyeadapt simulate``. ``model``:
    ``tonemap``'s options (``sigma_s``, ``display_adaptation``, ``filter``, ...)."""
    return _eyeadapt.simulate(
        _rgb(scene, "scene"),
        _before(before),
        at=[float(t) for t in at],
        before_duration=before_duration,
        time_course=time_course,
        threads=threads,
        **model,
    )


def validate_tvi(*, display_adaptation: float = _DEFAULT["display_adaptation"], threads: Optional[int] = None) -> dict:
    """The paper's dark-adaptation threshold experiment (section 6.1), as ``eyeadapt validate tvi`` runs it.

    Returns a dict: the set-up (``background_cd_m2``, ``white_cd_m2``, ``white_duration_s``, ``jnd_cd_m2``),
    ``times_s``, and for each time course (``"paper"``, ``"fitted"``) ``target_cd_m2``, ``seen_s`` (NaN: never
    seen), ``increment_log10_cd_m2`` (the threshold above the background at ``times_s``; NaN before any target is
    seen) and ``phases``, the curve fitted as the literature fits dark adaptometry: ``cone_tau_s``,
    ``cone_plateau_log10``, ``break_s`` (the rod-cone break), ``s2_log10_per_min``, ``knee_s``,
    ``s3_log10_per_min``, ``final_threshold_log10``, ``final_s``, ``rms_log10``.
    """
    return _eyeadapt.validate_tvi(display_adaptation=display_adaptation, threads=threads)
