"""Evaluation code shared by the figure, benchmark and evaluation scripts, importable without path tricks.

- the paper's simulated set-up (``_paper``): :data:`PAPER_STYLES`,
  :data:`PAPER_VIEWS`, :func:`paper_prototypes`, :func:`paper_test_patterns`,
  :func:`paper_view_grid`, :func:`paper_model` and :func:`clip_pattern` (render -> track -> pattern);
- report plumbing (``_report``): :func:`report_parser` (``--quick``, ``--out``),
  :func:`write_report_json`, :func:`pyplot`, :func:`save_figure`, and the atomic :func:`save_json` /
  :func:`load_json`;
- real motion capture (``_real_motion``): the settings and renderings of
  ``scripts/eval_real_motion.py``, the footnote-3 limp of a real walk and the
  statistics over clips that its tests check;
- many real subjects (``_generalisation``, ``scripts/eval_generalisation.py``): subject ids of the real
  sources (:func:`identify`, :func:`ucalgary_trial`), leave-one-subject-out folds (:func:`loso_splits`,
  :func:`loso_predict`), the probability and interval a result gives (:func:`result_probability`,
  :func:`result_interval`), accuracy with a cluster bootstrap, calibration error, coverage, gain, RMS,
  Spearman, clip windows and the body and gait statistics of 3-D motion (:func:`body_gait_stats`).

Not exported at the package's top level (``vision_motion.evaluation`` is imported explicitly).
"""
from __future__ import annotations

from .._io import load_json, save_json
from ._generalisation import (
    SOURCES,
    UCALGARY_LABELS,
    ClipId,
    accuracy,
    body_gait_stats,
    cluster_bootstrap_ci,
    confident_wrong_rate,
    end_gain,
    expected_calibration_error,
    frame_step,
    gain_fit,
    identify,
    interval_coverage,
    loso_predict,
    loso_splits,
    middle_window,
    result_interval,
    result_probability,
    rms,
    spearman,
    summarise_stats,
    ucalgary_trial,
)
from ._paper import PAPER_STYLES, PAPER_VIEWS, clip_pattern, paper_model, paper_prototypes, paper_test_patterns, paper_view_grid
from ._real_motion import (
    shippable_clips,
    REAL_CLASSES,
    REAL_CREDITS,
    REAL_MORPH_CLIPS,
    clip_bootstrap_ci,
    direction_stats,
    heading_floor,
    heading_truth,
    label_rows,
    leave_one_clip_out,
    limp_motion,
    plan_real_clip,
    real_motion_args,
    real_motion_items,
    rendering_tag,
    score_rows,
    summarise_labels,
    summarise_rows,
)
from ._report import pyplot, report_parser, save_figure, write_report_json

__all__ = [
    "shippable_clips",
    "PAPER_STYLES",
    "PAPER_VIEWS",
    "REAL_CLASSES",
    "REAL_CREDITS",
    "REAL_MORPH_CLIPS",
    "SOURCES",
    "UCALGARY_LABELS",
    "accuracy",
    "body_gait_stats",
    "clip_bootstrap_ci",
    "clip_pattern",
    "ClipId",
    "cluster_bootstrap_ci",
    "confident_wrong_rate",
    "direction_stats",
    "end_gain",
    "expected_calibration_error",
    "frame_step",
    "gain_fit",
    "heading_floor",
    "heading_truth",
    "identify",
    "interval_coverage",
    "label_rows",
    "leave_one_clip_out",
    "limp_motion",
    "load_json",
    "loso_predict",
    "loso_splits",
    "middle_window",
    "paper_model",
    "paper_prototypes",
    "paper_test_patterns",
    "paper_view_grid",
    "plan_real_clip",
    "pyplot",
    "real_motion_args",
    "real_motion_items",
    "rendering_tag",
    "report_parser",
    "result_interval",
    "result_probability",
    "rms",
    "save_figure",
    "save_json",
    "score_rows",
    "spearman",
    "summarise_labels",
    "summarise_rows",
    "summarise_stats",
    "ucalgary_trial",
    "write_report_json",
]
