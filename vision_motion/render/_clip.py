"""Clips: checked parameters (:class:`ClipParams`), a plan (simulated walker or recorded motion), sidecars, files.

:func:`plan_clip` simulates the walker for a :class:`ClipParams`,
:func:`plan_motion_clip` takes recorded 3-D motion; :func:`write_clip` renders
a plan and writes ``clip.mp4``, ``clip.json`` (every parameter, the label, the
software version) and ``clip.truth.npz``, atomically. Seen exactly from the
side at eye level (azimuth 0, elevation 0) the far shoulder stays behind the
near one all the time, which :func:`write_clip` warns about; a camera about 10
degrees above separates them.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._io import load_npz, save_npz
from .._log import get_logger
from .._outputs import replace_together
from .._validation import check_array, check_choice, check_number, check_output_path, fail
from ..markers import MARKER_COLORS_BGR, MARKER_INDEX, MARKER_NAMES, N_MARKERS
from ._motion import (AZIMUTH_RANGE_DEG, ELEVATION_RANGE_DEG, NOISE_MAX, VISIBLE_THRESHOLD, RenderTruth, _check_size,
                      render_motion)
from ._scene import MARKER_RADIUS_PX, _layout

log = get_logger("vision_motion.render")

PROJECTIONS: tuple[str, ...] = ("parallel", "perspective")
"""Projection models of :func:`render_clip`."""

DIRECTION_RANGE_DEG: tuple[float, float] = (-60.0, 60.0)
"""Supported walking direction (perspective), degrees (0 = across the view, + = toward the camera)."""

FPS_RANGE: tuple[float, float] = (1.0, 240.0)
CYCLES_RANGE: tuple[float, float] = (0.25, 30.0)
PERSPECTIVE_FILL: float = 0.6
"""Perspective projection: ``fill`` passed to :func:`vision_motion.camera.frame_camera`."""

TRACKABLE_FRACTION: float = 0.5
"""A marker seen in fewer frames than this share cannot be tracked reliably (a warning is logged)."""

TRUTH_KEYS: tuple[str, ...] = ("points2d", "visible", "visible_fraction", "depth", "marker_radius_px", "joints3d",
                               "fps", "frame_size")
"""Arrays every ``clip.truth.npz`` has (walker clips also have ``phase``)."""

WALKER_ONLY: tuple[str, ...] = ("march_degree", "cycles", "fps", "walker_seed", "start_phase")
"""Fields of :class:`ClipParams` that apply to the synthetic walker only (recorded motion keeps their defaults)."""

_I = MARKER_INDEX


# --------------------------------------------------------------------------- parameters

@dataclass(frozen=True)
class ClipParams:
    """The parameters of a clip, as given (:func:`check_clip_params` returns them checked and normalised).

    Attributes
    ----------
    style : {"walk", "run", "limp", "march"} or None
        Locomotion style of the walker; recorded motion: the label written
        to the sidecar, if known.
    march_degree : float in [0, 1], optional
        Style ``"march"`` only (default 1.0, a goose-step; 0 is walking).
    direction : float, optional
        Heading in degrees, perspective only (0 = across the view, + = toward
        the camera), within :data:`DIRECTION_RANGE_DEG`. ``None``: 0 for the
        walker; recorded motion keeps its recorded heading (a value turns the
        whole clip so that its mean travel heads that way; turns within the
        clip are kept).
    azimuth : float
        Camera turned to see the walker partly from the front (degrees),
        parallel only, within :data:`AZIMUTH_RANGE_DEG`.
    elevation : float
        Camera above (+) or below (-), degrees, within :data:`ELEVATION_RANGE_DEG`.
    projection : {"parallel", "perspective"} or None
        ``"parallel"`` (the default for the walker): the paper's simulated
        data, walking on the spot at a fixed image scale. ``"perspective"``
        (always for recorded motion): walking along ``direction``, so the
        image size changes over time.
    cycles : float
        Gait cycles in the clip.
    fps : float
        Frames per second (recorded motion keeps its own).
    size : (int, int)
        Frame ``(width, height)`` in pixels (even, for mp4 video).
    noise : float
        Gaussian sensor noise sigma in 8-bit levels.
    seed : int
        Seeds the background texture and the noise.
    background : bool
        Textured background (else plain grey).
    walker_seed : int, optional
        A seeded member of the walker population (body proportions, cadence,
        stride); ``None`` = the canonical walker.
    start_phase : float in [0, 1)
        Gait phase of the first frame.
    """

    style: str | None = None
    march_degree: float | None = None
    direction: float | None = None
    azimuth: float = 0.0
    elevation: float = 0.0
    projection: str | None = None
    cycles: float = 3.0
    fps: float = 30.0
    size: tuple[int, int] = (640, 480)
    noise: float = 0.0
    seed: int = 0
    background: bool = True
    walker_seed: int | None = None
    start_phase: float = 0.0


def _as_params(params: ClipParams | str | None, fields: Mapping[str, Any], *, first: str = "style") -> ClipParams:
    """A :class:`ClipParams`, or one built from keyword arguments (``params`` then is the ``first`` field)."""
    if isinstance(params, ClipParams):
        if fields:
            raise TypeError(f"pass a ClipParams or keyword arguments, not both (got {sorted(fields)})")
        return params
    return ClipParams(**({first: params} if params is not None else {}), **fields)


def _direction(value: Any) -> float:
    return check_number(value, "direction", low=DIRECTION_RANGE_DEG[0], high=DIRECTION_RANGE_DEG[1])


def _elevation(value: Any) -> float:
    return check_number(value, "elevation", low=ELEVATION_RANGE_DEG[0], high=ELEVATION_RANGE_DEG[1])


def _check_even_size(size: tuple[int, int], param: str) -> tuple[int, int]:
    """MPEG-4 video needs an even width and height (the codec would crop a pixel silently)."""
    w, h = size
    if w % 2 or h % 2:
        raise fail(param, "an even width and height for mp4 video", f"{w}x{h}", f"Use e.g. {w + w % 2}x{h + h % 2}.")
    return size


def check_video_size(value: Any, param: str = "size") -> tuple[int, int]:
    """Check a frame ``(width, height)`` for mp4 video: within :data:`SIZE_RANGE`, even (the codec would crop a pixel)."""
    return _check_even_size(_check_size(value, param), param)


def _video_size(value: Any) -> tuple[int, int]:
    return check_video_size(value, "size")


def _noise(value: Any) -> float:
    return check_number(value, "noise", low=0.0, high=NOISE_MAX, fix="Give the noise sigma in 8-bit levels, e.g. 2.")


def _seed(value: Any) -> int:
    return check_number(value, "seed", low=0, integer=True, fix="Use a non-negative whole number.")


def _background(value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise fail("background", "True or False", repr(value))
    return bool(value)


def check_clip_params(params: ClipParams) -> ClipParams:
    """Validate the parameters of a walker clip (:func:`plan_clip`) and return them normalised.

    ``march_degree=None`` becomes 1.0 for ``"march"`` and 0.0 otherwise,
    ``direction=None`` 0 and ``projection=None`` ``"parallel"``.

    Raises
    ------
    InputError
        Unknown style or projection, march degree outside [0, 1] or given for
        another style, angles outside the supported ranges (or an angle that
        the projection does not use), non-positive fps, size, cycles.
    """
    from ..walker import STYLES

    p = params
    style = check_choice(p.style, "style", STYLES)
    projection = check_choice("parallel" if p.projection is None else p.projection, "projection", PROJECTIONS)
    march_degree = p.march_degree
    if march_degree is None:
        march_degree = 1.0 if style == "march" else 0.0
    elif style != "march":
        if march_degree != 0:
            raise fail("march_degree", "no march degree for style " + repr(style), march_degree,
                       "The march degree applies to style 'march' only; drop it or use style 'march'.")
    march_degree = check_number(march_degree, "march_degree", low=0.0, high=1.0,
                                fix="0 is walking, 0.5 medium marching, 1 a goose-step.")
    direction = _direction(0.0 if p.direction is None else p.direction)
    azimuth = check_number(p.azimuth, "azimuth", low=AZIMUTH_RANGE_DEG[0], high=AZIMUTH_RANGE_DEG[1])
    elevation = _elevation(p.elevation)
    if projection == "parallel" and direction != 0:
        raise fail("direction", "0 with the parallel projection (the walker walks on the spot)", direction,
                   "Turn a parallel view with the azimuth, or walk along a direction in the perspective projection.")
    if projection == "perspective" and azimuth != 0:
        raise fail("azimuth", "0 with the perspective projection", azimuth,
                   "Turn the walk toward the camera with the direction.")
    cycles = check_number(p.cycles, "cycles", low=CYCLES_RANGE[0], high=CYCLES_RANGE[1])
    fps = check_number(p.fps, "fps", low=FPS_RANGE[0], high=FPS_RANGE[1], fix="Use a frame rate such as 25 or 30.")
    size = _video_size(p.size)
    noise = _noise(p.noise)
    seed = _seed(p.seed)
    walker_seed = p.walker_seed
    if walker_seed is not None:
        walker_seed = check_number(walker_seed, "walker_seed", low=0, integer=True,
                                   fix="Use a non-negative whole number, or None for the canonical walker.")
    start_phase = check_number(p.start_phase, "start_phase", low=0.0, high=1.0, high_inclusive=False)
    background = _background(p.background)
    return ClipParams(style=style, march_degree=march_degree, direction=direction, azimuth=azimuth,
                      elevation=elevation, projection=projection, cycles=cycles, fps=fps, size=size, noise=noise,
                      seed=seed, background=background, walker_seed=walker_seed, start_phase=start_phase)


def check_clip_path(path: Any, param: str = "output") -> Path:
    """Check a clip output path: an ``.mp4`` file name in an existing folder."""
    p = Path(os.fspath(path))
    if p.suffix.lower() != ".mp4":
        raise fail(param, "a video file name ending in .mp4", str(p), "Name the output e.g. clip.mp4.")
    return check_output_path(p, param)


# --------------------------------------------------------------------------- sidecars

def _round(x: float) -> float:
    """Round a derived float to 10 significant digits so sidecars are stable across platforms."""
    return float(f"{float(x):.10g}")


def _stable(obj: Any) -> Any:
    """Recursively sort mapping keys and round floats (stable, byte-identical JSON)."""
    if is_dataclass(obj) and not isinstance(obj, type):
        obj = asdict(obj)
    if isinstance(obj, Mapping):
        return {str(k): _stable(obj[k]) for k in sorted(obj, key=str)}
    if isinstance(obj, (list, tuple)):
        return [_stable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _stable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _round(obj)
    return obj


def sidecar_text(sidecar: Mapping[str, Any]) -> str:
    """The exact text of a clip sidecar: sorted keys, 2-space indent, newline-terminated."""
    return json.dumps(_stable(sidecar), indent=2, sort_keys=True, allow_nan=False) + "\n"


def clip_paths(path: str | os.PathLike) -> dict[str, Path]:
    """The three files of a clip: ``{"video": x.mp4, "sidecar": x.json, "truth": x.truth.npz}``."""
    p = Path(os.fspath(path))
    stem = p.with_suffix("")
    return {"video": p, "sidecar": stem.with_name(stem.name + ".json"), "truth": stem.with_name(stem.name + ".truth.npz")}


# --------------------------------------------------------------------------- plans

@dataclass(frozen=True, eq=False)
class ClipPlan:
    """A validated, simulated clip of the synthetic walker, ready to render (no I/O yet).

    Attributes
    ----------
    params : ClipParams
        The normalised parameters (:func:`check_clip_params`; recorded
        motion: its frame rate, ``projection="perspective"``, the walker-only
        fields at their defaults).
    motion : WalkerMotion or Motion3D
        The simulated walker (3-D joints in world metres, phase per frame), or
        recorded motion (:func:`plan_motion_clip`); ``motion.joints3d`` is what
        is rendered (turned to the heading for perspective clips).
    camera : PerspectiveCamera or None
        The perspective camera (``None`` for parallel projection).
    info : dict
        Extra sidecar entries (recorded motion: the source file and how it was turned).
    recorded : bool
        Recorded motion (:func:`plan_motion_clip`) rather than the synthetic walker.
    """

    params: ClipParams
    motion: Any
    camera: Any
    info: dict[str, Any] = field(default_factory=dict)
    recorded: bool = False

    @property
    def n_frames(self) -> int:
        return int(self.motion.joints3d.shape[0])

    def projection(self) -> dict[str, Any]:
        """The image mapping (as recorded in the sidecar), computed without drawing."""
        p = self.params
        w, h = p.size
        return _layout(np.asarray(self.motion.joints3d), self.camera, p.azimuth if self.camera is None else 0.0,
                       p.elevation if self.camera is None else 0.0, w, h, None).projection

    def sidecar(self, video_name: str) -> dict[str, Any]:
        """The JSON sidecar of this clip written as ``video_name`` (stable, sorted, rounded)."""
        p = self.params
        files = {k: v.name for k, v in clip_paths(video_name).items()}
        mo = self.motion
        if self.recorded:
            return _stable(self._motion_sidecar(files))
        doc = {
            "format": "vision_motion.clip",
            "software": "vision_motion",
            "version": __version__,
            "label": p.style,
            "style": p.style,
            "march_degree": p.march_degree,
            "direction_deg": p.direction,
            "azimuth_deg": p.azimuth,
            "elevation_deg": p.elevation,
            "projection": p.projection,
            "cycles": p.cycles,
            "fps": p.fps,
            "width": p.size[0],
            "height": p.size[1],
            "n_frames": self.n_frames,
            "noise_sigma": p.noise,
            "background": p.background,
            "seed": p.seed,
            "walker_seed": p.walker_seed,
            "start_phase": p.start_phase,
            "period_frames": float(mo.period_frames),
            "walker_params": mo.params,
            "image_mapping": self.projection(),
            "marker_names": list(MARKER_NAMES),
            "marker_colors_bgr": [list(c) for c in MARKER_COLORS_BGR],
            "marker_radius_px_at_480": MARKER_RADIUS_PX,
            "visible_threshold": VISIBLE_THRESHOLD,
            "files": files,
        }
        return _stable(doc)

    def _motion_sidecar(self, files: dict[str, str]) -> dict[str, Any]:
        p = self.params
        return {
            "format": "vision_motion.clip", "software": "vision_motion", "version": __version__,
            "label": p.style, "style": p.style, "source": self.info,
            "direction_deg": p.direction, "azimuth_deg": 0.0, "elevation_deg": p.elevation,
            "projection": p.projection, "fps": p.fps, "width": p.size[0], "height": p.size[1],
            "n_frames": self.n_frames, "noise_sigma": p.noise, "background": p.background, "seed": p.seed,
            "image_mapping": self.projection(), "marker_names": list(MARKER_NAMES),
            "marker_colors_bgr": [list(c) for c in MARKER_COLORS_BGR], "marker_radius_px_at_480": MARKER_RADIUS_PX,
            "visible_threshold": VISIBLE_THRESHOLD, "files": files,
        }

    def render(self, *, progress: bool = False) -> tuple[Iterator[np.ndarray], RenderTruth]:
        """Render the frames (lazily) and the truth (:func:`render_motion`)."""
        p = self.params
        persp = self.camera is not None
        return render_motion(self.motion.joints3d, p.fps, camera=self.camera,
                             azimuth=0.0 if persp else p.azimuth, elevation=0.0 if persp else p.elevation,
                             size=p.size, noise=p.noise, background=p.background, seed=p.seed,
                             progress=progress)


def plan_clip(style: str | ClipParams, **params: Any) -> ClipPlan:
    """Validate the parameters and simulate the walker of a clip (pure, no drawing, no I/O).

    Parallel projection: the walker walks on the spot (``translate=False``) and
    is seen at ``azimuth`` / ``elevation``. Perspective: it walks along heading
    ``direction`` (:func:`vision_motion.camera.heading_rotation`) and the camera
    comes from :func:`vision_motion.camera.frame_camera` at ``elevation``.

    Parameters
    ----------
    style : str or ClipParams
        The style, with the other fields of :class:`ClipParams` as keyword
        arguments; or the whole :class:`ClipParams` (then no keywords).
    """
    p = check_clip_params(_as_params(style, params))
    from .. import camera as cam
    from ..walker import simulate_walker

    persp = p.projection == "perspective"
    motion = simulate_walker(p.style, cycles=p.cycles, fps=p.fps, march_degree=p.march_degree,
                             start_phase=p.start_phase, translate=persp, random_state=p.walker_seed)
    camera = None
    if persp:
        rot = np.asarray(cam.heading_rotation(p.direction), float)
        joints = np.asarray(motion.joints3d, float) @ rot.T
        motion = dataclasses.replace(motion, joints3d=joints)
        w, h = p.size
        camera = cam.frame_camera(joints, w, h, elevation=p.elevation, fill=PERSPECTIVE_FILL)
    return ClipPlan(params=p, motion=motion, camera=camera)


def _path_centre(joints3d: np.ndarray) -> np.ndarray:
    flat = joints3d.reshape(-1, 3)
    return 0.5 * (flat.min(0) + flat.max(0))


def _check_recorded_params(p: ClipParams) -> None:
    """Recorded motion gives its own frames and frame rate: the walker-only fields must keep their defaults."""
    defaults = ClipParams()
    for name in WALKER_ONLY:
        if getattr(p, name) != getattr(defaults, name):
            raise fail(name, f"no {name} with recorded motion", getattr(p, name),
                       "It applies to the synthetic walker only; the recording gives the motion and its frame rate.")
    if p.projection not in (None, "perspective"):
        raise fail("projection", "perspective with recorded motion", repr(p.projection), "Drop the projection.")
    if p.azimuth != 0:
        raise fail("azimuth", "0 with recorded motion (perspective)", p.azimuth, "Turn the clip with the direction.")


def plan_motion_clip(motion: Any, params: ClipParams | None = None, *, label: str | None = None,
                     info: Mapping[str, Any] | None = None, **fields: Any) -> ClipPlan:
    """Plan a perspective clip of recorded 3-D motion (e.g. motion capture), translating as recorded.

    Parameters
    ----------
    motion : Motion3D or object with ``joints3d (n, N_MARKERS, 3)`` metres (y up) and ``fps``
    params : ClipParams, optional
        Or its fields as keyword arguments: ``direction`` (``None`` keeps the
        recorded heading, camera on the +z side of the recorded world; a
        value turns the whole clip about the vertical axis so that its mean
        travel direction heads toward the camera by ``direction`` degrees, 0 =
        across the view; turns within the clip are kept), ``elevation``,
        ``size``, ``noise``, ``seed``, ``background``. The walker-only fields
        (:data:`WALKER_ONLY`) keep their defaults.
    label : str, optional
        Locomotion style written as the clip's label (one of the walker styles),
        if known (the ``style`` field).
    info : dict, optional
        Provenance written to the sidecar's ``source`` entry.
    """
    from .. import camera as cam
    from ..walker import STYLES

    if label is not None:
        fields = {**fields, "style": label}
    p = _as_params(params, fields)
    joints = check_array(getattr(motion, "joints3d", None), "joints3d", (None, N_MARKERS, 3))
    if joints.shape[0] < 2:
        raise fail("joints3d", "at least 2 frames", f"{joints.shape[0]} frames")
    fps = check_number(getattr(motion, "fps", None), "fps", low=0, low_inclusive=False)
    label = p.style
    if label is not None:
        label = check_choice(label, "style", STYLES)
    direction = p.direction
    if direction is not None:
        direction = _direction(direction)
    elevation = _elevation(p.elevation)
    size = _video_size(p.size)
    noise = _noise(p.noise)
    seed = _seed(p.seed)
    background = _background(p.background)
    _check_recorded_params(p)
    meta = dict(info or {})
    if direction is not None:
        hip = joints[:, _I["hip"]]
        travel = hip[-1] - hip[0]
        if math.hypot(travel[0], travel[2]) < 0.2:
            raise fail("direction", "a clip that travels (at least 0.2 m) to turn it to a direction",
                       f"{math.hypot(travel[0], travel[2]):.2f} m of travel", "Leave the direction out to keep the recorded view.")
        # world yaw of the travel and of the wanted heading (heading_rotation(d) @ +x), about +y
        have = math.atan2(-travel[2], travel[0])
        want_vec = np.asarray(cam.heading_rotation(direction), float) @ np.array([1.0, 0.0, 0.0])
        want = math.atan2(-want_vec[2], want_vec[0])
        turn = want - have
        c, s_ = math.cos(turn), math.sin(turn)
        rot = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
        centre = _path_centre(joints)
        joints = (joints - centre) @ rot.T + centre
        meta.update(recorded_travel_yaw_deg=math.degrees(have), turned_by_deg=math.degrees(turn))
    moved = dataclasses.replace(motion, joints3d=joints) if dataclasses.is_dataclass(motion) else _Motion(joints, fps)
    w, h = size
    camera = cam.frame_camera(joints, w, h, elevation=elevation, fill=PERSPECTIVE_FILL)
    checked = ClipParams(style=label, direction=direction, elevation=elevation, projection="perspective", fps=fps,
                         size=size, noise=noise, seed=seed, background=background)
    return ClipPlan(params=checked, motion=moved, camera=camera, info=meta, recorded=True)


@dataclass(frozen=True, eq=False)
class _Motion:
    joints3d: np.ndarray
    fps: float


def plan_bvh_clip(bvh_path: str | os.PathLike, params: ClipParams | None = None, *, label: str | None = None,
                  read_kwargs: Mapping[str, Any] | None = None, **fields: Any) -> ClipPlan:
    """Read a BVH file (:func:`vision_motion.bvh.read_bvh` with ``read_kwargs``) and plan its clip (:func:`plan_motion_clip`).

    ``params`` / ``fields`` / ``label`` as in :func:`plan_motion_clip`; the sidecar's ``source`` names the file.
    """
    from ..bvh import read_bvh

    read_kwargs = dict(read_kwargs or {})
    motion = read_bvh(bvh_path, **read_kwargs)
    info = {"kind": "bvh", "file": Path(os.fspath(bvh_path)).name, "skeleton": motion.skeleton,
            "credit": motion.meta.get("credit", ""), "n_frames_in_file": motion.n_frames,
            "head_offset_m": float(read_kwargs.get("head_offset_m", 0.0))}
    return plan_motion_clip(motion, params, label=label, info=info, **fields)


def plan_motion_file_clip(path: str | os.PathLike, params: ClipParams | None = None, *, label: str | None = None,
                          read_kwargs: Mapping[str, Any] | None = None, **fields: Any) -> ClipPlan:
    """Read any motion file (:func:`vision_motion.motion.read_motion` with ``read_kwargs``) and plan its clip.

    ``read_kwargs`` holds ``format``, ``skeleton``, ``fps`` and the format's
    own options (``head_offset_m``, ``scale``, ``up`` ...); ``params`` /
    ``fields`` / ``label`` as in :func:`plan_motion_clip`. The sidecar's
    ``source`` names the file, its format and skeleton.
    """
    from ..motion import read_motion

    read_kwargs = dict(read_kwargs or {})
    motion = read_motion(path, **read_kwargs)
    info = {"kind": motion.meta.get("format", ""), "file": Path(os.fspath(path)).name, "skeleton": motion.skeleton,
            "credit": motion.meta.get("credit", ""), "n_frames_in_file": motion.n_frames,
            "head_offset_m": float(read_kwargs.get("head_offset_m", 0.0))}
    if "fps_in_file" in motion.meta:
        info["fps_in_file"] = motion.meta["fps_in_file"]
    return plan_motion_clip(motion, params, label=label, info=info, **fields)


# --------------------------------------------------------------------------- files

def truth_arrays(plan: ClipPlan, truth: RenderTruth) -> dict[str, np.ndarray]:
    """The arrays stored in ``clip.truth.npz`` (``phase`` only for the synthetic walker)."""
    mo = plan.motion
    return {
        "points2d": truth.points2d,
        "visible": truth.visible,
        "visible_fraction": truth.visible_fraction,
        "depth": truth.depth,
        "marker_radius_px": truth.marker_radius_px,
        "joints3d": np.asarray(mo.joints3d, float),
        **({"phase": np.asarray(mo.phase, float)} if getattr(mo, "phase", None) is not None else {}),
        "fps": np.float64(truth.fps),
        "frame_size": np.asarray(truth.frame_size, np.int64),
        "marker_names": np.asarray(MARKER_NAMES),
    }


def _warn_hidden(truth: RenderTruth) -> None:
    seen = truth.visible.mean(axis=0)
    low = [f"{MARKER_NAMES[m]} ({100 * seen[m]:.0f} %)" for m in range(N_MARKERS) if seen[m] < TRACKABLE_FRACTION]
    if low:
        log.warning("markers visible in fewer than %d %% of the frames: %s; a tracker cannot follow them. Seen exactly "
                    "from the side at eye level the far shoulder stays behind the near one: raise the camera "
                    "(elevation 10) or turn it (azimuth 15).", int(100 * TRACKABLE_FRACTION), ", ".join(low))


def write_clip(path: str | os.PathLike, plan: ClipPlan, *, progress: bool = False) -> dict[str, Any]:
    """Render ``plan`` and write the video, truth and sidecar; return the sidecar.

    The three files replace any earlier ones together or not at all
    (:func:`vision_motion._outputs.replace_together`): every path is checked
    before rendering, and a failure or an interruption leaves the old clip as
    it was.
    """
    paths = clip_paths(check_clip_path(path))
    with replace_together(paths) as tmp:
        sidecar = plan.sidecar(paths["video"].name)
        frames, truth = plan.render(progress=progress)
        _warn_hidden(truth)
        from ..tracking.video import write_video

        write_video(tmp["video"], frames, plan.params.fps)
        save_npz(tmp["truth"], truth_arrays(plan, truth))
        tmp["sidecar"].write_text(sidecar_text(sidecar), encoding="utf-8")
    log.info("wrote %s (%d frames), %s, %s", paths["video"], plan.n_frames, paths["truth"].name, paths["sidecar"].name)
    return sidecar


def render_clip(path: str | os.PathLike, style: str | ClipParams, *, progress: bool = False,
                **params: Any) -> dict[str, Any]:
    """Simulate the walker, render it and write ``clip.mp4``, ``clip.json`` and ``clip.truth.npz``.

    Parameters
    ----------
    path : path-like
        Output video, ending in ``.mp4``, in an existing folder. The sidecar
        and truth file are written beside it (:func:`clip_paths`).
    style : {"walk", "run", "limp", "march"} or ClipParams
        The style, with the other fields of :class:`ClipParams` (march
        degree, direction, azimuth, elevation, projection, cycles, fps, size,
        noise, seed, background, walker seed, start phase) as keyword
        arguments; or the whole :class:`ClipParams`.
    progress : bool
        Show a progress bar.

    Returns
    -------
    dict
        The sidecar as written to ``clip.json``.

    Raises
    ------
    InputError
        Bad parameters or output path (nothing is written).
    """
    check_clip_path(path)
    return write_clip(path, plan_clip(style, **params), progress=progress)


def load_clip_truth(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a ``clip.truth.npz`` (or the truth of ``clip.mp4``) with its arrays checked."""
    p = Path(os.fspath(path))
    if p.suffix.lower() == ".mp4":
        p = clip_paths(p)["truth"]
    return load_npz(p, "truth", required=TRUTH_KEYS)


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``"WIDTHxHEIGHT"`` (e.g. ``"640x480"``) into a checked ``(width, height)`` (parameter ``size``)."""
    m = re.fullmatch(r"\s*(-?\d+)\s*[xX]\s*(-?\d+)\s*", str(text))
    if not m:
        raise fail("size", "WIDTHxHEIGHT in pixels, e.g. 640x480", repr(text))
    return _check_size((int(m.group(1)), int(m.group(2))), "size")
