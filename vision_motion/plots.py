"""Figures people would rather look at than read (matplotlib, imported lazily, Agg backend).

Every function draws into a new figure, saves a PNG atomically and returns its path.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ._io import atomic_path
from .containers import Pattern, Trajectories
from .markers import MARKER_COLORS_BGR, MARKER_NAMES, SKELETON_SEGMENTS


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _rgb(i: int) -> tuple[float, float, float]:
    b, g, r = MARKER_COLORS_BGR[i]
    return (r / 255, g / 255, b / 255)


def _save(fig, path: str | os.PathLike) -> Path:
    plt = _plt()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return Path(path)


def tracks_on_frame(frame_bgr: np.ndarray, traj: Trajectories, index: int, path: str | os.PathLike, *, tail: int = 15) -> Path:
    """Draw the tracked points (and their last ``tail`` positions) over one video frame.

    Parameters
    ----------
    frame_bgr : ndarray, shape (height, width, 3), uint8
        The decoded frame ``index``.
    traj : Trajectories
        Tracks of the clip; filled samples are drawn hollow.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 7 * frame_bgr.shape[0] / frame_bgr.shape[1]))
    ax.imshow(frame_bgr[..., ::-1])
    lo = max(0, index - tail)
    for i, name in enumerate(MARKER_NAMES):
        xy = traj.points[lo : index + 1, i]
        ax.plot(xy[:, 0], xy[:, 1], "-", color=_rgb(i), lw=1, alpha=0.7)
        x, y = traj.points[index, i]
        filled = bool(traj.filled[index, i])
        ax.plot(x, y, "o", ms=9, mfc="none" if filled else _rgb(i), mec=_rgb(i) if filled else "white", mew=1.6)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls="", marker="o", ms=7, mfc=_rgb(i), mec="white", label=n) for i, n in enumerate(MARKER_NAMES)]
    ax.set_title(f"tracked markers, frame {index} (hollow = filled gap)")
    ax.axis("off")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    return _save(fig, path)


def pattern_figure(pattern: Pattern, path: str | os.PathLike, *, title: str = "") -> Path:
    """Stick-figure snapshots of a normalised cycle plus the x/y trajectories of every point."""
    plt = _plt()
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12.0, 4.0), gridspec_kw={"width_ratios": [2, 1]})
    pts = pattern.points
    n = pts.shape[0]
    span = 1.2 * (np.ptp(pts[..., 0]) + 0.5)
    for k in range(0, n - 1, 2):
        off = np.array([k / 2 * span / 2, 0.0])
        for a, b in SKELETON_SEGMENTS:
            seg = pts[k, [a, b]] + off
            ax0.plot(seg[:, 0], seg[:, 1], "-", color="0.3", lw=1.5)
        for i in range(len(MARKER_NAMES)):
            ax0.plot(*(pts[k, i] + off), "o", ms=3, color=_rgb(i))
    ax0.set_aspect("equal")
    ax0.set_title(title or f"normalised cycle ({pattern.label or 'unlabelled'}), every 2nd step")
    ax0.axis("off")
    t = np.arange(n)
    for i in range(len(MARKER_NAMES)):
        ax1.plot(t, pts[:, i, 0], "-", color=_rgb(i), lw=1)
        ax1.plot(t, pts[:, i, 1], "--", color=_rgb(i), lw=1)
    ax1.set_xlabel("step of the cycle")
    ax1.set_ylabel("hip-head units (solid x, dashed y)")
    return _save(fig, path)


def weight_bars(weights: Mapping[str, float], path: str | os.PathLike, *, scores: Mapping[str, float] | None = None, title: str = "") -> Path:
    """Bar chart of the linear-combination weights (and the class scores D_k beside them)."""
    plt = _plt()
    ncols = 2 if scores else 1
    names = list(weights)
    fig, axes = plt.subplots(1, ncols, figsize=(5 * ncols + 2, max(3.5, 0.2 * len(names) + 1.0)), squeeze=False)
    axes[0, 0].barh(names, [weights[k] for k in names], color="tab:blue")
    axes[0, 0].tick_params(axis="y", labelsize=7)
    axes[0, 0].invert_yaxis()
    axes[0, 0].set_xlabel("weight c_p")
    axes[0, 0].set_title(title or "weights of the prototypes")
    if scores:
        cls = list(scores)
        axes[0, 1].bar(cls, [scores[k] for k in cls], color="tab:orange")
        axes[0, 1].axhline(0.5, color="k", ls="--", lw=1)
        axes[0, 1].set_ylim(0, 1)
        axes[0, 1].set_title("discrimination functions D_k (threshold 0.5)")
    fig.tight_layout()
    return _save(fig, path)


def confusion_matrix(true: Sequence[str], pred: Sequence[str], path: str | os.PathLike, *, classes: Sequence[str] | None = None, title: str = "") -> Path:
    """Confusion matrix of true vs predicted labels (``unknown`` gets its own column)."""
    plt = _plt()
    classes = list(classes) if classes is not None else sorted(set(true))
    cols = classes + sorted(set(pred) - set(classes))
    m = np.zeros((len(classes), len(cols)), int)
    for t, p in zip(true, pred):
        if t in classes:
            m[classes.index(t), cols.index(p)] += 1
    fig, ax = plt.subplots(figsize=(1.2 * len(cols) + 2, 1.0 * len(classes) + 1.5))
    ax.imshow(m, cmap="Blues")
    for (i, j), v in np.ndenumerate(m):
        ax.text(j, i, str(v), ha="center", va="center", color="white" if v > m.max() / 2 else "black")
    ax.set_xticks(range(len(cols)), cols)
    ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    acc = np.trace(m[:, : len(classes)]) / max(1, m.sum())
    ax.set_title(title or f"confusion matrix (accuracy {acc:.0%})")
    return _save(fig, path)
