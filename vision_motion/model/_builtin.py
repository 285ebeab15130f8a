"""The built-in model: its synthetic training set (the recipe) and its process and disk cache.

The one place of the analysis code that imports the simulator
(:mod:`vision_motion.walker`, :mod:`vision_motion.camera`).
"""
from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import shutil
from pathlib import Path
from collections.abc import Iterable
from typing import Any

import numpy as np

from .. import __version__
from .._log import get_logger
from .._validation import check_number
from ..camera import MAX_VIEW_ANGLE
from ..containers import Pattern
from ..errors import InputError
from ..walker import STYLES, projected_pattern
from ._core import MorphableModel
from ._persist import JSON_NAME, load_model
from ._pieces import _default_names
from ._real_training import (DEFAULT_REAL_EXAMPLES, REAL_TRAINING_DATA, REAL_TRAINING_SUBJECTS, check_subjects, load_patterns,
                             real_training_patterns)

log = get_logger(__name__)

DEFAULT_PROTOTYPE_VIEWS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (-45.0, 0.0), (45.0, 0.0), (0.0, -25.0), (0.0, 25.0))
"""(direction_deg, elevation_deg) of the built-in model's prototypes: a cross
spanning the directions -45..45 (+ = toward the camera) and elevations -25..25."""

DEFAULT_EXAMPLE_DIRECTION_DEG: float = 45.0
"""Directions of the network examples span -this..this degrees."""

DEFAULT_GRID: tuple[int, int] = (5, 5)
"""Directions x elevations of the regular grid of examples that train the built-in networks."""

DEFAULT_MARCH_PROTOTYPES: tuple[float, ...] = (0.5, 1.0)
"""Degrees of marching of the built-in "march" prototypes (a slight march is hard to tell from a walk)."""

DEFAULT_ARM_PROTOTYPES: dict[str, tuple[float, ...]] = {"walk": (1.8,), "run": (1.8,)}
"""Arm-swing scales (:attr:`~vision_motion.walker.WalkerParams.arm_amplitude` x this) of extra prototypes of a style at
:data:`DEFAULT_PROTOTYPE_VIEWS` (march: at :data:`DEFAULT_MARCH_PROTOTYPES`), so that the class spans wide arm swings (a
wide-arm walk read as march otherwise: ``scripts/eval_generalisation.py`` section 4; the runs' keep the held-out real
runs' and walks' probabilities calibrated, section 2); they stay out of the centroid reference (:func:`reference_prototypes`)."""

DEFAULT_RUN_BLENDS: tuple[float, ...] = (1.0,)
""":attr:`~vision_motion.walker.WalkerParams.run_blend` of extra run prototypes at :data:`DEFAULT_PROTOTYPE_VIEWS`
(the canonical walker running with a real runner's joint curves), so that the run class spans real runs' longer
push-off and earlier arm swing (``scripts/measure_run_kinematics.py``); they stay out of the centroid reference
(:func:`reference_prototypes`), like the wide-arm ones. A model built without :data:`RUN_REAL_SUBJECT` has none."""

RUN_REAL_SUBJECT: str = "cmu09"
"""The real subject the walker's ``run_real`` anchor is fitted to: a model built without this subject
(``exclude_subjects``) has no run-blend prototypes or members, so its held-out score is a stranger's."""

DEFAULT_MARCH_EXAMPLES: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
"""Degrees of marching of the examples that train the built-in march networks."""

DEFAULT_POPULATION: int = 40
"""Seeded members of the walker population per style, at random views, added to
the network examples so that the networks see body and cadence variation
(measured by ``scripts/bench_recognition.py``)."""

DEFAULT_MIRROR_STYLES: tuple[str, ...] = ("walk", "run", "march")
"""Styles of the built-in model whose estimates average the input with its
:func:`~vision_motion.model.mirror_body` (``mirror_styles`` of
:class:`~vision_motion.model.MorphableModel`): the walker's walk, run and march
are left/right symmetric, its limp is not. A real subject's gait reads as a view
offset that is largely the same in its mirror image and cancels (measured by
``scripts/eval_real_motion.py`` section b and ``scripts/bench_recognition.py``)."""

DEFAULT_HIP_AMPLITUDES: dict[str, tuple[float, float]] = {"run": (1.0, 1.5)}
"""Range of ``WalkerParams.hip_amplitude`` the population members of a style draw (``sample_params(hip_amplitude=)``;
other styles: the canonical 1): the canonical run strides like a walk, a real runner sweeps the thigh further
(a shippable real run's ankle excursion), so the run networks see real strides (the held-out real run's heading:
``scripts/eval_generalisation.py`` section 1; the population's speeds beside the real runs': section 5)."""

DEFAULT_SEED: int = 20000
"""Seed of the built-in model's population examples."""

DEFAULT_CALIBRATION_POPULATION: int = 10
"""Held-out population members per style (seeds after the training ones) in the built-in model's calibration set."""

CALIBRATION_SEED_OFFSET: int = 1000
"""The calibration members' seeds start at ``DEFAULT_SEED + CALIBRATION_SEED_OFFSET`` (never a training seed)."""

CALIBRATION_DATA: Path = Path(__file__).resolve().parent / "data" / "calibration_real.npz"
"""Patterns of real people (CMU subjects 07 and 09, biomechZoo; licences that allow shipping them, credits in
``data/NOTICE.md``) rendered to marker video and tracked, written by ``scripts/make_calibration_set.py``; those of
the subjects outside :data:`REAL_TRAINING_SUBJECTS` calibrate the built-in model."""


def _view_pattern(style: str, direction: float, elevation: float, march_degree: float, random_state: Any = None,
                  hip_amplitude: Any = None, arm_amplitude: float = 1.0, run_blend: Any = None) -> Pattern:
    """:func:`vision_motion.walker.walker_pattern` at any direction in [-90, 90] (it accepts -45..45).

    Same construction (parallel projection of the body joints at the step
    phases, hip at the origin, mean hip-head distance 1); identical to
    ``walker_pattern`` inside its range.
    """
    direction = check_number(direction, "direction", low=-MAX_VIEW_ANGLE, high=MAX_VIEW_ANGLE)
    return projected_pattern(style, direction, elevation, march_degree, random_state, hip_amplitude, arm_amplitude, run_blend)


def default_training_set(example_direction_deg: float | None = None, population: int | None = None, *, real: bool | None = None,
                         exclude_subjects: Iterable[str] | None = None) -> tuple[list[Pattern], np.ndarray]:
    """The synthetic training set of :func:`default_model` and its prototype mask.

    Prototypes: every style at the views of :data:`DEFAULT_PROTOTYPE_VIEWS`
    (canonical walker; marching at :data:`DEFAULT_MARCH_PROTOTYPES`).
    Network examples: every style on a regular grid of directions and
    elevations (:data:`DEFAULT_GRID`; marching at
    :data:`DEFAULT_MARCH_EXAMPLES`) and :data:`DEFAULT_POPULATION` seeded
    population members per style at random views (runs with the wider strides
    of :data:`DEFAULT_HIP_AMPLITUDES`); the extra wide-arm prototypes
    (:data:`DEFAULT_ARM_PROTOTYPES`) and real-runner prototypes
    (:data:`DEFAULT_RUN_BLENDS`, none without :data:`RUN_REAL_SUBJECT`). Under parallel projection a walk heading
    ``d`` degrees toward the camera is the same pattern as a camera at azimuth
    ``d``, so every pattern carries both ``direction_deg = azimuth_deg = d``.
    Denser prototype sets classify no better, estimate worse and cost more per
    pattern (measured by ``scripts/bench_recognition.py``).

    Parameters
    ----------
    example_direction_deg : float, optional
        The network examples (not the prototypes) span directions
        -this..this degrees (default :data:`DEFAULT_EXAMPLE_DIRECTION_DEG`).
    population : int, optional
        Population members per style (default :data:`DEFAULT_POPULATION`).
    real : bool, optional
        Append the shipped real training patterns (:func:`real_training_patterns`) as network examples
        (default :data:`DEFAULT_REAL_EXAMPLES`).
    exclude_subjects : collection of str, optional
        Real subjects (``meta["subject"]``) left out, e.g. to evaluate the model on them.

    Returns
    -------
    patterns : list of Pattern
        Prototypes first, then the network examples.
    prototypes : ndarray of bool, shape (len(patterns),)
    """
    dmax = DEFAULT_EXAMPLE_DIRECTION_DEG if example_direction_deg is None else float(example_direction_deg)
    n_pop = DEFAULT_POPULATION if population is None else check_number(population, "population", low=0, integer=True)
    pats, proto = [], []

    def add(style: str, d: float, e: float, m: float, is_proto: bool, arm: float = 1.0, blend: float | None = None) -> None:
        p = _view_pattern(style, d, e, m, arm_amplitude=arm, run_blend=blend)
        params = {"direction_deg": d, "azimuth_deg": d, "elevation_deg": e}
        if style == "march":
            params["march_degree"] = m
        pats.append(p.replace(params=params, meta={**p.meta, **({"arm_scale": arm} if arm != 1.0 else {})}))
        proto.append(is_proto)

    for style in STYLES:
        for m in (DEFAULT_MARCH_PROTOTYPES if style == "march" else (0.0,)):
            for d, e in DEFAULT_PROTOTYPE_VIEWS:
                add(style, d, e, m, True)
    for style in STYLES:
        for arm in DEFAULT_ARM_PROTOTYPES.get(style, ()):
            for m in (DEFAULT_MARCH_PROTOTYPES if style == "march" else (0.0,)):
                for d, e in DEFAULT_PROTOTYPE_VIEWS:
                    add(style, d, e, m, True, arm)
    exclude = check_subjects(exclude_subjects)
    for blend in DEFAULT_RUN_BLENDS if RUN_REAL_SUBJECT not in exclude else ():
        for d, e in DEFAULT_PROTOTYPE_VIEWS:
            add("run", d, e, 0.0, True, blend=blend)
    rng = np.random.default_rng(DEFAULT_SEED)
    for style in STYLES:
        for k in range(n_pop):
            d, e = (float(v) for v in rng.uniform([-dmax, -25.0], [dmax, 25.0]))
            m = float(rng.uniform(0.25, 1.0)) if style == "march" else 0.0
            p = _view_pattern(style, d, e, m, DEFAULT_SEED + k, DEFAULT_HIP_AMPLITUDES.get(style))
            params = {"direction_deg": d, "azimuth_deg": d, "elevation_deg": e, **({"march_degree": m} if style == "march" else {})}
            pats.append(p.replace(params=params, meta={**p.meta, "subject": f"population-{DEFAULT_SEED + k}"}))
            proto.append(False)
    dirs = np.linspace(-dmax, dmax, DEFAULT_GRID[0])
    elevs = np.linspace(-25.0, 25.0, DEFAULT_GRID[1])
    for style in STYLES:
        for m in (DEFAULT_MARCH_EXAMPLES if style == "march" else (0.0,)):
            for d in dirs:
                for e in elevs:
                    add(style, float(d), float(e), m, False)
    if DEFAULT_REAL_EXAMPLES if real is None else real:  # the real examples (a hook kept apart from the synthetic recipe above)
        extra = real_training_patterns(exclude_subjects)
        pats += extra
        proto += [False] * len(extra)
    else:
        check_subjects(exclude_subjects)
    return pats, np.array(proto)


def reference_prototypes(pats: list[Pattern], prototypes: Any) -> np.ndarray:
    """Mask (len(pats),) of the prototypes that make the built-in centroid reference: all but the wide-arm and real-run ones.

    The extra prototypes of :data:`DEFAULT_ARM_PROTOTYPES` (``meta["arm_scale"]``) and :data:`DEFAULT_RUN_BLENDS`
    (``meta["run_blend"]``) widen their classes without moving the reference every pattern is put in correspondence
    with (``reference_prototypes`` of :meth:`MorphableModel.fit`).
    """
    return np.asarray(prototypes, bool) & np.array([not _extra_prototype(p) for p in pats])


def _extra_prototype(p: Pattern) -> bool:
    return "arm_scale" in p.meta or "run_blend" in p.meta


def prototype_names(pats: list[Pattern], prototypes: Any) -> list[str]:
    """Names of the prototypes among ``pats``: :meth:`MorphableModel.fit`'s defaults, a wide-arm one suffixed ``_arm<scale>``, a real-run one ``_real<blend>``."""
    out = []
    for p in (p for p, q in zip(pats, np.asarray(prototypes, bool)) if q):
        name = _default_names([p.label], [p.params])[0]
        out.append(name + (f"_arm{p.meta['arm_scale']:g}" if "arm_scale" in p.meta else "")
                   + (f"_real{p.meta['run_blend']:g}" if "run_blend" in p.meta else ""))
    return out


def training_groups(pats: list[Pattern]) -> list[str]:
    """The subject of each training pattern: its ``meta["subject"]`` (population members), else the canonical walker."""
    return [str(p.meta.get("subject", "canonical")) for p in pats]


def real_calibration_patterns(path: Path | None = None) -> list[Pattern]:
    """The shipped real patterns (:data:`CALIBRATION_DATA`; none when the file is absent), label, params and provenance in each."""
    return load_patterns(CALIBRATION_DATA if path is None else path)


def default_calibration_set(population: int | None = None, real: bool = True, *, exclude_subjects: Iterable[str] | None = None) -> list[Pattern]:
    """The built-in model's held-out calibration patterns: unseen population members and the shipped real patterns.

    :data:`DEFAULT_CALIBRATION_POPULATION` members per style with seeds no
    training pattern uses (drawn as the training ones, :data:`DEFAULT_HIP_AMPLITUDES`), at random views (directions -45..45, elevations
    -25..25, marching degrees 0.25..1), then :func:`real_calibration_patterns`
    of the subjects that do not train the model (not in
    :data:`REAL_TRAINING_SUBJECTS` when :data:`DEFAULT_REAL_EXAMPLES` is on)
    and not in ``exclude_subjects``.
    """
    skip = (REAL_TRAINING_SUBJECTS if DEFAULT_REAL_EXAMPLES else frozenset()) | check_subjects(exclude_subjects)
    n_pop = DEFAULT_CALIBRATION_POPULATION if population is None else check_number(population, "population", low=0, integer=True)
    rng = np.random.default_rng(DEFAULT_SEED + CALIBRATION_SEED_OFFSET)
    out = []
    for style in STYLES:
        for k in range(n_pop):
            d, e = (float(v) for v in rng.uniform([-DEFAULT_EXAMPLE_DIRECTION_DEG, -25.0], [DEFAULT_EXAMPLE_DIRECTION_DEG, 25.0]))
            m = float(rng.uniform(0.25, 1.0)) if style == "march" else 0.0
            seed = DEFAULT_SEED + CALIBRATION_SEED_OFFSET + k
            p = _view_pattern(style, d, e, m, seed, DEFAULT_HIP_AMPLITUDES.get(style))
            params = {"direction_deg": d, "azimuth_deg": d, "elevation_deg": e, **({"march_degree": m} if style == "march" else {})}
            out.append(p.replace(params=params, meta={**p.meta, "subject": f"population-{seed}"}))
    return out + ([p for p in real_calibration_patterns() if p.meta.get("subject") not in skip] if real else [])


CACHE_ENV: str = "VISION_MOTION_CACHE_DIR"
"""Environment variable naming the cache folder; ``off`` (or empty) disables the disk cache."""

_MODEL_SOURCES: tuple[str, ...] = ("walker", "camera", "containers", "markers", "correspondence", "_correspondence_kernel", "_numeric",
                                   "weights", "recognition", "model", "symmetry")
"""Modules whose code shapes the built-in model: the source of each (every file of a subpackage) is part of the cache key
(with the shipped real patterns, :data:`CALIBRATION_DATA` and :data:`REAL_TRAINING_DATA`).
A name that is no longer a module (moved into one of the hashed subpackages) is skipped."""


def default_model_cache_dir() -> Path | None:
    """Folder of the built-in model's disk cache, or None when disabled.

    ``$VISION_MOTION_CACHE_DIR`` if set (``off`` disables), else
    ``$XDG_CACHE_HOME/vision_motion`` or ``~/.cache/vision_motion``. The entry
    is named by the package version and a hash of the source of every module
    that shapes the model, so a code change never loads a stale model.
    """
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "vision_motion"


def _source_files(name: str) -> list[Path]:
    """The source file of module ``vision_motion.<name>``, or every ``.py`` file of the subpackage, sorted."""
    spec = importlib.util.find_spec(f"vision_motion.{name}")
    if spec is None:
        return []
    if spec.submodule_search_locations:
        return sorted(p for loc in spec.submodule_search_locations for p in Path(loc).rglob("*.py"))
    return [Path(spec.origin)]


def _default_model_key(exclude_subjects: frozenset[str] = frozenset()) -> str:
    h = hashlib.sha1(__version__.encode())
    for name in _MODEL_SOURCES:
        for path in _source_files(name):
            h.update(path.read_bytes())
    for data in (CALIBRATION_DATA, REAL_TRAINING_DATA):
        if data.is_file():
            h.update(data.read_bytes())
    key = f"default-model-{__version__}-{h.hexdigest()[:16]}"
    if exclude_subjects:
        key += "-without-" + hashlib.sha1("\n".join(sorted(exclude_subjects)).encode()).hexdigest()[:10]
    return key


def _cached_default_model(folder: Path) -> MorphableModel | None:
    """The model of a cache entry, or None when there is none or it is damaged (then it is rebuilt, with a warning)."""
    if not os.path.lexists(folder):
        return None
    if not (folder / JSON_NAME).is_file():
        log.warning("ignoring a damaged cached model in %s (no %s); rebuilding it", folder, JSON_NAME)
        return None
    try:
        return load_model(folder)
    except Exception as exc:  # noqa: BLE001 -- whatever a damaged entry raises (BadZipFile, OSError ...), rebuild it
        log.warning("ignoring a damaged cached model in %s (%s: %s); rebuilding it", folder, exc.__class__.__name__, exc)
        return None


def _discard(path: Path) -> None:
    """Remove a damaged cache entry (a file, a link or a folder), first renamed so that no reader sees it half removed."""
    aside = path.with_name(f".{path.name}.damaged-{os.getpid()}")
    os.replace(path, aside)
    if aside.is_dir() and not aside.is_symlink():
        shutil.rmtree(aside, ignore_errors=True)
    else:
        aside.unlink()


def _write_cache(model: MorphableModel, folder: Path) -> None:
    """Write (or replace, atomically) the cache entry; a failure only warns (a read-only home must not stop recognition)."""
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        if os.path.lexists(folder) and not (folder.is_dir() and not folder.is_symlink() and (folder / JSON_NAME).is_file()):
            _discard(folder)  # an entry save_model would not replace
        model.save(folder)
    except (OSError, InputError) as exc:
        log.warning("could not cache the built-in model in %s: %s", folder, exc)


@functools.lru_cache(maxsize=1)
def default_model() -> MorphableModel:
    """The built-in model, built deterministically from the synthetic walker on first use.

    It recognises ``walk``, ``run``, ``limp`` and ``march`` and estimates
    ``direction_deg`` (-45..45, + = toward the camera) and ``elevation_deg``
    (-25..25) for every style and ``march_degree`` (0..1) for marching. A
    hip-centred, scale-normalised pattern cannot tell the walker's heading from
    the camera's side rotation, so ``azimuth_deg`` reports the same side
    rotation: read ``direction_deg`` for a walker heading obliquely past a fixed
    camera, ``azimuth_deg`` for a walker crossing the view of a rotated camera.
    Its walk, run and march estimates average the input with its mirror image
    (:data:`DEFAULT_MIRROR_STYLES`). It is calibrated on real people
    (:func:`default_calibration_set`); its networks learn from real people
    (:func:`real_training_patterns`) only with :data:`DEFAULT_REAL_EXAMPLES` on.
    Cached per process and on disk (see :func:`default_model_cache_dir`), so
    a command after the first one loads it instead of building it.
    Same as ``builtin_model()``.
    """
    return _load_or_build(frozenset())


@functools.lru_cache(maxsize=16)
def _held_out_model(exclude: frozenset[str]) -> MorphableModel:
    return _load_or_build(exclude)


def builtin_model(exclude_subjects: Iterable[str] | None = None) -> MorphableModel:
    """The built-in model built without the real subjects ``exclude_subjects`` (e.g. to evaluate it on them).

    Without exclusion it is :func:`default_model`. A subject left out trains
    none of the networks and calibrates nothing (:func:`default_training_set`,
    :func:`default_calibration_set`), so its clips are scored as a stranger's
    (leave-one-subject-out, ``scripts/eval_generalisation.py``). Cached per
    exclusion set, in the process and on disk.

    Parameters
    ----------
    exclude_subjects : collection of str, optional
        Subjects as in ``meta["subject"]`` of the shipped patterns (``"cmu07"``, ``"cmu09"``, ``"HC002D"`` ...).

    Returns
    -------
    MorphableModel
    """
    exclude = check_subjects(exclude_subjects)
    return default_model() if not exclude else _held_out_model(exclude)


def _load_or_build(exclude: frozenset[str]) -> MorphableModel:
    cache = default_model_cache_dir()
    folder = None if cache is None else cache / _default_model_key(exclude)
    if folder is not None:
        model = _cached_default_model(folder)
        if model is not None:
            return model
    pats, proto = default_training_set(exclude_subjects=exclude)
    model = MorphableModel(mirror_styles=DEFAULT_MIRROR_STYLES).fit(pats, prototypes=proto, groups=training_groups(pats),
                                                                    reference_prototypes=reference_prototypes(pats, proto),
                                                                    names=prototype_names(pats, proto))
    cal = default_calibration_set(exclude_subjects=exclude)
    model.calibrate(cal)
    from ..symmetry import default_limp_detector  # fitted on the same shippable patterns, never on evaluation data

    model.limp_detector_ = default_limp_detector([*pats, *cal])
    if folder is not None:
        _write_cache(model, folder)
    return model
