"""Automatic tracking of the 12 coloured markers in a video.

:func:`track_video` follows every marker of the protocol through a clip:

1. **Start.** The first frame is searched whole (HSV thresholds + connected
   components, :func:`~vision_motion.tracking.detect.detect_full_frame`); the
   largest blob of each marker's hue starts its track, measured again in a
   window, and the median blob area sets the expected size.
2. **Predict and measure.** In every following frame each tracked marker is
   predicted with a constant-acceleration model, and its colour is measured
   only in a small window around the prediction (all markers in one compiled
   call, :func:`~vision_motion.tracking.detect.detect_in_windows`);
   a marker found near the edge of its window is measured again in a window
   centred on it. The sub-pixel centre is the colour-weighted centroid.
3. **Judge.** A blob whose area is close to the expected one (relative to the
   other markers, which all grow or shrink together with the subject's
   distance) is *visible*. A marker not found in its window is looked for in a
   coarse window three times as large around one step from its last
   measurement, growing while it stays missing. A blob much smaller (partly
   covered) or larger (merged) than expected is not visible (NaN); with
   ``use_lk`` pyramidal Lucas-Kanade (``cv2.calcOpticalFlowPyrLK`` on small
   gray crops, forward-backward checked, gross jumps against the prediction
   rejected) bridges up to ``lk_max_frames`` such frames, flagged as filled.
4. **Re-acquire.** A marker unseen for more than ``coast_frames`` frames is
   *lost*: it coasts with the body's mean velocity, and every
   ``reacquire_every`` frames a coarse grid of colour weights over the body
   region (:func:`~vision_motion.tracking.detect.coarse_peaks`) proposes where
   it reappeared; it restarts when a window there shows its expected size.

Identity comes from the colour alone (one hue per marker), so two markers
cannot swap. Frames are decoded in the calling thread
(:func:`~vision_motion.tracking.video.open_video`), FFmpeg decoding ahead in
its own threads; the window measurement, the region search and the per-frame
judging and update are compiled (:mod:`vision_motion.tracking._kernel`), the
rarer paths (searching, re-acquiring) stay numpy.
"""
from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass, fields
from typing import Any, NamedTuple

import cv2
import numpy as np

from .._log import get_logger, progress as _progress
from .._validation import check_input_file, check_number, fail
from ..containers import Trajectories
from ..markers import MARKER_NAMES, N_MARKERS
from . import detect
from . import video as _video

log = get_logger(__name__)

WINDOW_MARGIN_PX: int = 4
"""Search window half-size = 1.5 marker radii + this margin for the error of the
constant-acceleration prediction (larger misses are caught by the re-centring and
the larger windows; accuracy measured by scripts/bench_tracking.py)."""

SMALL_MARKER_PX: float = 3.5
"""Markers of a smaller radius (pixels) get a proportionally wider ``visible_area`` range."""

LONG_LOST_FRAMES: int = 30
"""A marker lost for this many frames is searched for four times less often."""


def _update_kernel() -> Any:
    """The compiled per-frame judging and update, :func:`vision_motion.tracking._kernel.judge_and_update`."""
    return detect._kernel("judge_and_update")


@dataclass(frozen=True)
class TrackerOptions:
    """Settings of :func:`track_video` (pass them as keyword arguments).

    Attributes
    ----------
    window : int or None
        Half-size in pixels of the search window around each prediction;
        None = ``ceil(1.5 r) + WINDOW_MARGIN_PX`` from the marker radius ``r`` of the first frame.
    hue_tol_deg : float
        Half-width of each marker's hue band (the hues are 30 degrees apart).
    visible_area : tuple of float
        Range of blob area / expected area for a visible marker, for markers
        of at least ``SMALL_MARKER_PX`` radius; widened in proportion for
        smaller ones, whose measured area is noisier (chroma subsampling).
    min_area : float
        Area ratio below which the marker is not in its window at all (the
        larger window is searched; no LK bridging).
    coast_frames : int
        Frames a missing marker is still searched around its prediction
        before it counts as lost.
    use_lk : bool
        Bridge ambiguous frames (blob partly covered or merged) with
        Lucas-Kanade optical flow. Off by default: on the renderer's clips the
        ambiguous frames are partial occlusions, where LK follows the
        occluding edge, while gap filling of such short gaps is more accurate.
        Bridged samples are flagged as *filled*, not visible.
    lk_max_frames : int
        Longest run of consecutive frames bridged by LK.
    fb_max_px : float
        Largest forward-backward error of an accepted LK point (pixels).
    reacquire_stride : int or None
        Subsampling of the full-frame HSV search used while no marker has
        been seen yet; None = 2 when the marker radius is at least 3 px.
    area_smoothing : float
        Weight of the newest measurement in the running expected area.
    reacquire_every : int
        Lost markers are searched for in every this many frames (the search
        covers the body region, so it costs more than tracking); markers lost
        for more than ``LONG_LOST_FRAMES`` frames four times less often.
    min_fraction_visible : float
        A marker seen in fewer than this share of the frames is an error
        (the clip does not show it well enough to fill its gaps); 0 accepts
        any visibility, including markers never seen (left NaN).
    """

    window: int | None = None
    hue_tol_deg: float = detect.HUE_TOL_DEG
    visible_area: tuple[float, float] = (0.85, 1.25)
    min_area: float = 0.25
    coast_frames: int = 3
    use_lk: bool = False
    lk_max_frames: int = 2
    fb_max_px: float = 0.3
    reacquire_stride: int | None = None
    area_smoothing: float = 0.1
    reacquire_every: int = 3
    min_fraction_visible: float = 0.5


def _options(options: dict[str, Any]) -> TrackerOptions:
    names = [f.name for f in fields(TrackerOptions)]
    for key in options:
        if key not in names:
            raise fail("options", f"keyword options among {', '.join(names)}", repr(key), "See help(vision_motion.tracking.tracker.TrackerOptions).")
    opt = TrackerOptions(**options)
    if opt.window is not None:
        check_number(opt.window, "window", low=2, high=512, integer=True)
    check_number(opt.hue_tol_deg, "hue_tol_deg", low=1, high=15)
    lo, hi = (check_number(v, "visible_area", low=0, low_inclusive=False) for v in opt.visible_area)
    if not lo < 1 < hi:
        raise fail("visible_area", "a range (low, high) with low < 1 < high", opt.visible_area)
    check_number(opt.min_area, "min_area", low=0, high=lo)
    check_number(opt.coast_frames, "coast_frames", low=0, integer=True)
    check_number(opt.lk_max_frames, "lk_max_frames", low=0, integer=True)
    check_number(opt.fb_max_px, "fb_max_px", low=0, low_inclusive=False)
    if opt.reacquire_stride is not None:
        check_number(opt.reacquire_stride, "reacquire_stride", low=1, high=8, integer=True)
    check_number(opt.area_smoothing, "area_smoothing", low=0, high=1)
    check_number(opt.reacquire_every, "reacquire_every", low=1, integer=True)
    check_number(opt.min_fraction_visible, "min_fraction_visible", low=0, high=1)
    return opt


class _LucasKanade:
    """Forward-backward checked pyramidal LK of single points on small gray crops."""

    def __init__(self, half: int, fb_max: float) -> None:
        self.half = 2 * half
        self.fb_max = fb_max
        self.win = (2 * max(3, half // 2) + 1,) * 2

    def __call__(self, prev: np.ndarray, cur: np.ndarray, point: np.ndarray) -> np.ndarray | None:
        h, w = cur.shape[:2]
        x0 = int(max(0, round(point[0]) - self.half))
        y0 = int(max(0, round(point[1]) - self.half))
        x1 = int(min(w, round(point[0]) + self.half + 1))
        y1 = int(min(h, round(point[1]) + self.half + 1))
        if x1 - x0 < 8 or y1 - y0 < 8:
            return None
        a = cv2.cvtColor(prev[y0:y1, x0:x1], cv2.COLOR_BGR2GRAY)
        b = cv2.cvtColor(cur[y0:y1, x0:x1], cv2.COLOR_BGR2GRAY)
        p0 = np.array([[[point[0] - x0, point[1] - y0]]], np.float32)
        crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01)
        p1, st, _ = cv2.calcOpticalFlowPyrLK(a, b, p0, None, winSize=self.win, maxLevel=2, criteria=crit)
        if p1 is None or not st[0, 0]:
            return None
        pb, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, p1, None, winSize=self.win, maxLevel=2, criteria=crit)
        if pb is None or not st2[0, 0] or float(np.hypot(*(pb - p0).ravel())) > self.fb_max:
            return None
        return p1.reshape(2).astype(np.float64) + (x0, y0)


class _State(NamedTuple):
    """Per-marker tracking state: arrays of length N_MARKERS, updated in place (never rebound).

    One value for the compiled update (:func:`vision_motion.tracking._kernel.judge_and_update`)
    instead of its nine arrays.
    """

    pos: np.ndarray          # last estimate (x, y), predicted while coasting
    vel: np.ndarray          # px / frame
    acc: np.ndarray          # px / frame^2 (constant-acceleration prediction)
    seen: np.ndarray         # last measured position
    streak: np.ndarray       # consecutive frames measured (vel valid from 2, acc from 3)
    area: np.ndarray         # expected blob area (px)
    miss: np.ndarray         # consecutive frames not visible
    lk_run: np.ndarray       # consecutive frames bridged by LK
    lost: np.ndarray         # searched in the whole frame


class _Tracker:
    """Frame-by-frame marker tracker (see the module docstring)."""

    def __init__(self, first: np.ndarray, opt: TrackerOptions) -> None:
        self.opt = opt
        self.model = detect.estimate_color_model(first, hue_tol_deg=opt.hue_tol_deg)
        self.h, self.w = first.shape[:2]
        self.stats = {k: np.zeros(N_MARKERS, int) for k in ("lk", "reacquired", "recentred", "searched")}
        n = N_MARKERS
        init_stride = 2 if first.shape[0] >= 360 else 1
        blobs = detect.detect_full_frame(first, range(n), self.model, min_area=4.0, stride=init_stride)
        found = np.array([m for m in range(n) if blobs[m]], int)
        blob_r = np.sqrt(np.median([blobs[m][0].area for m in found]) / np.pi) if found.size else 4.0
        self.radius = float(blob_r)
        self._set_window(int(opt.window) if opt.window is not None else int(np.ceil(1.5 * blob_r)) + 6)
        self.s = _State(pos=np.full((n, 2), np.nan), vel=np.zeros((n, 2)), acc=np.zeros((n, 2)), streak=np.ones(n, int),
                        seen=np.full((n, 2), np.nan),
                        area=np.full(n, np.nan),
                        miss=np.zeros(n, int), lk_run=np.zeros(n, int), lost=np.ones(n, bool))
        self.typical_area = np.nan
        self.radius_measured = np.nan
        self.lo, self.hi = opt.visible_area
        if found.size:
            cen = np.array([blobs[m][0].center for m in found])
            cen, area = self._measure(first, cen, found)
            cen, area = self._measure(first, cen, found)
            self.typical_area = float(np.median(area))
            self.radius = float(np.sqrt(self.typical_area / np.pi))
            # the window from the measured (not thresholded) size
            self._set_window(int(np.ceil(1.5 * self.radius)) + WINDOW_MARGIN_PX if opt.window is None else self.half)
            self.s.area[:] = self.typical_area
            self._set_area_range()
            ok = area >= self.lo * self.typical_area
            self.s.pos[found[ok]] = cen[ok]
            self.s.seen[found[ok]] = cen[ok]
            self.s.area[found[ok]] = area[ok]          # each marker's own size is its reference
            self.s.lost[found[ok]] = False
        self.stride = opt.reacquire_stride or (2 if self.radius >= 3 else 1)
        self.lk = _LucasKanade(self.half, opt.fb_max_px)
        self.prev: np.ndarray | None = None
        self.prev_visible = np.zeros(n, bool)
        self.frame_index = 0
        self.lost_at = np.zeros(n, int)
        self.active = np.flatnonzero(np.isfinite(self.s.pos[:, 0]))   # markers with a position to search at
        self.n_lost = int(self.s.lost.sum())

    def _set_area_range(self) -> None:
        """Visible-area range for the measured marker radius (wider for small markers)."""
        self.radius_measured = self.radius
        widen = max(1.0, SMALL_MARKER_PX / max(self.radius, 1.0))
        lo, hi = self.opt.visible_area
        self.lo = max(0.3, 1 - (1 - lo) * widen)
        self.hi = 1 + (hi - 1) * widen

    def _set_window(self, half: int) -> None:
        self.half = half
        # a centroid farther than this from the window centre may have part of its disc outside
        self.recentre_px = half - 1.3 * self.radius - 1

    # -- one frame -----------------------------------------------------------------
    def step(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Track one frame; return its points (N_MARKERS, 2) (NaN = unseen) and visibility.

        Points bridged by LK are returned with ``visible`` False; ``self.bridged``
        flags them. The common path (every marker found where predicted) is one
        compiled window measurement and one compiled update of the N_MARKERS rows.
        """
        s, opt = self.s, self.opt
        out = np.full((N_MARKERS, 2), np.nan)
        vis = np.zeros(N_MARKERS, bool)
        self.bridged = np.zeros(N_MARKERS, bool)
        idx = self.active
        if idx.size:
            # all markers active (the common case): slices instead of fancy indexing (much cheaper)
            sel = slice(None) if idx.size == N_MARKERS else idx
            pred = s.pos[sel] + s.vel[sel] + s.acc[sel]
            lost = s.lost[sel]
            any_lost = self.n_lost > 0 and lost.any()
            if any_lost:
                # tracked markers move with their own velocity and acceleration, lost ones with the body's
                seen = s.vel[self.prev_visible]
                body = seen.sum(axis=0) / len(seen) if len(seen) else np.zeros(2)
                pred[lost] = s.pos[idx[lost]] + body
            cen, area = self._measure(frame, pred, idx)
            typical = s.area[sel]
            gone = ~(area >= opt.min_area * typical)
            if gone.any():
                cen, area = self._search_larger(frame, idx, pred, typical, gone, cen, area)
            # all markers grow or shrink together when the subject's distance changes: each is judged
            # against the others (mean ratio of the plausible ones), not against its past alone
            ratio, good, back = _update_kernel()(s, idx.astype(np.int64), cen, area, typical, self.lo, self.hi,
                                                 opt.area_smoothing, self.stats["reacquired"], out, vis)
            if back:
                self.n_lost = int(s.lost.sum())
            if not good.all():
                for j in np.flatnonzero(~good):
                    m = int(idx[j])
                    if s.lost[m]:
                        s.pos[m] = pred[j]
                    else:
                        self._not_seen(frame, m, pred[j], ratio[j], out, vis)
        if self.n_lost:
            cand = s.lost & ~vis
            if cand.any():
                due = cand & self._due()
                if due.any():
                    self._reacquire(frame, out, vis, due)
        self.frame_index += 1
        self.prev = frame
        self.prev_visible = vis
        return out, vis

    def _due(self) -> np.ndarray:
        """Markers whose search is due in this frame if they are lost, shape (N_MARKERS,), bool.

        Every ``reacquire_every`` frames; markers lost for long (e.g. never in
        view) four times less often.
        """
        every = self.opt.reacquire_every
        period = np.where(self.frame_index - self.lost_at < LONG_LOST_FRAMES, every, 4 * every)
        return self.frame_index % period == 0

    def _search_larger(self, frame: np.ndarray, idx: np.ndarray, pred: np.ndarray, typical: np.ndarray,
                       gone: np.ndarray, cen: np.ndarray, area: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Markers absent from their window: look again in a larger window, coarse then fine.

        The window grows with the frames the marker has been missing, and sits
        one step from where it was last measured (a coasted prediction drifts
        away when the motion turns sharply, e.g. a foot at toe-off).
        """
        s, opt = self.s, self.opt
        j = np.flatnonzero(gone)
        cen, area = cen.copy(), area.copy()
        # tracked markers: the window grows over the first misses (3, 6, 9, 12 window sizes); lost ones
        # (coasting with the body, also found by the periodic region search) a fixed 9 window sizes
        missed = np.where(s.lost[idx[j]], 2, np.minimum(s.miss[idx[j]], 3))
        for k in sorted(set(missed.tolist())):
            jj = j[missed == k] if len(j) > 1 else j
            half = int(min(3 * self.half * (1 + k), max(self.w, self.h) // 4))
            step = int(np.clip(np.ceil(half / 16), 2, max(2, np.floor(self.radius))))
            mj = idx[jj]
            centre = np.where(s.lost[mj][:, None], pred[jj], s.seen[mj] + s.vel[mj])
            if k == 2:
                centre, half = self._within_body(centre, half)
            big = detect.detect_in_windows(frame, centre, mj, half, self.model, step=step)
            hit = big.area >= 0.5 * self.lo * typical[jj]
            if hit.any():
                c2, a2 = self._measure(frame, big.centers[hit], idx[jj[hit]])
                cen[jj[hit]], area[jj[hit]] = c2, a2
                self.stats["searched"][idx[jj[hit]]] += 1
        return cen, area

    def _within_body(self, centre: np.ndarray, half: int) -> tuple[np.ndarray, int]:
        """Shrink square search windows (centres (M, 2), half-size) to their part inside the body region.

        A marker is on the body, so the pixels of a large window outside the
        region around the tracked markers (:meth:`_search_region`) cannot hold
        it; for a small figure in a large window this skips most of them.
        Returns new centres and one half-size covering every intersection.
        """
        region = self._search_region()
        if region is None:
            return centre, half
        lo = np.maximum(centre - half, region[:2])
        hi = np.minimum(centre + half, np.array(region[2:]) - 1)
        if np.any(hi < lo):
            return centre, half
        new_half = int(np.ceil(np.max(hi - lo) / 2))
        return (lo + hi) / 2, min(half, new_half)

    def _measure(self, frame: np.ndarray, pred: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Window measurement, re-centred for markers found near the window edge."""
        res = detect.detect_in_windows(frame, pred, idx, self.half, self.model)
        cen, area = res.centers, res.area
        # NaN offsets (empty windows) compare False
        again = np.abs(cen - np.rint(pred)).max(axis=1) > self.recentre_px
        if again.any():
            j = np.flatnonzero(again)
            res2 = detect.detect_in_windows(frame, cen[j], idx[j], self.half, self.model)
            cen = cen.copy()
            area = area.copy()
            cen[j], area[j] = res2.centers, res2.area
            self.stats["recentred"][idx[j]] += 1
        return cen, area

    def _not_seen(self, frame: np.ndarray, m: int, pred: np.ndarray, ratio: float, out: np.ndarray, vis: np.ndarray) -> None:
        """Handle a tracked marker whose blob is not the expected one in this frame."""
        s, opt = self.s, self.opt
        if (opt.use_lk and ratio >= opt.min_area and self.prev is not None
                and (self.prev_visible[m] or s.lk_run[m] > 0) and s.lk_run[m] < opt.lk_max_frames):
            p = self.lk(self.prev, frame, s.pos[m])
            if p is not None and np.hypot(*(p - pred)) <= max(2.0, 0.5 * self.radius + 0.5 * np.hypot(*s.vel[m])):
                s.vel[m] = p - s.pos[m]
                s.acc[m] = 0.0
                s.streak[m] = 1
                s.pos[m] = p
                s.lk_run[m] += 1
                out[m] = p
                self.bridged[m] = True
                self.stats["lk"][m] += 1
                return
        s.pos[m] = pred
        s.acc[m] = 0.0
        s.streak[m] = 0
        s.miss[m] += 1
        s.lk_run[m] = 0
        if s.miss[m] > opt.coast_frames:
            s.lost[m] = True
            self.lost_at[m] = self.frame_index
            self.n_lost = int(s.lost.sum())

    def _search_region(self) -> tuple[int, int, int, int] | None:
        """Box where a lost marker can be: around the tracked body, else the whole frame."""
        tracked = ~self.s.lost
        if tracked.sum() < 2:
            return None
        pts = self.s.pos[tracked]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.25 * (hi - lo).max() + 2 * self.half
        x0, y0 = np.floor(lo - pad).astype(int)
        x1, y1 = np.ceil(hi + pad).astype(int)
        return max(0, x0), max(0, y0), min(self.w, x1), min(self.h, y1)

    def _reacquire(self, frame: np.ndarray, out: np.ndarray, vis: np.ndarray, due: np.ndarray) -> None:
        """Search the body region for the lost markers ``due``; restart those found at their expected size."""
        s, opt = self.s, self.opt
        lost = np.flatnonzero(due)
        ref = np.where(np.isfinite(s.area[lost]), s.area[lost], self.typical_area)
        if not np.isfinite(ref).all():     # nothing seen yet: look at everything
            ref = np.full(lost.size, 8.0)
        if np.isfinite(self.typical_area):
            # coarse grid of colour weights over the body region, strongest marker-sized spot
            step = int(max(1, np.floor(self.radius)))
            peaks, strength = detect.coarse_peaks(frame, lost, self.model, step=step, region=self._search_region())
            hit = strength * step * step >= 0.5 * self.lo * ref
            mk, cand = lost[hit], peaks[hit]
        else:
            # nothing seen yet: HSV thresholds and connected components over the whole frame
            blobs = detect.detect_full_frame(frame, lost, self.model, stride=self.stride,
                                             min_area=max(2.0, 0.5 * self.lo * float(np.min(ref))))
            mk = np.array([m for m in lost if blobs[int(m)]], int)
            cand = np.array([blobs[int(m)][0].center for m in mk]).reshape(-1, 2)
        if not mk.size:
            return
        cen, area = self._measure(frame, cand, mk)
        keep = np.isfinite(cen[:, 0])
        if not keep.all():
            mk, cen = mk[keep], cen[keep]
            if not mk.size:
                return
        cen, area = self._measure(frame, cen, mk)   # centred on the blob itself
        ref = np.where(np.isfinite(s.area[mk]), s.area[mk], self.typical_area)
        if not np.isfinite(self.typical_area):
            self.typical_area = float(np.median(area))
            s.area[~np.isfinite(s.area)] = self.typical_area
            ref = np.full(mk.size, self.typical_area)
        ratio = area / ref
        if not np.isfinite(self.radius_measured):
            self.radius = float(np.sqrt(self.typical_area / np.pi))
            self._set_area_range()
        ok = (ratio >= self.lo) & (ratio <= self.hi)
        for j in np.flatnonzero(ok):
            m = mk[j]
            s.pos[m] = cen[j]
            s.seen[m] = cen[j]
            s.vel[m] = 0.0
            s.acc[m] = 0.0
            s.streak[m] = 1
            s.miss[m] = 0
            s.lk_run[m] = 0
            s.lost[m] = False
            out[m] = cen[j]
            vis[m] = True
            self.stats["reacquired"][m] += 1
        if ok.any():
            self.active = np.flatnonzero(np.isfinite(s.pos[:, 0]))
            self.n_lost = int(s.lost.sum())


def _longest_run(mask: np.ndarray) -> int:
    """Longest run of True in a 1-D boolean array."""
    if not mask.any():
        return 0
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return int(np.max(np.flatnonzero(d == -1) - np.flatnonzero(d == 1)))


def _check_found(vis: np.ndarray, path: Any, min_fraction: float) -> None:
    """Raise when a marker is never found, or visible in fewer than ``min_fraction`` of the frames."""
    if min_fraction <= 0:
        return
    n = vis.shape[0]
    count = vis.sum(axis=0)
    never = [MARKER_NAMES[m] for m in range(N_MARKERS) if count[m] == 0]
    if never:
        raise fail("video", f"all {N_MARKERS} coloured markers of the protocol",
                   f"{N_MARKERS - len(never)} in {path}; missing in all {n} frames: {', '.join(never)}",
                   "Check that the subject wears every marker and that the colours match vision_motion.markers.")
    rare = [m for m in range(N_MARKERS) if count[m] < min_fraction * n]
    if rare:
        listed = ", ".join(f"{MARKER_NAMES[m]} missing in {n - count[m]} of {n} frames" for m in rare)
        raise fail("video", f"every marker visible in at least {min_fraction:.0%} of the frames", listed,
                   "Film the subject with the markers in view, or pass min_fraction_visible=0 to accept long gaps.")


_IMAGE_SIGNATURES: tuple[tuple[bytes, str], ...] = (
    (b"\x89PNG\r\n\x1a\n", "PNG"),
    (b"\xff\xd8\xff", "JPEG"),
    (b"GIF87a", "GIF"),
    (b"GIF89a", "GIF"),
    (b"BM", "BMP"),
    (b"II*\x00", "TIFF"),
    (b"MM\x00*", "TIFF"),
)


def _check_not_image(path: Any) -> None:
    """Refuse a still image (FFmpeg would decode it as a one-frame 'video')."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(16)
    except OSError:
        return
    kind = next((name for sig, name in _IMAGE_SIGNATURES if head.startswith(sig)), None)
    if kind is None and head[:4] == b"RIFF" and head[8:12] == b"WEBP":  # literal: RIFF header bytes
        kind = "WebP"
    if kind is not None:
        raise fail("video", "a video file", f"a {kind} image ({path})", "Pass the video clip, not a still image.")


def track_video(path: str | os.PathLike, *, progress: bool = False, **options: Any) -> Trajectories:
    """Track the 12 coloured markers of the protocol through a video.

    Parameters
    ----------
    path : path-like
        Video file (anything OpenCV/FFmpeg decodes, e.g. .mp4).
    progress : bool, default False
        Show a progress bar on stderr.
    **options
        Fields of :class:`TrackerOptions` (``window``, ``hue_tol_deg``,
        ``use_lk`` ...).

    Returns
    -------
    Trajectories
        ``points (n_frames, N_MARKERS, 2)`` in pixels (x right, y down, pixel
        centres at integer coordinates), NaN where a marker is not visible;
        ``visible (n_frames, N_MARKERS)``; ``fps`` and ``frame_size`` from the
        file; ``meta`` with the source, the settings and per-marker statistics
        (fraction visible, frames bridged by LK, re-acquisitions).

    Raises
    ------
    InputError
        Missing, empty or undecodable file, absurd frame size, zero frames, a
        truncated file (fewer frames decoded than its header says), a marker
        never found, or a marker missing in more than half of the frames.
    """
    opt = _options(options)
    t0 = time.perf_counter()
    _check_not_image(check_input_file(path, "video", what="video file"))
    info, frames = _video.open_video(path)
    pts: list[np.ndarray] = []
    vis: list[np.ndarray] = []
    bridged: list[np.ndarray] = []
    tracker: _Tracker | None = None
    try:
        for frame in _progress(frames, enabled=progress, desc="tracking", total=info.n_frames, unit="frame"):
            if tracker is None:
                tracker = _Tracker(frame, opt)
            p, v = tracker.step(frame)
            pts.append(p)
            vis.append(v)
            bridged.append(tracker.bridged)
    finally:
        frames.close()
    n = len(pts)
    if n == 0:
        raise fail("video", "a video with at least one decodable frame", f"{info.path} (0 frames)", "Record or copy the video again.")
    if info.n_frames - n > max(1, 0.01 * info.n_frames):
        raise fail("video", f"{info.n_frames} frames (as its header says)", f"{n} decodable frames in {info.path}",
                   "The file is truncated or damaged; copy or export it again.")
    points = np.stack(pts)
    visible = np.stack(vis)
    _check_found(visible, info.path, opt.min_fraction_visible)
    elapsed = time.perf_counter() - t0
    assert tracker is not None
    per_marker = {
        name: {
            "fraction_visible": float(visible[:, m].mean()),
            "longest_gap": _longest_run(~visible[:, m]),
            "lk_frames": int(tracker.stats["lk"][m]),
            "reacquired": int(tracker.stats["reacquired"][m]),
        }
        for m, name in enumerate(MARKER_NAMES)
    }
    meta = {
        "source": str(info.path),
        "tracker": {k: v for k, v in asdict(opt).items()},
        "marker_radius_px": tracker.radius,
        "window_half_px": tracker.half,
        "chroma_floor": tracker.model.floor,
        "pixel_convention": "pixel centres at integer coordinates",
        "seconds": elapsed,
        "markers": per_marker,
    }
    log.info("tracked %d frames of %s in %.2f s (%.0f frames/s)", n, info.path, elapsed, n / max(elapsed, 1e-9))
    return Trajectories(points=points, visible=visible, fps=info.fps, frame_size=(info.width, info.height),
                        filled=np.stack(bridged), meta=meta)


__all__ = ["TrackerOptions", "track_video"]
