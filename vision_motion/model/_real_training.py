"""The shipped real patterns of the built-in model: its real training examples and the loader of every shipped pattern file.

Real people's gaits (CMU subjects 07 and 09, biomechZoo; licences that allow shipping them, credits in
``data/NOTICE.md``) can widen what the built-in networks have seen beyond the synthetic walker; the subjects are then
split between training (:data:`REAL_TRAINING_SUBJECTS`) and calibration, so that the class probability is calibrated
on people the model was not built from. The built-in recipe leaves them out (:data:`DEFAULT_REAL_EXAMPLES`, measured
leave-one-subject-out by ``scripts/eval_real_training.py``).
"""
from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .._log import get_logger
from .._validation import fail
from ..containers import Pattern

log = get_logger(__name__)

REAL_TRAINING_DATA: Path = Path(__file__).resolve().parent / "data" / "training_real.npz"
"""Patterns of real people (CMU 09, biomechZoo) rendered from their motion capture to marker video at directions
-45..45 and elevations 0..20 and tracked, written by ``scripts/make_real_training_set.py``."""

DEFAULT_REAL_EXAMPLES: bool = False
"""Whether the built-in recipe (``default_training_set``) adds the real training examples. Off: trained on
biomechZoo and CMU 09, the networks read CMU 07's walks worse (the errors of one source's bodies do not carry over to
another's, measured leave-one-subject-out by ``scripts/eval_real_training.py`` and across every real source by
``scripts/eval_generalisation.py``); the shipped subjects all calibrate the model instead."""

REAL_TRAINING_SUBJECTS: frozenset[str] = frozenset({"cmu09", "HC002D", "HC030A", "HC032A", "HC036A", "HC039A", "HC044A"})
"""Subjects whose patterns train the built-in model with the real examples on (:data:`DEFAULT_REAL_EXAMPLES` or
``default_training_set(real=True)``); the other shipped subjects (CMU 07 and the other biomechZoo subjects) then only
calibrate it (``default_calibration_set``), so no calibration pattern is of a subject the model was built from. CMU 07's eleven walks as training examples outweighed the other subjects and made their headings worse
(``scripts/eval_real_training.py``)."""


def load_patterns(path: Path | str) -> list[Pattern]:
    """The patterns of a shipped pattern file (``points``, ``period_s``, ``items_json``); none when the file is absent.

    Parameters
    ----------
    path : path-like
        An NPZ written by ``scripts/make_real_training_set.py`` or ``scripts/make_calibration_set.py``.

    Returns
    -------
    list of Pattern
        Each with its label, params (``direction_deg``, ``azimuth_deg``, ``elevation_deg``) and ``meta``
        (``source``, ``subject``, ``tag`` ...); points ``(N_STEPS, N_MARKERS, 2)`` as float64.
    """
    p = Path(path)
    if not p.is_file():
        log.info("no real patterns at %s", p)
        return []
    with np.load(p, allow_pickle=False) as z:
        points, periods = np.asarray(z["points"], float), np.asarray(z["period_s"], float)
        items = json.loads(str(z["items_json"]))
    return [Pattern(points=points[i], label=it["label"], params=dict(it["params"]), period_s=float(periods[i]), meta=dict(it["meta"]))
            for i, it in enumerate(items)]


def check_subjects(subjects: Iterable[str] | None, param: str = "exclude_subjects") -> frozenset[str]:
    """``subjects`` as a frozenset of str (None = none); a bare string is refused (it would be read letter by letter)."""
    if subjects is None:
        return frozenset()
    if isinstance(subjects, (str, bytes)):
        raise fail(param, "a collection of subject names", repr(subjects), f"Wrap it: {param}={{{subjects!r}}}.")
    out = frozenset(str(s) for s in subjects)
    return out


def real_training_patterns(exclude_subjects: Iterable[str] | None = None, *, subjects: Iterable[str] | None = REAL_TRAINING_SUBJECTS,
                           path: Path | str | None = None) -> list[Pattern]:
    """The shipped real training patterns of ``subjects`` (default :data:`REAL_TRAINING_SUBJECTS`; None = all), without ``exclude_subjects``.

    Parameters
    ----------
    exclude_subjects : collection of str, optional
        Subjects (``meta["subject"]``, e.g. ``"cmu07"``, ``"HC002D"``) left out, e.g. to evaluate on them.
    subjects : collection of str or None
        Subjects kept (None = every subject of the file).
    path : path-like, optional
        Default :data:`REAL_TRAINING_DATA`.

    Returns
    -------
    list of Pattern
    """
    out = check_subjects(exclude_subjects)
    keep = None if subjects is None else check_subjects(subjects, "subjects")
    pats = load_patterns(REAL_TRAINING_DATA if path is None else path)
    return [p for p in pats if p.meta.get("subject") not in out and (keep is None or p.meta.get("subject") in keep)]
