"""The simulated set-up the paper's figures share (Figs. 8, 9, 11; Fig. 10 and 12 for rendered clips).

Prototypes: walk, run and limp, each seen from five camera views (side,
+-25 degrees to the side, +-25 degrees up and down); test patterns: seeded
members of the walker population at random views; training grids of known
views for the view-angle networks; and one rendered, tracked and normalised
clip for the figures that start from video.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

PAPER_STYLES = ("walk", "run", "limp")
"""The prototype styles of Figs. 8, 9 and 11."""

PAPER_VIEWS = ((0.0, 0.0), (-25.0, 0.0), (25.0, 0.0), (0.0, -25.0), (0.0, 25.0))
"""(azimuth, elevation) in degrees of the prototype views, in prototype order."""


def paper_prototypes() -> list:
    """The 15 prototypes: every style of :data:`PAPER_STYLES` at every view of :data:`PAPER_VIEWS`.

    Returns
    -------
    list of Pattern
        The canonical walker's patterns, style-major, with ``params``
        ``azimuth_deg`` and ``elevation_deg``.
    """
    from vision_motion.walker import walker_pattern

    return [walker_pattern(s, azimuth=a, elevation=e).replace(params={"azimuth_deg": a, "elevation_deg": e})
            for s in PAPER_STYLES for a, e in PAPER_VIEWS]


def paper_model():
    """A :class:`~vision_motion.model.MorphableModel` (default settings) fitted on :func:`paper_prototypes` (Figs. 8, 9)."""
    from vision_motion.model import MorphableModel

    return MorphableModel().fit(paper_prototypes())


def paper_test_patterns(n_per_style: int, seed: int, styles=PAPER_STYLES, limit: float = 25.0) -> list:
    """Seeded population members at uniformly random views within +-limit degrees.

    Parameters
    ----------
    n_per_style : int
        Patterns per style.
    seed : int
        Seed of the views; member ``k`` (counted over all styles) is walker ``seed * 1000 + k``.
    styles : sequence of str
        Styles, in output order.
    limit : float
        Largest azimuth and elevation in degrees.

    Returns
    -------
    list of Pattern
        ``n_per_style * len(styles)`` patterns, style-major; ``params`` hold the true view.
    """
    from vision_motion.walker import walker_pattern

    rng = np.random.default_rng(seed)
    out = []
    for s in styles:
        for _ in range(n_per_style):
            a, e = (float(v) for v in rng.uniform(-limit, limit, 2))
            out.append(walker_pattern(s, azimuth=a, elevation=e, random_state=seed * 1000 + len(out)))
    return out


def paper_view_grid(styles=("walk",), n: int = 5, limit: float = 25.0) -> list:
    """The canonical walker on an ``n x n`` grid of known views within +-limit degrees (network examples).

    Returns
    -------
    list of Pattern
        Style-major, then azimuth, then elevation; ``params`` hold the view.
    """
    from vision_motion.walker import walker_pattern

    g = np.linspace(-limit, limit, n)
    return [walker_pattern(s, azimuth=float(a), elevation=float(e)).replace(params={"azimuth_deg": float(a), "elevation_deg": float(e)})
            for s in styles for a in g for e in g]


def clip_pattern(folder: Path, name: str, style: str, *, reference: Any = None, **render_kw: Any):
    """Render one clip into ``folder`` and turn it into a Pattern (label and true params attached).

    The whole chain of Figs. 10 and 12: ``render_clip`` (2.5 cycles at 25 fps,
    640x480, noise 2 unless ``render_kw`` says otherwise) -> ``track_video``
    (every marker allowed) -> ``fill_gaps`` where a marker was lost ->
    ``make_pattern`` aligned to ``reference``.

    Returns
    -------
    Pattern
        ``label=style``; ``params`` hold the clip's true direction, azimuth,
        elevation and march degree; ``meta["clip"]`` the video path.
    """
    from vision_motion.gaps import fill_gaps
    from vision_motion.preprocess import make_pattern
    from vision_motion.render import render_clip
    from vision_motion.tracking import track_video

    path = folder / f"{name}.mp4"
    kw = {"cycles": 2.5, "fps": 25.0, "size": (640, 480), "noise": 2.0, **render_kw}
    side = render_clip(path, style, **kw)
    traj = track_video(path, min_fraction_visible=0.0)
    pat = make_pattern(fill_gaps(traj) if np.isnan(traj.points).any() else traj, reference=reference)
    params = {k: float(side[k]) for k in ("direction_deg", "azimuth_deg", "elevation_deg", "march_degree")}
    return pat.replace(label=style, params=params, meta={**pat.meta, "clip": str(path)})
