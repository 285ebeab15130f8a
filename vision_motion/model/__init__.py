"""The morphable model: prototypes, their correspondence fields, weights, classification and estimation.

- :class:`MorphableModel` (``_core``) -- a scikit-learn estimator fitted on
  labelled patterns; ``analyse`` returns a typed :class:`AnalysisResult`
  (``classify`` / ``estimate`` return its documented parts as dicts).
- the cadence prior as pure functions (``_cadence``): :func:`fit_cadence`,
  :func:`cadence_log_likelihood`, :func:`combine_cadence` (capped, so a period
  never overturns a clear shape decision).
- the confidence of every result (``_confidence`` formulas, ``_calibrate``
  applied to a model): ``fit_quality`` against the training patterns' span,
  a calibrated ``probability`` (:meth:`MorphableModel.calibrate` on held-out
  patterns) and 90 % intervals of the estimates; the keys are
  :data:`CONFIDENCE_KEYS`, after the stable :data:`STABLE_KEYS` (see
  :class:`AnalysisResult`). Pure pieces shared with the scikit-learn
  wrappers are in ``_pieces``.
- persistence (``_persist``): :func:`save_model` / :func:`load_model`, a folder
  with ``model.json`` (schema version, hyper-parameters, names, labels,
  parameters) and ``model.npz`` (arrays); never pickle.
- the built-in model (``_builtin``): the recipe :func:`default_training_set`
  from the synthetic walker (the shipped real examples of CMU and biomechZoo
  subjects, ``_real_training``: :func:`real_training_patterns`, only with
  ``real=True`` / :data:`DEFAULT_REAL_EXAMPLES`) and :func:`default_model`,
  built deterministically on first use and cached in the process and on disk;
  calibrated on :func:`default_calibration_set` (unseen population members and
  the shipped real patterns of CMU and biomechZoo that do not train it,
  :data:`CALIBRATION_DATA`); :func:`builtin_model` builds it without chosen
  subjects (leave-one-subject-out evaluation).
"""
from __future__ import annotations

from ._builtin import (
    CACHE_ENV,
    CALIBRATION_DATA,
    DEFAULT_CALIBRATION_POPULATION,
    DEFAULT_EXAMPLE_DIRECTION_DEG,
    DEFAULT_GRID,
    DEFAULT_MARCH_EXAMPLES,
    DEFAULT_ARM_PROTOTYPES,
    DEFAULT_MARCH_PROTOTYPES,
    DEFAULT_MIRROR_STYLES,
    DEFAULT_HIP_AMPLITUDES,
    DEFAULT_POPULATION,
    DEFAULT_PROTOTYPE_VIEWS,
    DEFAULT_RUN_BLENDS,
    DEFAULT_SEED,
    RUN_REAL_SUBJECT,
    builtin_model,
    default_calibration_set,
    default_model,
    default_model_cache_dir,
    default_training_set,
    real_calibration_patterns,
    prototype_names,
    reference_prototypes,
    training_groups,
)
from ._real_training import DEFAULT_REAL_EXAMPLES, REAL_TRAINING_DATA, REAL_TRAINING_SUBJECTS, load_patterns, real_training_patterns
from ._cadence import (
    DEFAULT_CADENCE_CAP,
    DEFAULT_CADENCE_SD_FLOOR,
    DEFAULT_CADENCE_WEIGHT,
    cadence_log_likelihood,
    check_periods,
    combine_cadence,
    fit_cadence,
    pattern_periods,
)
from ._core import (
    ANALYSIS_PARAMS,
    DEFAULT_SIGMA,
    MIRROR_SIGNS,
    PARAM_NAMES,
    VIEW_PARAMS,
    MorphableModel,
    check_analysis_params,
    field_rows,
    mirror_body,
    msrm_prototype_penalty,
    resolve_correspondence,
    resolve_params,
    style_ls_operator,
)
from ._persist import JSON_NAME, MODEL_FORMAT, MODEL_SCHEMA_VERSION, NPZ_NAME, load_model, save_model
from ._confidence import INTERVAL_LEVEL, SPAN_QUANTILE, cap_probability, expected_calibration_error, limp_adjust, march_adjust
from ._result import CONFIDENCE_KEYS, ESTIMATED_PARAMS, INTERVAL_KEYS, RESULT_KEYS, STABLE_KEYS, AnalysisResult

__all__ = [
    "ANALYSIS_PARAMS",
    "AnalysisResult",
    "CACHE_ENV",
    "CALIBRATION_DATA",
    "CONFIDENCE_KEYS",
    "DEFAULT_CADENCE_CAP",
    "DEFAULT_CALIBRATION_POPULATION",
    "DEFAULT_CADENCE_SD_FLOOR",
    "DEFAULT_CADENCE_WEIGHT",
    "DEFAULT_EXAMPLE_DIRECTION_DEG",
    "DEFAULT_GRID",
    "DEFAULT_MARCH_EXAMPLES",
    "DEFAULT_ARM_PROTOTYPES",
    "DEFAULT_MARCH_PROTOTYPES",
    "DEFAULT_MIRROR_STYLES",
    "DEFAULT_HIP_AMPLITUDES",
    "DEFAULT_POPULATION",
    "DEFAULT_PROTOTYPE_VIEWS",
    "DEFAULT_REAL_EXAMPLES",
    "DEFAULT_RUN_BLENDS",
    "DEFAULT_SEED",
    "DEFAULT_SIGMA",
    "ESTIMATED_PARAMS",
    "INTERVAL_KEYS",
    "INTERVAL_LEVEL",
    "JSON_NAME",
    "MIRROR_SIGNS",
    "MODEL_FORMAT",
    "MODEL_SCHEMA_VERSION",
    "MorphableModel",
    "NPZ_NAME",
    "PARAM_NAMES",
    "REAL_TRAINING_DATA",
    "REAL_TRAINING_SUBJECTS",
    "RESULT_KEYS",
    "RUN_REAL_SUBJECT",
    "SPAN_QUANTILE",
    "STABLE_KEYS",
    "VIEW_PARAMS",
    "cadence_log_likelihood",
    "builtin_model",
    "cap_probability",
    "check_analysis_params",
    "check_periods",
    "combine_cadence",
    "default_calibration_set",
    "default_model",
    "default_model_cache_dir",
    "default_training_set",
    "expected_calibration_error",
    "field_rows",
    "fit_cadence",
    "limp_adjust",
    "march_adjust",
    "load_model",
    "load_patterns",
    "mirror_body",
    "msrm_prototype_penalty",
    "pattern_periods",
    "real_calibration_patterns",
    "real_training_patterns",
    "resolve_correspondence",
    "resolve_params",
    "save_model",
    "style_ls_operator",
    "prototype_names",
    "reference_prototypes",
    "training_groups",
]
