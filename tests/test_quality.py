"""The quality report of a clip's tracks (vision_motion.quality)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from vision_motion.containers import Trajectories
from vision_motion.markers import MARKER_INDEX, MARKER_NAMES, N_MARKERS
from vision_motion import quality
from vision_motion.quality import CAUSES, QualityReport, assess, describe_cause, likely_cause

_BODY = np.array([(160, 28), (176, 60), (144, 60), (188, 96), (132, 96), (194, 132), (126, 132), (160, 122),
                  (176, 166), (144, 166), (180, 208), (140, 208)], float)


def _tracks(n: int = 60, meta: dict | None = None, seed: int = 0) -> Trajectories:
    """A stick figure swinging its limbs (segment lengths nearly steady), every marker visible."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)[:, None]
    ph = rng.uniform(0, 2 * np.pi, N_MARKERS)
    amp = np.where(np.arange(N_MARKERS) >= 3, 6.0, 2.0)
    pts = _BODY[None] + np.stack([amp * np.sin(2 * np.pi * t / 30 + ph), 0.5 * amp * np.cos(2 * np.pi * t / 30 + ph)], -1)
    pts = pts + (2.0 * t[..., None] * np.array([1.0, 0.0]))         # walking across: the body moves
    return Trajectories(points=pts, visible=np.ones((n, N_MARKERS), bool), fps=30.0, frame_size=(640, 480),
                        meta=meta or {})


def test_clean_tracks_are_not_poor():
    q = assess(_tracks())
    assert isinstance(q, QualityReport)
    assert not q.poor and q.cause is None and q.warnings == ()
    assert q.frames_used == q.frames_decoded == 60 and q.subject_span == (0, 60) and q.trimmed == (0, 0)
    assert set(q.visible) == set(MARKER_NAMES) and all(v == 1.0 for v in q.visible.values())
    assert all(v == 0.0 for v in q.filled.values())
    assert q.segment_cv < quality.MAX_SEGMENT_CV


def test_to_dict_is_json():
    d = assess(_tracks(meta={"calibration": {"cast": 0.2, "white_balance": [1.2, 1.0, 0.8]}})).to_dict()
    back = json.loads(json.dumps(d))
    assert back["subject_span"] == [0, 60] and back["poor"] is False and "colour cast corrected" in back["warnings"][0]


def test_marker_on_a_static_blob_is_poor_clutter():
    tr = _tracks()
    pts = tr.points.copy()
    pts[:, MARKER_INDEX["left_knee"]] = (400.0, 300.0)
    q = assess(tr.replace(points=pts))
    assert q.poor and q.cause == "clutter"
    assert any("do not move" in w and "left_knee" in w for w in q.warnings)


def test_rarely_seen_marker_is_poor():
    tr = _tracks()
    vis = tr.visible.copy()
    vis[5:, MARKER_INDEX["hip"]] = False
    pts = tr.points.copy()
    pts[~vis] = np.nan
    q = assess(tr.replace(points=pts, visible=vis))
    assert q.poor and q.cause == "tracking" and q.visible["hip"] < 0.1
    assert any("hip" in w for w in q.warnings)


def test_trimmed_span_is_reported_with_its_cause():
    q = assess(_tracks(meta={"subject_span": [30, 90], "frames_decoded": 130}))
    assert q.subject_span == (30, 90) and q.trimmed == (30, 40) and q.frames_decoded == 130
    assert not q.poor and q.cause == "subject out of view"
    assert "30 before and 40 after" in q.warnings[0]


def test_likely_cause_order_and_messages():
    assert likely_cause(None) is None
    assert likely_cause({"calibration": {"static_blobs": 2, "exposure": 2.0}}) == "clutter"
    assert likely_cause({"calibration": {"exposure": 2.5, "cast": 0.2}}) == "lighting"
    assert likely_cause({"calibration": {"cast": 0.2, "hue_shift_deg": 12}}) == "colour cast"
    assert likely_cause({"calibration": {"hue_shift_deg": 15}}) == "lighting"
    assert likely_cause({"subject_span": [5, 50], "frames_decoded": 50}) == "subject out of view"
    for meta in ({"calibration": {"clutter_blobs": 1}}, {"calibration": {"exposure": 3.0}},
                 {"calibration": {"cast": 0.2, "white_balance": [1, 1, 1]}}, {"subject_span": [5, 50], "frames_decoded": 50}):
        text = describe_cause(meta)
        assert text.startswith("Likely cause: ") and any(c in text for c in CAUSES)


@pytest.mark.parametrize("jump", [35.0, 60.0])
def test_identity_jumps_stretch_segments_and_make_the_tracks_poor(jump):
    tr = _tracks()
    pts = tr.points.copy()
    pts[::2, MARKER_INDEX["left_ankle"], 1] += jump              # the ankle flips between two blobs
    q = assess(tr.replace(points=pts))
    assert q.poor and q.segment_cv > quality.MAX_SEGMENT_CV
