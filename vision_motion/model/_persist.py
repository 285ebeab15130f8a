"""Saving and loading a :class:`MorphableModel` as a folder: ``model.json`` (header) + ``model.npz`` (arrays); never pickle."""
from __future__ import annotations

import os
import shutil
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._io import load_json, load_npz, save_json, save_npz
from .._log import get_logger
from .._validation import check_array, check_choice, check_number, fail
from ..containers import N_STEPS, Pattern
from ..errors import InputError
from ..markers import N_MARKERS
from ..recognition import FITTED_ARRAYS, RBF_KERNELS, UNKNOWN, RBFNetwork
from ._confidence import trained_ranges
from ._core import PARAM_NAMES, VIEW_PARAMS, MorphableModel, resolve_params
from ..symmetry import LimpDetector
from ._result import ESTIMATED_PARAMS

log = get_logger(__name__)

MODEL_SCHEMA_VERSION: int = 1
"""Version of the model folder layout written by :func:`save_model`.
The cadence prior was added compatibly: ``"cadence"`` in model.json (per class
``mu_log_period_s``, ``sd_log_period_s``, or null) and its hyper-parameters; a
folder written before it loads with no prior (``D_k`` exactly as in eq. 10).
So was the confidence: ``"confidence"`` in model.json (``span_thresholds``,
``interval_halfwidths``, ``calibration``); a folder without it loads with
no fit quality, intervals or probability. So was the limp detector: ``"limp_detector"`` in model.json
(:meth:`vision_motion.symmetry.LimpDetector.to_dict`, or null); a folder without it loads without one
(no ``limp_probability``, the walk/limp labels of the shapes alone). So were the networks' training ranges:
``"trained_ranges"`` in model.json (``{style: {parameter: [lo, hi]}}``, ``trained_ranges_``); a folder without it
takes them from its networks' training values, which are the same. So were the networks' fitted coefficients:
``net<i>_mean``, ``_basis``, ``_shift``, ``_scale``, ``_coefficients`` in model.npz and ``degree_used`` in model.json
(:meth:`vision_motion.recognition.RBFNetwork.to_arrays`); a network without them is fitted again on its ``X`` and ``y``
when the folder loads."""

MODEL_FORMAT = "vision_motion.model"
JSON_NAME = "model.json"
NPZ_NAME = "model.npz"

_REQUIRED_ARRAYS = ("reference", "prototype_points", "proto_tau", "proto_xi", "W", "proto_weights")
_NETWORK_ARRAYS = ("X", "y", *FITTED_ARRAYS)
"""The arrays of each parameter network in model.npz, as ``net<i>_<part>`` (``X``, ``y`` and the fitted coefficients)."""


def save_model(model: MorphableModel, path: str | os.PathLike) -> Path:
    """Write a fitted model to a folder (``model.json`` + ``model.npz``), atomically.

    The folder is written beside the target under a temporary name and
    renamed into place, so an interrupted save never leaves a half model; an
    existing model folder is replaced.

    Returns
    -------
    Path
        The model folder.
    """
    model._check_fitted()
    check_model_hyper(model.hyper_, model.labels_, model.proto_params_)  # never write a folder load_model refuses
    target = Path(os.fspath(path))
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise fail("output", "a folder path in an existing folder", str(target), f"Create the folder first: mkdir -p {parent}")
    if target.exists() and not (target.is_dir() and (target / JSON_NAME).exists() or target.is_dir() and not any(target.iterdir())):
        raise fail("output", "a new folder, an empty folder or an existing model folder", str(target),
                   "Choose another path; vision-motion does not overwrite other files.")
    arrays: dict[str, Any] = {
        "reference": model.reference_.points, "prototype_points": model.prototype_points_, "proto_tau": model.proto_tau_,
        "proto_xi": model.proto_xi_, "W": model.W_, "proto_weights": model.proto_weights_,
    }
    nets: dict[str, dict[str, Any]] = {}
    for k, d in model.networks_.items():
        for name, net in d.items():
            a = net.to_arrays()
            key = f"net{len(arrays)}"
            for part in _NETWORK_ARRAYS:
                arrays[f"{key}_{part}"] = a.pop(part)
            nets.setdefault(k, {})[name] = {**a, "arrays": key}
    header = {
        "format": MODEL_FORMAT, "schema_version": MODEL_SCHEMA_VERSION, "vision_motion_version": __version__,
        "hyper_parameters": model.hyper_, "names": model.names_, "labels": model.labels_, "params": model.proto_params_,
        "classes": model.classes_, "networks": nets, "reference_meta": dict(model.reference_.meta),
        "reference_prototypes": [bool(v) for v in model.reference_mask_],
        "n_steps": N_STEPS, "n_markers": N_MARKERS,
        "cadence": None if model.cadence_ is None else {k: {"mu_log_period_s": m, "sd_log_period_s": sd} for k, (m, sd) in model.cadence_.items()},
        "confidence": {"span_thresholds": getattr(model, "span_thresholds_", None),
                       "interval_halfwidths": getattr(model, "interval_halfwidths_", None),
                       "calibration": getattr(model, "calibration_", None)},
        "limp_detector": None if getattr(model, "limp_detector_", None) is None else model.limp_detector_.to_dict(),
        "trained_ranges": getattr(model, "trained_ranges_", None) or trained_ranges(model.networks_),
    }
    tmp = parent / f".{target.name}.partial-{uuid.uuid4().hex[:8]}"
    tmp.mkdir()
    try:
        save_npz(tmp / NPZ_NAME, arrays)
        save_json(tmp / JSON_NAME, header)
        if target.exists():
            old = parent / f".{target.name}.old-{uuid.uuid4().hex[:8]}"
            os.replace(target, old)
            os.replace(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    log.info("saved model to %s", target)
    return target


HYPER_RANGES: dict[str, tuple[float, float]] = {
    "lam": (0.0, 1e6), "lambda_a": (0.0, 1e6), "sigma": (1e-6, 1e3), "incompat": (0.0, 1e6),
    "cadence_sd_floor": (1e-6, 10.0), "cadence_weight": (0.0, 1e3),
}
"""Ranges of the numeric hyper-parameters a model folder may hold (inclusive), beyond the checks of ``fit``: the
analysis stays finite inside them, far outside it overflows (e.g. ``cadence_weight`` 1e308 scores every class NaN,
so every label is "unknown"). The defaults and every value the scripts use lie well inside."""


def check_model_hyper(hp: Mapping[str, Any], labels: Sequence[str], params: Sequence[Mapping[str, float]]) -> dict[str, Any]:
    """The checks ``fit`` applies to the hyper-parameters, plus :data:`HYPER_RANGES`; returns them resolved.

    Parameters
    ----------
    hp : mapping
        Every name of :data:`~vision_motion.model.PARAM_NAMES`.
    labels, params : sequences of length P
        The prototypes' styles and known parameters (for ``mirror_styles`` and the MSRM penalty).

    Raises
    ------
    InputError
    """
    from ..weights import SOLVERS, msrm_penalty

    hp = resolve_params(hp)
    for name, (lo, hi) in HYPER_RANGES.items():
        hp[name] = check_number(hp[name], name, low=lo, high=hi)
    check_choice(hp["rbf_kernel"], "rbf_kernel", RBF_KERNELS)  # the checks of RBFNetwork, named as in model.json
    check_number(hp["rbf_smoothing"], "rbf_smoothing", low=0.0)
    check_number(hp["rbf_epsilon"], "rbf_epsilon", low=0.0, low_inclusive=False)
    check_choice(hp["solver"], "solver", SOLVERS)
    views = np.array([[p.get(k, 0.0) for k in VIEW_PARAMS] for p in params], float).reshape(len(labels), len(VIEW_PARAMS))
    msrm_penalty(list(labels), views, incompat=hp["incompat"], same_view=hp["same_view"], view_scale_deg=hp["view_scale_deg"])
    unknown = [k for k in hp["mirror_styles"] if k not in labels]
    if unknown:
        raise fail("mirror_styles", f"styles of the prototypes ({', '.join(sorted(set(labels)))})", repr(unknown[0]))
    return hp


def _check_prototypes(names: list[str], labels: list[str], classes: list[str]) -> None:
    """fit's rules for the prototypes: distinct usable names, at least 2 styles, none called 'unknown'."""
    P = len(names)
    if len(labels) != P or P < 2:
        raise ValueError(f"{len(labels)} labels for {P} prototypes (at least 2 needed)")
    if len(set(names)) != P or any("=" in s or "," in s for s in names):
        raise ValueError("prototype names not distinct or containing '=' or ','")
    if len(set(labels)) < 2:
        raise ValueError(f"prototypes of one style only ({labels[0]!r}); a classifier needs two")
    if UNKNOWN in labels:
        raise ValueError(f"a prototype labelled {UNKNOWN!r}, the name reserved for rejections")
    if sorted(set(labels)) != classes:
        raise ValueError("classes do not match the labels")


def _network(model: MorphableModel, style: str, name: str, spec: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> RBFNetwork:
    """One saved parameter network, with the sizes ``fit`` gives it: inputs = the style's prototype weights."""
    if name not in ESTIMATED_PARAMS:
        raise ValueError(f"network for unknown parameter {name!r}")
    width = len(model.style_ls_[style][0])
    key = spec["arrays"]
    X = check_array(arrays[f"{key}_X"], f"network {style}/{name} X", (None, width))
    y = check_array(arrays[f"{key}_y"], f"network {style}/{name} y", (X.shape[0],))
    if width < 2 or X.shape[0] < 2:
        raise ValueError(f"network {style}/{name} of {X.shape[0]} examples over {width} prototypes (fit needs 2 of each)")
    fitted = {part: arrays[f"{key}_{part}"] for part in FITTED_ARRAYS if f"{key}_{part}" in arrays}
    return RBFNetwork.from_arrays({**spec, **fitted, "X": X, "y": y})


def _from_saved(header: Mapping[str, Any], arrays: Mapping[str, np.ndarray], hp: Mapping[str, Any]) -> MorphableModel:
    """The model of a checked header, its checked hyper-parameters and its arrays; raises ValueError ... when inconsistent."""
    model = MorphableModel(**{k: hp[k] for k in PARAM_NAMES})
    model.lam_, model.upsample_, model.lambda_a_ = hp["lam"], hp["upsample"], hp["lambda_a"]
    cad = header.get("cadence")
    model.cadence_ = None if cad is None else {str(k): (float(v["mu_log_period_s"]), float(v["sd_log_period_s"])) for k, v in cad.items()}
    names, labels = [str(s) for s in header["names"]], [str(s) for s in header["labels"]]
    P = len(names)
    model.classes_ = [str(s) for s in header["classes"]]
    _check_prototypes(names, labels, model.classes_)
    model.reference_ = Pattern(points=arrays["reference"], label="centroid", meta=header.get("reference_meta", {}))
    model.prototype_points_ = check_array(arrays["prototype_points"], "prototype_points", (P, N_STEPS, N_MARKERS, 2))
    model.proto_tau_ = check_array(arrays["proto_tau"], "proto_tau", (P, N_STEPS))
    model.proto_xi_ = check_array(arrays["proto_xi"], "proto_xi", (P, N_STEPS, N_MARKERS, 2))
    model.W_ = check_array(arrays["W"], "W", (P, P))
    model.proto_weights_ = check_array(arrays["proto_weights"], "proto_weights", (P, P))
    model.names_, model.labels_ = names, labels
    model.proto_params_ = [{str(k): float(v) for k, v in p.items()} for p in header["params"]]
    if len(model.proto_params_) != P:
        raise ValueError(f"{len(model.proto_params_)} parameter sets for {P} prototypes")
    if model.cadence_ is not None and (sorted(model.cadence_) != model.classes_
                                       or not all(np.isfinite(m) and s > 0 for m, s in model.cadence_.values())):
        raise ValueError("cadence prior does not match the classes")
    ref = header.get("reference_prototypes")  # files from before it: every prototype makes the reference
    model.reference_mask_ = np.ones(P, bool) if ref is None else check_array(np.array(ref, bool), "reference_prototypes", (P,), dtype=bool)
    model._build_operators(hp["solver"])
    conf = header.get("confidence") or {}  # files from before the confidence have none: no fit quality, intervals or probability
    thr = conf.get("span_thresholds")
    model.span_thresholds_ = None if thr is None else {str(k): float(v) for k, v in thr.items()}
    hw = conf.get("interval_halfwidths")
    model.interval_halfwidths_ = {} if hw is None else {str(k): {str(n): float(h) for n, h in d.items()} for k, d in hw.items()}
    model.calibration_ = conf.get("calibration")
    det = header.get("limp_detector")  # files from before the limp detector have none: no limp_probability, no limp decision
    model.limp_detector_ = None if det is None else LimpDetector.from_dict(det)
    model.networks_ = {}
    for k, d in header["networks"].items():
        if k not in model.classes_:
            raise ValueError(f"network for unknown style {k!r}")
        for name, spec in d.items():
            model.networks_.setdefault(k, {})[name] = _network(model, k, name, spec, arrays)
    rng = header.get("trained_ranges")  # files from before it: the networks' training values give the same ranges
    model.trained_ranges_ = trained_ranges(model.networks_) if rng is None else _ranges(rng, model.classes_)
    return model


def _ranges(saved: Mapping[str, Any], classes: list[str]) -> dict[str, dict[str, list[float]]]:
    """The ``trained_ranges`` of model.json checked: styles of the model, known parameters, finite ``lo <= hi``."""
    out: dict[str, dict[str, list[float]]] = {}
    for k, d in saved.items():
        if k not in classes:
            raise ValueError(f"trained range of unknown style {k!r}")
        for name, (lo, hi) in d.items():
            if name not in ESTIMATED_PARAMS or not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise ValueError(f"trained range {k}/{name} {[lo, hi]!r}")
            out.setdefault(str(k), {})[str(name)] = [float(lo), float(hi)]
    return out


def _saved_hyper(header: Mapping[str, Any], folder: Path, fix: str) -> dict[str, Any]:
    """The hyper-parameters of model.json checked as ``fit`` would (files from before the cadence prior lack its keys)."""
    defaults = MorphableModel().get_params(deep=False)
    try:
        saved = dict(header["hyper_parameters"])
        labels = [str(s) for s in header["labels"]]
        params = [dict(p) for p in header["params"]]
        return check_model_hyper({**defaults, **{k: v for k, v in saved.items() if k in defaults}}, labels, params)
    except InputError as exc:
        raise fail("model", f"hyper-parameters in the ranges fit allows in {folder / JSON_NAME}", str(exc).rstrip("."),
                   fix) from exc
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise fail("model", "a consistent model folder", f"{folder} ({exc.__class__.__name__}: {exc})",
                   "The model files are corrupt; " + fix[0].lower() + fix[1:]) from exc


def load_model(path: str | os.PathLike) -> MorphableModel:
    """Load a model folder written by :func:`save_model` (:meth:`MorphableModel.save`).

    Raises
    ------
    InputError
        If the folder is missing, is from another schema version, or its files
        are corrupt or inconsistent.
    """
    p = Path(os.fspath(path))
    fix = "Train it again with 'vision-motion train' or omit --model to use the built-in model."
    if not p.exists():
        raise fail("model", "an existing model folder", str(p), fix)
    if not p.is_dir():
        raise fail("model", "a model folder (with model.json and model.npz)", f"{p} (not a folder)", fix)
    for name in (JSON_NAME, NPZ_NAME):
        if not (p / name).is_file():
            raise fail("model", f"a model folder with {name}", f"{p} without {name}", fix)
    header = load_json(p / JSON_NAME, "model")
    if not isinstance(header, dict) or header.get("format") != MODEL_FORMAT:
        raise fail("model", "a vision_motion model.json", f"{p / JSON_NAME} (format {header.get('format') if isinstance(header, dict) else None!r})", fix)
    version = header.get("schema_version")
    if version != MODEL_SCHEMA_VERSION:
        raise fail("model", f"model schema version {MODEL_SCHEMA_VERSION}", f"version {version!r} ({p})",
                   "The model was written by another version of vision-motion; train it again with this version.")
    if header.get("n_steps") != N_STEPS or header.get("n_markers") != N_MARKERS:
        raise fail("model", f"a model of {N_STEPS}-step patterns of {N_MARKERS} markers",
                   f"{header.get('n_steps')} steps, {header.get('n_markers')} markers ({p})", fix)
    hp = _saved_hyper(header, p, fix)
    arrays = load_npz(p / NPZ_NAME, "model", required=_REQUIRED_ARRAYS)
    try:
        return _from_saved(header, arrays, hp)
    except (KeyError, ValueError, TypeError, AttributeError, IndexError, InputError, np.linalg.LinAlgError) as exc:
        raise fail("model", "a consistent model folder", f"{p} ({exc.__class__.__name__}: {exc})",
                   "The model files are corrupt; " + fix[0].lower() + fix[1:]) from exc
