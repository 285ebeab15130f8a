"""Saving and loading a :class:`MorphableModel` as a folder: ``model.json`` (header) + ``model.npz`` (arrays); never pickle."""
from __future__ import annotations

import os
import shutil
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._io import load_json, load_npz, save_json, save_npz
from .._log import get_logger
from .._validation import check_array, fail
from ..containers import N_STEPS, Pattern
from ..errors import InputError
from ..markers import N_MARKERS
from ..recognition import RBFNetwork
from ._core import PARAM_NAMES, MorphableModel, resolve_params

log = get_logger(__name__)

MODEL_SCHEMA_VERSION: int = 1
"""Version of the model folder layout written by :func:`save_model`.
The cadence prior was added compatibly: ``"cadence"`` in model.json (per class
``mu_log_period_s``, ``sd_log_period_s``, or null) and its hyper-parameters; a
folder written before it loads with no prior (``D_k`` exactly as in eq. 10).
So was the confidence: ``"confidence"`` in model.json (``span_thresholds``,
``interval_halfwidths``, ``calibration``); a folder without it loads with
no fit quality, intervals or probability."""

MODEL_FORMAT = "vision_motion.model"
JSON_NAME = "model.json"
NPZ_NAME = "model.npz"

_REQUIRED_ARRAYS = ("reference", "prototype_points", "proto_tau", "proto_xi", "W", "proto_weights")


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
            arrays[f"{key}_X"], arrays[f"{key}_y"] = a.pop("X"), a.pop("y")
            nets.setdefault(k, {})[name] = {**a, "arrays": key}
    header = {
        "format": MODEL_FORMAT, "schema_version": MODEL_SCHEMA_VERSION, "vision_motion_version": __version__,
        "hyper_parameters": model.hyper_, "names": model.names_, "labels": model.labels_, "params": model.proto_params_,
        "classes": model.classes_, "networks": nets, "reference_meta": dict(model.reference_.meta),
        "n_steps": N_STEPS, "n_markers": N_MARKERS,
        "cadence": None if model.cadence_ is None else {k: {"mu_log_period_s": m, "sd_log_period_s": sd} for k, (m, sd) in model.cadence_.items()},
        "confidence": {"span_thresholds": getattr(model, "span_thresholds_", None),
                       "interval_halfwidths": getattr(model, "interval_halfwidths_", None),
                       "calibration": getattr(model, "calibration_", None)},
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


def _from_saved(header: Mapping[str, Any], arrays: Mapping[str, np.ndarray]) -> MorphableModel:
    """The model of a checked header and its arrays; raises KeyError / ValueError / InputError ... when inconsistent."""
    defaults = MorphableModel().get_params(deep=False)  # files from before the cadence prior lack its keys
    hp = resolve_params({**defaults, **{k: v for k, v in dict(header["hyper_parameters"]).items() if k in defaults}})
    model = MorphableModel(**{k: hp[k] for k in PARAM_NAMES})
    model.lam_, model.upsample_, model.lambda_a_ = hp["lam"], hp["upsample"], hp["lambda_a"]
    cad = header.get("cadence")
    model.cadence_ = None if cad is None else {str(k): (float(v["mu_log_period_s"]), float(v["sd_log_period_s"])) for k, v in cad.items()}
    names, labels = [str(s) for s in header["names"]], [str(s) for s in header["labels"]]
    P = len(names)
    if len(labels) != P or P < 2:
        raise ValueError(f"{len(labels)} labels for {P} prototypes")
    model.reference_ = Pattern(points=arrays["reference"], label="centroid", meta=header.get("reference_meta", {}))
    model.prototype_points_ = check_array(arrays["prototype_points"], "prototype_points", (P, N_STEPS, N_MARKERS, 2))
    model.proto_tau_ = check_array(arrays["proto_tau"], "proto_tau", (P, N_STEPS))
    model.proto_xi_ = check_array(arrays["proto_xi"], "proto_xi", (P, N_STEPS, N_MARKERS, 2))
    model.W_ = check_array(arrays["W"], "W", (P, P))
    model.proto_weights_ = check_array(arrays["proto_weights"], "proto_weights", (P, P))
    model.names_, model.labels_ = names, labels
    model.proto_params_ = [{str(k): float(v) for k, v in p.items()} for p in header["params"]]
    model.classes_ = [str(s) for s in header["classes"]]
    if sorted(set(labels)) != model.classes_:
        raise ValueError("classes do not match the labels")
    if model.cadence_ is not None and (sorted(model.cadence_) != model.classes_
                                       or not all(np.isfinite(m) and s > 0 for m, s in model.cadence_.values())):
        raise ValueError("cadence prior does not match the classes")
    model._build_operators(hp["solver"])
    conf = header.get("confidence") or {}  # files from before the confidence have none: no fit quality, intervals or probability
    thr = conf.get("span_thresholds")
    model.span_thresholds_ = None if thr is None else {str(k): float(v) for k, v in thr.items()}
    hw = conf.get("interval_halfwidths")
    model.interval_halfwidths_ = {} if hw is None else {str(k): {str(n): float(h) for n, h in d.items()} for k, d in hw.items()}
    model.calibration_ = conf.get("calibration")
    model.networks_ = {}
    for k, d in header["networks"].items():
        if k not in model.classes_:
            raise ValueError(f"network for unknown style {k!r}")
        for name, spec in d.items():
            key = spec["arrays"]
            model.networks_.setdefault(k, {})[name] = RBFNetwork.from_arrays({**spec, "X": arrays[f"{key}_X"], "y": arrays[f"{key}_y"]})
    return model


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
    arrays = load_npz(p / NPZ_NAME, "model", required=_REQUIRED_ARRAYS)
    try:
        return _from_saved(header, arrays)
    except (KeyError, ValueError, TypeError, AttributeError, IndexError, InputError, np.linalg.LinAlgError) as exc:
        raise fail("model", "a consistent model folder", f"{p} ({exc.__class__.__name__}: {exc})",
                   "The model files are corrupt; " + fix[0].lower() + fix[1:]) from exc
