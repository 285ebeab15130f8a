"""Gait asymmetry of the visible partners before the symmetric rebuild: walks vs limps (``symmetry.symmetry_check``).

Synthetic: the walker's walk and limp rendered to video (perspective, ``--directions``, elevations 0 and 10, canonical
walker and population members ``--seeds``), tracked (cached under --cache), filled by the product chain
(``pipeline.fill_trajectories``), the record of ``symmetry.symmetry_check``, the pattern's asymmetry features
(``symmetry.pattern_asymmetry``) with the shippable limp detector's probability (``symmetry.default_limp_detector``), and
the built-in model's label, probability and warnings. Real (optional, ``--real-cache``): the cached tracks of ``scripts/_real_renders.py`` (warped CMU and
biomechZoo limps, UCalgary normal and abnormal trials; credits in that script). Prints a table, writes JSON to --out.

Usage: PYTHONPATH=$PWD .venv/bin/python scripts/bench_asymmetry.py [--quick] [--real-cache /tmp/confid_real]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def synthetic_tracks(cache: Path, directions, elevations, seeds):
    from vision_motion import containers
    from vision_motion.render import render_clip
    from vision_motion.tracking import track_video

    cache.mkdir(parents=True, exist_ok=True)
    out = []
    for style in ("walk", "limp"):
        for d in directions:
            for e in elevations:
                for s in seeds:
                    tag = f"{style}_d{d:+.0f}_e{e:.0f}_s{s}"
                    npz = cache / f"{tag}.tracks.npz"
                    if not npz.is_file():
                        video = cache / f"{tag}.mp4"
                        render_clip(video, style=style, projection="perspective", direction=float(d), elevation=float(e), cycles=3.0,
                                    walker_seed=None if s < 0 else int(s))
                        containers.save(npz, track_video(video, min_fraction_visible=0))
                        for p in cache.glob(f"{tag}.mp4"):
                            p.unlink()
                    out.append({"tag": tag, "source": "synthetic", "label": style, "direction": float(d), "elevation": float(e), "tracks": str(npz)})
    return out


def real_tracks(cache: Path):
    out = []
    for js in sorted(cache.glob("*.json")):
        info = json.loads(js.read_text())
        if "tracks" in info and info.get("label") in ("walk", "limp") and info["source"] in ("ucalgary", "cmu", "biomechzoo"):
            out.append(info)
    return out


def analyse(it: dict, model, detector=None) -> dict:
    from vision_motion import containers
    from vision_motion.errors import VisionMotionError
    from vision_motion.pipeline import alignment_reference, fill_trajectories
    from vision_motion.preprocess import make_pattern
    from vision_motion.symmetry import SYMMETRY_CHECK_KEY, estimate_period, gait_asymmetry, limp_features

    raw = containers.load(it["tracks"], "trajectories")
    row = {k: it[k] for k in ("tag", "source", "label", "direction", "elevation")}
    try:
        row["asymmetry_all"], row["pairs_all"] = gait_asymmetry(raw, estimate_period(raw))
        traj = fill_trajectories(raw) if np.isnan(raw.points).any() else raw
        pattern = make_pattern(traj, reference=alignment_reference(model))
        row["check"] = pattern.meta.get(SYMMETRY_CHECK_KEY)
        res = model.analyse(pattern)
        feats = limp_features(pattern, res.scores)
        row["pattern_asymmetry"] = {k: (None if not np.isfinite(v) else float(v)) for k, v in feats.items()}
        if detector is not None:
            row["limp_probability"] = float(detector.predict_proba([feats])[0])
        row.update(predicted=res.label, probability=res.probability, warnings=list(res.warnings), fit_quality=res.fit_quality)
    except VisionMotionError as exc:
        row["error"] = str(exc)
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cache", type=Path, default=Path("/tmp/confid_work/asym_tracks"))
    ap.add_argument("--real-cache", type=Path, default=None)
    ap.add_argument("--directions", default="-40,0,20,30,40,45")
    ap.add_argument("--seeds", default="-1,1")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("reports/bench_asymmetry.json"))
    a = ap.parse_args(argv)
    from vision_motion import default_model

    fl = lambda s: [float(v) for v in s.split(",") if v]  # noqa: E731
    dirs, seeds = fl(a.directions), [int(v) for v in fl(a.seeds)]
    if a.quick:
        dirs, seeds = [0.0, 40.0], [-1]
    its = synthetic_tracks(a.cache, dirs, (0.0, 10.0), seeds) + (real_tracks(a.real_cache) if a.real_cache else [])
    from vision_motion.symmetry import default_limp_detector

    model = default_model()
    det = default_limp_detector()
    rows = [analyse(it, model, det) for it in its]
    print(f"{'tag':70s} {'label':5s} {'pred':7s} {'p':>5s} {'asym':>6s} {'asymAll':>7s} {'pLimp':>5s} rebuilt")
    for r in rows:
        c = r.get("check") or {}
        asym = c.get("asymmetry")
        pl = "-" if r.get("limp_probability") is None else f"{r['limp_probability']:.2f}"
        print(f"{r['tag'][:70]:70s} {r['label']:5s} {r.get('predicted', 'ERR'):7s} "
              f"{r.get('probability') if r.get('probability') is None else round(r['probability'], 3)!s:>5s} "
              f"{'-' if asym is None else f'{asym:.3f}':>6s} {'-' if r.get('asymmetry_all') is None else round(r['asymmetry_all'], 3)!s:>7s} "
              f"{pl:>5s} "
              f"{','.join(c.get('rebuilt', []))} {'W' if r.get('warnings') else ''}")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(rows, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
