"""``vision-motion morph``: synthesise a new movement as a weighted combination of prototypes (eq. 4)."""
from __future__ import annotations

import argparse
from typing import Any

HELP = "synthesise a movement from weighted prototypes (e.g. --weights walk=0.5,run=0.5) and render it as a video"
DESCRIPTION = (
    "Linearly combine the prototypes' spatio-temporal correspondence fields with the given weights (paper eq. 4), "
    "warp the reference with them, render the result as a marker video on the spot and save the pattern beside "
    "it (NAME.pattern.npz). Names are prototype names of the model or style names (a style stands for its "
    "prototype at the frontal-most view). Warns when the combination is flagged as unnatural."
)

HIP_HEAD_M: float = 0.62
"""Hip-head distance (metres) of the rendered figure (the pattern is in hip-head units)."""


def parse_weights(text: str) -> dict[str, float]:
    """Parse ``name=value,name=value`` into a dict (InputError on bad syntax)."""
    from .._validation import fail

    out: dict[str, float] = {}
    for item in (s.strip() for s in text.split(",")):
        if not item:
            continue
        name, sep, value = item.rpartition("=")
        if not sep or not name.strip():
            raise fail("--weights", "name=value pairs separated by commas", repr(item), "E.g. --weights walk=0.5,run=0.5.")
        try:
            v = float(value)
        except ValueError:
            raise fail("--weights", f"a number after '{name.strip()}='", repr(value), "E.g. --weights walk=0.5,run=0.5.") from None
        out[name.strip()] = out.get(name.strip(), 0.0) + v
    if not out:
        raise fail("--weights", "at least one name=value pair", repr(text), "E.g. --weights walk=0.5,run=0.5.")
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    from .classify import add_model_argument

    p.add_argument("--weights", required=True, metavar="NAME=W,...", help="weights per prototype or style, e.g. walk=0.5,run=0.5")
    add_model_argument(p)
    p.add_argument("-o", "--output", required=True, help="output video (.mp4); the pattern goes to NAME.pattern.npz beside it")
    p.add_argument("--cycles", type=float, default=3.0, help="gait cycles to render (default 3)")
    p.add_argument("--period", type=float, default=1.1, help="duration of one cycle in seconds (default 1.1)")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate (default 30)")
    p.add_argument("--size", default="480x480", help="frame size WIDTHxHEIGHT (default 480x480)")
    p.add_argument("--json", action="store_true", help="print the weights used, output files and naturalness as JSON")


def cycle_at(points: Any, phases: Any) -> Any:
    """Evaluate a closed 21-step cycle (N_STEPS, N_MARKERS, 2) at phases in [0, 1) by trigonometric interpolation."""
    import numpy as np

    from ..containers import N_STEPS

    x = np.asarray(points, float)[: N_STEPS - 1]  # the last row repeats the first
    n = len(x)
    coef = np.fft.rfft(x, axis=0) / n
    k = np.arange(coef.shape[0])
    w = np.where((k == 0) | ((n % 2 == 0) & (k == n // 2)), 1.0, 2.0)
    ph = np.asarray(phases, float)[:, None]
    e = np.exp(2j * np.pi * ph * k[None, :]) * w[None, :]
    return np.real(np.tensordot(e, coef, axes=(1, 0)))


def pattern_to_joints(points: Any, n_frames: int, period_frames: float) -> Any:
    """3-D joints (n_frames, N_MARKERS, 3) in metres for the renderer: x, y from the pattern, z = side."""
    import numpy as np

    from ..markers import MARKER_NAMES

    xy = cycle_at(points, (np.arange(n_frames) / period_frames) % 1.0) * HIP_HEAD_M
    side = np.array([-0.12 if m.startswith("left") else 0.12 if m.startswith("right") else 0.0 for m in MARKER_NAMES])
    z = np.broadcast_to(side, xy.shape[:2])
    return np.concatenate([xy[..., :1], xy[..., 1:2] + 1.0, z[..., None]], axis=-1)


def _naturalness(model: Any, c: Any) -> dict[str, Any] | None:
    """The correspondence module's naturalness indicator (Table I) of the combination, as a dict."""
    import dataclasses

    from .. import correspondence

    fn = getattr(correspondence, "naturalness", None)
    if fn is None:  # pragma: no cover - older correspondence module
        return None
    import inspect

    accepted = inspect.signature(fn).parameters
    kwargs = {k: v for k, v in (("upsample", model.hyper_["upsample"]), ("labels", model.names_)) if k in accepted}
    res = fn(model.reference, model.prototype_batch(), c, **kwargs)
    doc = dataclasses.asdict(res) if dataclasses.is_dataclass(res) else dict(res)
    return {k: doc[k] for k in ("natural", "score", "limb", "trunk", "threshold", "reason") if k in doc}


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    import numpy as np

    from .._io import to_jsonable
    from .._log import get_logger
    from .._validation import check_number, check_output_path, fail
    from ..containers import save
    from . import progress_enabled
    from .classify import load_model_arg

    log = get_logger("cli.morph")
    out = check_output_path(args.output)
    if out.suffix.lower() != ".mp4":
        raise fail("--output", "a video file name ending in .mp4", str(out), "E.g. -o morph.mp4.")
    cycles = check_number(args.cycles, "--cycles", low=0.25, high=30)
    period = check_number(args.period, "--period", low=0.2, high=5.0)
    fps = check_number(args.fps, "--fps", low=1, high=240)
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        raise fail("--size", "WIDTHxHEIGHT, e.g. 480x480", repr(args.size)) from None
    weights = parse_weights(args.weights)
    model = load_model_arg(args.model)
    c = model.resolve_weights(weights)
    pattern = model.synthesize(c)
    nat = _naturalness(model, c)
    if nat is not None and nat.get("natural") is False:
        log.warning("this combination is flagged as unnatural (naturalness score %.3g > %.3g): it mixes different "
                    "styles at very different views (paper Table I), so limbs may contract and the trunk twist%s",
                    nat["score"], nat["threshold"], f" ({nat['reason']})" if nat.get("reason") else "")

    from ..render import render_motion
    from ..tracking.video import write_video

    period_frames = period * fps
    n_frames = max(2, int(round(cycles * period_frames)))
    frames, _ = render_motion(pattern_to_joints(pattern.points, n_frames, period_frames), fps, size=(w, h), background=False,
                              progress=progress_enabled(args))
    pattern_path = out.with_name(out.stem + ".pattern.npz")
    used = {n: float(v) for n, v in zip(model.names_, c) if v != 0}
    pattern = pattern.replace(label=None, meta={**pattern.meta, "weights_by_name": used, "naturalness": nat})
    write_video(out, frames, fps)
    save(pattern_path, pattern)
    doc = {"video": str(out), "pattern": str(pattern_path), "weights": used, "n_frames": n_frames, "naturalness": nat}
    if args.json:
        print(json.dumps(to_jsonable(doc), indent=2))
    elif not args.quiet:
        print(f"wrote {out} ({n_frames} frames) and {pattern_path.name}; weights: "
              + ", ".join(f"{k}={v:g}" for k, v in used.items()))
    return 0
