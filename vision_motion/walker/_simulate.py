"""Walker clips and patterns: population sampling, simulated 3-D clips and the normalised cycle."""
from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .._validation import as_rng, check_number, fail
from ..camera import parallel_project
from ..containers import Pattern, step_phases
from ..markers import HEAD, HIP
from ._body import _fit_pelvis, _harmonic2, _pelvis, _reference_degree, _skeleton
from ._gait import (ARM_AMPLITUDE_RANGE, LEG_AMPLITUDE_RANGE, TRUNK_LEAN_RANGE_DEG, WalkerMotion, WalkerParams, _DEFAULT_CADENCE,
                    _DEFAULT_SEGMENTS, _SEGMENTS, _angles, _check_march, _check_params, _check_style, limp_warp)

def sample_params(style: str, random_state: Any = None, *, hip_amplitude: Any = None, run_blend: Any = None) -> WalkerParams:
    """Body and gait parameters of one walker.

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
        Sets the typical cadence (walk and limp 0.9, run 1.4, march 0.85
        cycles/s) and the stride.
    random_state : None, int or numpy Generator
        ``None`` = the canonical walker of the style (deterministic). A seed or
        generator draws a member of a natural population: every segment length
        (and the ankle height) within +-8 % of the canonical -- a common body
        scale in [0.95, 1.05] times a per-segment factor in [0.972, 1.028];
        cadence within +-10 % -- the pendulum scaling ``scale ** -0.5`` times a
        factor in [0.93, 1.07], so taller walkers step a little slower; leg
        amplitude in [0.9, 1.1] and arm amplitude in [0.8, 1.2] (scales of the
        joint oscillations); trunk lean offset in [-2, 2] degrees. The stride
        follows from legs and amplitudes. The same seed gives the same walker.
    hip_amplitude : float or (low, high), optional
        :attr:`WalkerParams.hip_amplitude` (default 1, the canonical thigh
        sweep): a value, or with a seed a range it is drawn from, after every
        other draw, so the rest of the walker is that of the same seed without
        it (the built-in model widens its runs' strides so).
    run_blend : float or (low, high), optional
        :attr:`WalkerParams.run_blend` (running only; default 0, the hand-tuned
        run): a value, or with a seed a range it is drawn from, after
        ``hip_amplitude``, so the rest of the walker is again that of the same seed.

    Returns
    -------
    WalkerParams
        With ``stride_m`` set so that the stance foot does not slide (for
        ``march``: at the medium degree 0.5; :func:`simulate_walker` rescales it
        for other degrees).
    """
    style = _check_style(style)
    if run_blend is not None and style != "run" and np.any(np.asarray(run_blend, float) != 0):
        raise fail("run_blend", f"None or 0 for style {style!r} (only 'run' blends toward a real runner)", run_blend,
                   "Use style='run' or leave run_blend out.")
    if random_state is None:
        if hip_amplitude is None and run_blend is None:
            return _canonical_params(style)
        changes = {}
        for name, value in (("hip_amplitude", hip_amplitude), ("run_blend", run_blend)):
            if value is None:
                continue
            if np.ndim(value) != 0:
                raise fail(name, "a number for the canonical walker (random_state=None)", value,
                           "Pass a seed to draw it from a range, or one value.")
            changes[name] = value
        return _with_stride(style, _canonical_params(style).replace(**changes))
    rng = as_rng(random_state)
    scale = rng.uniform(0.95, 1.05)
    seg = {name: float(_DEFAULT_SEGMENTS[name] * scale * rng.uniform(0.972, 1.028)) for name in _SEGMENTS}
    base = WalkerParams(
        **seg,
        ankle_height=float(WalkerParams.ankle_height * scale),
        cadence_hz=float(_DEFAULT_CADENCE[style] * scale**-0.5 * rng.uniform(0.93, 1.07)),
        leg_amplitude=float(rng.uniform(*LEG_AMPLITUDE_RANGE)),
        arm_amplitude=float(rng.uniform(*ARM_AMPLITUDE_RANGE)),
        trunk_lean_offset=float(rng.uniform(*TRUNK_LEAN_RANGE_DEG)),
    )
    if hip_amplitude is not None:  # drawn last: the other draws are those of the same seed without it
        base = base.replace(hip_amplitude=_drawn(hip_amplitude, rng, "hip_amplitude", "E.g. hip_amplitude=(1.0, 1.5)."))
    if run_blend is not None:  # after hip_amplitude, for the same reason
        base = base.replace(run_blend=_drawn(run_blend, rng, "run_blend", "E.g. run_blend=(0.0, 1.0).", positive=False))
    return _with_stride(style, base)


def _drawn(value: Any, rng: np.random.Generator, name: str, example: str, positive: bool = True) -> float:
    """A value, or one drawn uniformly from a (low, high) range (``positive``: above 0, else at least 0)."""
    if np.ndim(value) == 0:
        return check_number(value, name, low=0.0, low_inclusive=not positive)
    if np.shape(value) != (2,):
        raise fail(name, "a number or a (low, high) range", value, example)
    low = check_number(value[0], name, low=0.0, low_inclusive=not positive)
    high = check_number(value[1], name, low=low)
    return float(rng.uniform(low, high))


def _with_stride(style: str, base: WalkerParams) -> WalkerParams:
    return base.replace(stride_m=_fit_pelvis(style, _reference_degree(style), base).stride)


@functools.lru_cache(maxsize=None)
def _canonical_params(style: str) -> WalkerParams:
    return _with_stride(style, WalkerParams(cadence_hz=_DEFAULT_CADENCE[style]))


# --------------------------------------------------------------------------- clips and patterns


def simulate_walker(
    style: str,
    *,
    cycles: float = 3.0,
    fps: float = 30.0,
    march_degree: float = 0.0,
    start_phase: float = 0.0,
    translate: bool = True,
    random_state: Any = None,
    params: WalkerParams | None = None,
) -> WalkerMotion:
    """Simulate a walker in the world frame.

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    cycles : float > 0
        Duration in gait cycles; ``round(cycles * fps / cadence)`` frames.
    fps : float > 0
        Frames per second.
    march_degree : float in [0, 1]
        Only for ``style="march"``.
    start_phase : float
        Phase of the first frame (cycles).
    translate : bool
        True: the pelvis moves toward +x at ``stride_m * cadence_hz`` m/s (for
        ``limp`` the whole world motion, translation included, is the walk's at
        the warped phase, so the feet stay planted exactly as in ``walk``).
        False: walking on the spot (vertical bounce and lateral sway kept).
    random_state : None, int or Generator
        Walker from :func:`sample_params` (ignored when ``params`` is given).
    params : WalkerParams, optional
        An explicit walker.

    Returns
    -------
    WalkerMotion
        Frame ``i`` is at time ``i / fps``. The pelvis starts at x = 0, z = 0;
        the ground is y = 0 (the lowest ankle of the cycle at ``ankle_height``).
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    cycles = check_number(cycles, "cycles", low=0.0, low_inclusive=False)
    fps = check_number(fps, "fps", low=0.0, low_inclusive=False)
    start_phase = check_number(start_phase, "start_phase")
    if params is None:
        params = sample_params(style, random_state)
    params = _check_params(params, style)
    period = fps / params.cadence_hz
    n = max(1, int(round(cycles * period)))
    p_total = start_phase + np.arange(n) / period
    # limp: the whole walk (posture and pelvis path) at the warped phase
    p_body = limp_warp(p_total) if style == "limp" else p_total
    body_style = "walk" if style == "limp" else style
    ang = _angles(body_style, p_body, m, params)
    joints = _skeleton(ang, params)
    path = _pelvis(style, m, params)
    h2 = _harmonic2(p_body)
    p0 = p_body[0]
    h20 = _harmonic2(np.array([p0]))[0]
    x = path.stride * (p_body - p0) + (h2 - h20) @ np.array(path.surge)
    y = path.height + h2 @ np.array(path.bounce)
    offset = np.stack([x if translate else np.zeros(n), y, ang["sway"]], -1)
    joints = joints + offset[:, None, :]
    return WalkerMotion(
        joints3d=joints,
        phase=np.mod(p_total, 1.0),
        fps=fps,
        style=style,
        march_degree=m,
        params=params,
        period_frames=float(period),
        stride_m=path.stride,
    )


def walker_pattern(
    style: str,
    *,
    march_degree: float = 0.0,
    azimuth: float = 0.0,
    elevation: float = 0.0,
    random_state: Any = None,
) -> Pattern:
    """The normalised 21-step cycle straight from the model.

    Parallel projection (:func:`vision_motion.camera.parallel_project`) of the
    body joints at :func:`~vision_motion.containers.step_phases` (phase 0 = left
    heel strike, the fixed point of the footnote-3 warp; the last row repeats
    the first posture), hip at the origin, divided by the mean projected
    hip-head distance over the cycle (so that mean is exactly 1).

    Parameters
    ----------
    style : {"walk", "run", "limp", "march"}
    march_degree : float in [0, 1]
        Only for ``style="march"``.
    azimuth, elevation : float in [-45, 45]
        Camera angles in degrees (see :func:`vision_motion.camera.parallel_project`).
    random_state : None, int or Generator
        Walker from :func:`sample_params`.

    Returns
    -------
    Pattern
        ``points (N_STEPS, N_MARKERS, 2)`` (x = walking direction at azimuth 0,
        y up), ``label=style``, ``params={"azimuth_deg", "elevation_deg", "march_degree"}``,
        ``period_s = 1 / cadence_hz`` (the gait period, as patterns made from clips carry it).
    """
    style = _check_style(style)
    m = _check_march(style, march_degree)
    azimuth = check_number(azimuth, "azimuth", low=-45.0, high=45.0)
    elevation = check_number(elevation, "elevation", low=-45.0, high=45.0)
    return projected_pattern(style, azimuth, elevation, m, random_state)


def projected_pattern(style: str, azimuth: float, elevation: float, m: float, random_state: Any, hip_amplitude: Any = None,
                      arm_amplitude: float = 1.0, run_blend: Any = None) -> Pattern:
    """:func:`walker_pattern` for arguments already checked, at any view angle :func:`~vision_motion.camera.parallel_project` takes.

    The built-in model's recipe builds its training views beyond +-45 deg with it; it does not validate
    (``walker_pattern`` is the checked public entry). ``hip_amplitude`` and ``run_blend`` as in :func:`sample_params`; ``arm_amplitude``
    scales the walker's :attr:`WalkerParams.arm_amplitude` (the built-in model's wide-arm walk prototypes)."""
    params = sample_params(style, random_state, hip_amplitude=hip_amplitude, run_blend=run_blend)
    if arm_amplitude != 1.0:
        params = params.replace(arm_amplitude=params.arm_amplitude * float(arm_amplitude))
    joints = _skeleton(_angles(style, step_phases(), m, params), params)
    pts = parallel_project(joints, azimuth=azimuth, elevation=elevation)
    pts = pts - pts[:, HIP : HIP + 1]
    scale = float(np.linalg.norm(pts[:, HEAD] - pts[:, HIP], axis=-1).mean())
    return Pattern(
        points=pts / scale,
        label=style,
        params={"azimuth_deg": azimuth, "elevation_deg": elevation, "march_degree": m},
        meta={"source": "vision_motion.walker", "seed": int(random_state) if isinstance(random_state, (int, np.integer)) else None,
              "cadence_hz": params.cadence_hz, "stride_m": params.stride_m, **({"run_blend": params.run_blend} if params.run_blend else {})},
        period_s=1.0 / params.cadence_hz,
    )
