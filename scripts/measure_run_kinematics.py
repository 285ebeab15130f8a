"""Run kinematics of the shippable real run (CMU 09) and walks (CMU 07) beside the synthetic walker's (issue 12).

Every clip is read as ``scripts/eval_generalisation.py`` renders it (``read_motion``, head point 0.1 m beyond the skull
base, about --fps frames per second, the middle --max-seconds) and measured in 3-D from its 12 marker points along the
horizontal travel direction ``u`` (from the smoothed pelvis velocity) and the vertical ``y``:

- ``leg``: mean hip-centre-to-knee + knee-to-ankle length (m); lengths below are in leg units;
- ``ankle_exc``: 5-95 % range of ``(ankle - hip) . u`` (the stride's foot excursion), ``ankle_fwd`` its 95th percentile;
- ``thigh_rng``: 5-95 % range of the sagittal thigh angle (hip centre to knee, deg from vertical), ``thigh_max`` its 95th;
- ``knee_max``, ``knee_min``: 95th / 5th percentile of the sagittal knee flexion (0 = straight) -- swing and stance;
- ``trunk_lean``: mean sagittal angle of hip -> shoulder-line centre from vertical (deg, + = forward);
- ``arm_rng``: 5-95 % range of the sagittal upper-arm angle (shoulder to elbow, deg), ``elbow``: mean elbow flexion;
- ``wrist_exc``: 5-95 % range of ``(wrist - hip) . u``;
- ``bounce``: 5-95 % range of the pelvis height;
- ``duty``: share of the frames a foot is in contact (ankle within 0.1 leg of its lowest height and moving at less
  than 0.7 of the pelvis speed horizontally: the stance foot rolls but does not travel),
  ``flight``: share with neither foot in contact;
- ``cadence``: gait cycles per second (autocorrelation of the ankle excursion), ``stride``: speed / cadence.

Left and right are averaged. The walker: its canonical walk and run and its seeded run population as the built-in
model draws it (``model.DEFAULT_HIP_AMPLITUDES``), every extra run prototype of
the built-in model (``model.DEFAULT_RUN_BLENDS``), and with ``--variant NAME:field=value,...`` any further
``WalkerParams`` changes of the canonical run (e.g. ``--variant wide:hip_amplitude=1.5,leg_amplitude=1.1``). Evaluation-only sources
(Bandai-Namco, UCalgary) are never read here.

Usage: PYTHONPATH=. .venv/bin/python scripts/measure_run_kinematics.py [--json OUT.json]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from vision_motion import evaluation as ev
from vision_motion.markers import MARKER_INDEX as I  # noqa: N812

ROOT = Path(__file__).resolve().parents[1]
N_BINS = 10
KEYS = ("leg", "cadence", "stride", "ankle_exc", "ankle_fwd", "thigh_rng", "thigh_max", "knee_max", "knee_min", "trunk_lean",
        "arm_rng", "elbow", "wrist_exc", "bounce", "duty", "flight")


def _smooth(x: np.ndarray, width: int) -> np.ndarray:
    if width <= 1:
        return x
    k = np.ones(width) / width
    pad = np.pad(x, ((width // 2, width - 1 - width // 2), (0, 0)), mode="reflect", reflect_type="odd")  # the trend continues
    return np.stack([np.convolve(pad[:, c], k, mode="valid") for c in range(x.shape[1])], 1)


def _sagittal_angle(v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Angle (deg) of vectors v (n, 3) from straight down, + = forward along u (n, 3), in the u-y plane."""
    return np.degrees(np.arctan2(np.einsum("ij,ij->i", v, u), -v[:, 1]))


def _rng(x: np.ndarray) -> float:
    return float(np.subtract(*np.percentile(x, [95, 5])))


def _cadence(signal: np.ndarray, fps: float) -> float:
    """Cycles per second of a gait signal: the first autocorrelation peak after 0.4 s (a whole cycle, not a step)."""
    x = signal - signal.mean()
    ac = np.correlate(x, x, "full")[len(x) - 1:]
    lo = int(0.4 * fps)
    hi = min(len(ac) - 1, int(2.5 * fps))
    k = lo + int(np.argmax(ac[lo:hi]))
    return fps / k


def kinematics(j: np.ndarray, fps: float, *, contact_leg: float = 0.1, contact_speed: float = 0.7) -> dict[str, float]:
    """The measures of the module docstring for joints (n_frames, N_MARKERS, 3), metres, y up."""
    hip = j[:, I["hip"]]
    vel = np.gradient(_smooth(hip, max(1, int(round(0.5 * fps)))), axis=0) * fps
    u = np.stack([vel[:, 0], np.zeros(len(vel)), vel[:, 2]], 1)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    speed = float(np.mean(np.linalg.norm(vel[:, [0, 2]], axis=1)))
    sag = lambda v: v - np.einsum("ij,ij->i", v, np.cross(u, [0.0, 1.0, 0.0]))[:, None] * np.cross(u, [0.0, 1.0, 0.0])  # noqa: E731
    out: dict[str, list[float]] = {}
    legs = []
    for s in ("left", "right"):
        th, sh = j[:, I[f"{s}_knee"]] - hip, j[:, I[f"{s}_ankle"]] - j[:, I[f"{s}_knee"]]
        legs.append(float(np.linalg.norm(th, axis=1).mean() + np.linalg.norm(sh, axis=1).mean()))
    leg = float(np.mean(legs))
    heights = []
    for s in ("left", "right"):
        knee, ankle = j[:, I[f"{s}_knee"]], j[:, I[f"{s}_ankle"]]
        th, sh = sag(knee - hip), sag(ankle - knee)
        a_th = _sagittal_angle(th, u)
        a_sh = _sagittal_angle(sh, u)
        ua, fa = sag(j[:, I[f"{s}_elbow"]] - j[:, I[f"{s}_shoulder"]]), j[:, I[f"{s}_wrist"]] - j[:, I[f"{s}_elbow"]]
        ua3 = j[:, I[f"{s}_elbow"]] - j[:, I[f"{s}_shoulder"]]
        cos_el = np.einsum("ij,ij->i", ua3, fa) / (np.linalg.norm(ua3, axis=1) * np.linalg.norm(fa, axis=1))
        fwd = np.einsum("ij,ij->i", ankle - hip, u) / leg
        for k, v in (("ankle_exc", _rng(fwd)), ("ankle_fwd", float(np.percentile(fwd, 95))), ("thigh_rng", _rng(a_th)),
                     ("thigh_max", float(np.percentile(a_th, 95))), ("knee_max", float(np.percentile(a_th - a_sh, 95))),
                     ("knee_min", float(np.percentile(a_th - a_sh, 5))), ("arm_rng", _rng(_sagittal_angle(ua, u))),
                     ("elbow", float(np.degrees(np.arccos(np.clip(cos_el, -1, 1))).mean())),
                     ("wrist_exc", _rng(np.einsum("ij,ij->i", j[:, I[f"{s}_wrist"]] - hip, u) / leg))):
            out.setdefault(k, []).append(v)
        heights.append(ankle[:, 1])
    sc = 0.5 * (j[:, I["left_shoulder"]] + j[:, I["right_shoulder"]])
    trunk = sag(sc - hip)
    lean = np.degrees(np.arctan2(np.einsum("ij,ij->i", trunk, u), trunk[:, 1]))
    h = np.stack(heights, 1)
    ground = np.percentile(h, 2, axis=0)
    ank_v = np.stack([np.linalg.norm(np.gradient(j[:, I[f"{s}_ankle"]], axis=0)[:, [0, 2]], axis=1) * fps for s in ("left", "right")], 1)
    contact = (h < ground + contact_leg * leg) & (ank_v < contact_speed * speed)
    fwd_l = np.einsum("ij,ij->i", j[:, I["left_ankle"]] - hip, u)
    cad = _cadence(fwd_l, fps)
    res = {k: float(np.mean(v)) for k, v in out.items()}
    # mean cycle curves of the left side, phase 0 at the left ankle's most forward frames (about heel strike)
    phase = np.mod((np.arange(len(j)) - int(np.argmax(fwd_l[: int(fps / cad) + 1]))) * cad / fps, 1.0)
    bins = np.minimum((phase * N_BINS).astype(int), N_BINS - 1)
    knee_l, hip_l = j[:, I["left_knee"]], hip
    a_th = _sagittal_angle(sag(knee_l - hip_l), u)
    a_knee = a_th - _sagittal_angle(sag(j[:, I["left_ankle"]] - knee_l), u)
    a_arm = _sagittal_angle(sag(j[:, I["left_elbow"]] - j[:, I["left_shoulder"]]), u)
    for name, x in (("thigh", a_th), ("knee", a_knee), ("arm", a_arm)):
        res[f"curve_{name}"] = [float(x[bins == b].mean()) if (bins == b).any() else float("nan") for b in range(N_BINS)]
    res.update(leg=leg, trunk_lean=float(lean.mean()), bounce=_rng(hip[:, 1]) / leg, duty=float(contact.mean()),
               flight=float((~contact.any(1)).mean()), cadence=cad, stride=speed / cad / leg)
    return res


FIT_JOINTS = ("hip_flexion", "knee_flexion", "shoulder_flexion", "elbow_flexion", "trunk_lean")


def fourier_fit(j: np.ndarray, fps: float, phase: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Second-order Fourier coefficients ``(a0, a1, b1, a2, b2)`` of the measured sagittal curves, both sides pooled.

    Phase 0 is the maximum of the fundamental of the left ankle's forward excursion, or ``phase`` (n_frames,) when
    given (the walker's own); the right side half a cycle later; the curves are the world-frame measures of :func:`kinematics` (thigh from vertical, knee flexion, upper
    arm from vertical, 3-D elbow angle, trunk lean), so the walker's coefficients follow from the difference of its own
    fit and a real clip's (:func:`fit_walker`).
    """
    cad = kinematics(j, fps)["cadence"]
    hip = j[:, I["hip"]]
    vel = np.gradient(_smooth(hip, max(1, int(round(0.5 * fps)))), axis=0) * fps
    u = np.stack([vel[:, 0], np.zeros(len(vel)), vel[:, 2]], 1)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    lat = np.cross(u, [0.0, 1.0, 0.0])
    sag = lambda v: v - np.einsum("ij,ij->i", v, lat)[:, None] * lat  # noqa: E731
    w = 2 * np.pi * cad * np.arange(len(j)) / fps
    c = np.linalg.lstsq(np.stack([np.ones_like(w), np.cos(w), np.sin(w)], 1), np.einsum("ij,ij->i", j[:, I["left_ankle"]] - hip, u),
                        rcond=None)[0]
    phase0 = np.mod((w - np.arctan2(c[2], c[1])) / (2 * np.pi), 1.0) if phase is None else np.asarray(phase, float)
    sc = 0.5 * (j[:, I["left_shoulder"]] + j[:, I["right_shoulder"]])
    tr = sag(sc - hip)
    lean = np.degrees(np.arctan2(np.einsum("ij,ij->i", tr, u), tr[:, 1]))
    rows: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {k: [] for k in FIT_JOINTS}
    for s, shift in (("left", 0.0), ("right", 0.5)):
        ph = np.mod(phase0 - shift, 1.0)
        knee, ankle, elbow = j[:, I[f"{s}_knee"]], j[:, I[f"{s}_ankle"]], j[:, I[f"{s}_elbow"]]
        a_th = _sagittal_angle(sag(knee - hip), u)
        ua, fa = elbow - j[:, I[f"{s}_shoulder"]], j[:, I[f"{s}_wrist"]] - elbow
        cos_el = np.einsum("ij,ij->i", ua, fa) / (np.linalg.norm(ua, axis=1) * np.linalg.norm(fa, axis=1))
        for name, x in (("hip_flexion", a_th), ("knee_flexion", a_th - _sagittal_angle(sag(ankle - knee), u)),
                        ("shoulder_flexion", _sagittal_angle(sag(ua), u)),
                        ("elbow_flexion", np.degrees(np.arccos(np.clip(cos_el, -1, 1)))), ("trunk_lean", lean)):
            rows[name].append((ph, x))
    out = {}
    for name, parts in rows.items():
        ph, x = np.concatenate([p for p, _ in parts]), np.concatenate([v for _, v in parts])
        W = 2 * np.pi * ph
        F = np.stack([np.ones_like(W), np.cos(W), np.sin(W), np.cos(2 * W), np.sin(2 * W)], 1)
        out[name] = np.linalg.lstsq(F, x, rcond=None)[0]
    return out


def fit_walker(target: dict[str, np.ndarray], fps: float, iterations: int = 5) -> dict[str, np.ndarray]:
    """The walker's run coefficients whose measured curves (:func:`fourier_fit`) match ``target``.

    ``target`` is on the ankle's phase (:func:`fourier_fit` without ``phase``); it is moved to the walker's phase
    (0 = left heel strike) by the hand-tuned run's offset between the two. Starts from the hand-tuned ``run`` anchor
    and adds the difference of the fits on the walker's own phase, a few times (the measures are nearly the walker's
    angles, so this converges in 2-3 rounds); the canonical run walker's body. The ankle's phase cannot place the
    heel strike (shifting every curve together leaves the ankle-phase curves unchanged), so the result is finally
    shifted, every curve together, to the phase closest to the hand-tuned run's (least squares over the harmonics of
    the fitted joints): the real cycle aligned with the walker's. Of the two conventions (heel strike at the hand-tuned
    run's ankle offset, or aligned), the aligned one keeps the held-out CMU 07 walks' scores as they were without the
    real-runner prototypes (``scripts/eval_generalisation.py`` section 2).
    """
    from vision_motion.walker import COEFFICIENTS, JOINTS, _gait, sample_params, simulate_walker

    coef = np.array([COEFFICIENTS["run"][name] for name in JOINTS], float)
    k = {name: i for i, name in enumerate(JOINTS)}
    mo = simulate_walker("run", cycles=4.0, fps=fps)
    offset = _phase_offset(fourier_fit(mo.joints3d, fps)["hip_flexion"], fourier_fit(mo.joints3d, fps, mo.phase)["hip_flexion"])
    target = {name: _shifted(c, offset) for name, c in target.items()}
    anchor = _gait._COEFFICIENTS["run_real"]  # driven in place for the fit, restored after it
    shipped = dict(anchor)
    try:
        for _ in range(iterations):
            anchor.update({name: tuple(float(v) for v in coef[i]) for i, name in enumerate(JOINTS)})
            mo = simulate_walker("run", cycles=4.0, fps=fps, params=sample_params("run", run_blend=1.0))
            got = fourier_fit(mo.joints3d, fps, mo.phase)
            for name in FIT_JOINTS:
                coef[k[name]] += target[name] - got[name]
    finally:
        anchor.update(shipped)
    fitted = {name: coef[k[name]] for name in FIT_JOINTS}
    run = {name: np.array(COEFFICIENTS["run"][name], float) for name in FIT_JOINTS}
    grid = np.linspace(-0.25, 0.25, 501)
    cost = [sum(float(np.sum((_shifted(fitted[n], phi) - run[n])[1:] ** 2)) for n in FIT_JOINTS) for phi in grid]
    phi = float(grid[int(np.argmin(cost))])
    return {name: _shifted(c, phi) for name, c in fitted.items()}


def _shifted(c: np.ndarray, phi: float) -> np.ndarray:
    """Coefficients of ``q(p - phi)`` from those ``(a0, a1, b1, a2, b2)`` of ``q(p)`` (phi in cycles)."""
    out = np.array(c, float)
    for h, (i, j) in ((1, (1, 2)), (2, (3, 4))):
        a, b, al = c[i], c[j], 2 * np.pi * h * phi
        out[i], out[j] = a * np.cos(al) - b * np.sin(al), a * np.sin(al) + b * np.cos(al)
    return out


def _phase_offset(on_ankle: np.ndarray, on_own: np.ndarray) -> float:
    """The phi (cycles) with ``own(p) = ankle(p - phi)``, from the fundamentals of one curve on the two phases."""
    return float(np.mod((np.arctan2(on_own[2], on_own[1]) - np.arctan2(on_ankle[2], on_ankle[1])) / (2 * np.pi), 1.0))


def real_clip(path: Path, fps: float, max_seconds: float) -> np.ndarray:
    from vision_motion.motion import read_motion

    m = read_motion(path, head_offset_m=0.1)
    k = ev.frame_step(m.fps, fps)
    j = np.asarray(m.joints3d)[::k]
    return j[ev.middle_window(len(j), m.fps / k, max_seconds)], m.fps / k


def walker_clip(style: str, params, fps: float) -> np.ndarray:
    from vision_motion.walker import simulate_walker

    return simulate_walker(style, cycles=4.0, fps=fps, params=params).joints3d


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", type=Path, default=ROOT.parent / "shared", help="folder holding mocap/ (default ../shared)")
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--max-seconds", type=float, default=4.0)
    ap.add_argument("--population", type=int, default=40, help="seeded run population members (as the built-in model's)")
    ap.add_argument("--variant", action="append", default=[], metavar="NAME:field=value,...",
                    help="a run walker with these WalkerParams changes (repeatable)")
    ap.add_argument("--fit", action="store_true", help="fit the walker's run curves to CMU 09's (the run_real anchor) and print them")
    ap.add_argument("--json", type=Path, default=None)
    return ap.parse_args(argv)


def _variant(text: str):
    from vision_motion.walker import sample_params

    name, _, spec = text.partition(":")
    changes = {k: float(v) for k, v in (kv.split("=") for kv in spec.split(",") if kv)}
    return name, sample_params("run", hip_amplitude=changes.pop("hip_amplitude", None), run_blend=changes.pop("run_blend", None)).replace(**changes)


def main(argv: list[str] | None = None) -> int:
    from vision_motion import model
    from vision_motion.walker import sample_params

    args = parse_args(argv)
    amc = args.shared / "mocap" / "cmu-amc"
    if not amc.is_dir():
        print(f"error: no {amc} (pass --shared)", file=sys.stderr)
        return 2
    cols: dict[str, list[dict]] = {}
    for p in sorted((amc / "09").glob("*.amc")):
        cols.setdefault("cmu09/run", []).append(kinematics(*real_clip(p, args.fps, args.max_seconds)))
    for p in sorted((amc / "07").glob("*.amc")):
        cols.setdefault("cmu07/walk", []).append(kinematics(*real_clip(p, args.fps, args.max_seconds)))
    for style in ("walk", "run"):
        cols[f"walker/{style}"] = [kinematics(walker_clip(style, sample_params(style), args.fps), args.fps)]
    hips = model.DEFAULT_HIP_AMPLITUDES.get("run")
    cols["pop/run"] = [kinematics(walker_clip("run", sample_params("run", model.DEFAULT_SEED + k, hip_amplitude=hips),
                                              args.fps), args.fps) for k in range(args.population)]
    for blend in model.DEFAULT_RUN_BLENDS:
        cols[f"proto/run_blend{blend:g}"] = [kinematics(walker_clip("run", sample_params("run", run_blend=blend), args.fps), args.fps)]
    try:
        for text in args.variant:
            name, params = _variant(text)
            cols[f"var/{name}"] = [kinematics(walker_clip("run", params, args.fps), args.fps)]
    except (ValueError, TypeError) as exc:
        print(f"error: bad --variant: {exc}", file=sys.stderr)
        return 2
    print("run kinematics (leg units, degrees; real: mean (min-max) over clips; population: mean (min-max))")
    print(f"   {'measure':11s}" + "".join(f" {k[:21]:>21s}" for k in cols))
    print(f"   {'n clips':11s}" + "".join(f" {len(v):>21d}" for v in cols.values()))
    summary = {}
    for q in KEYS:
        cells: list[str] = []
        for k, rows in cols.items():
            v = np.array([r[q] for r in rows])
            summary.setdefault(k, {})[q] = {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())}
            cells.append(f"{v.mean():.2f}" if len(v) == 1 else f"{v.mean():.2f} ({v.min():.2f}-{v.max():.2f})")
        print(f"   {q:11s}" + "".join(f" {c:>21s}" for c in cells))
    print(f"\nmean left-side cycle ({N_BINS} bins from the left ankle's most forward frame; degrees)")
    for name in ("thigh", "knee", "arm"):
        for k, rows in cols.items():
            c = np.nanmean([r[f"curve_{name}"] for r in rows], axis=0)
            summary[k][f"curve_{name}"] = [float(v) for v in c]
            print(f"   {name:6s} {k[:20]:20s}" + "".join(f"{v:7.1f}" for v in c))
    if args.fit:
        from vision_motion.walker import COEFFICIENTS

        real = [fourier_fit(*real_clip(p, args.fps, args.max_seconds)) for p in sorted((amc / "09").glob("*.amc"))]
        target = {name: np.mean([r[name] for r in real], axis=0) for name in FIT_JOINTS}
        shipped = {name: np.array(COEFFICIENTS["run_real"][name]) for name in FIT_JOINTS}
        fitted = fit_walker(target, 60.0)
        print("\nrun_real anchor fitted to CMU 09 (a0, a1, b1, a2, b2; degrees), beside the shipped one")
        for name in FIT_JOINTS:
            print(f"   {name:17s} fitted " + ", ".join(f"{v:.1f}" for v in fitted[name])
                  + "   shipped " + ", ".join(f"{v:.1f}" for v in shipped[name]))
        summary["run_real_fit"] = {name: [float(v) for v in fitted[name]] for name in FIT_JOINTS}
    if args.json:
        args.json.write_text(json.dumps(summary, indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
