"""vision_motion.model._real_training and its hook in the built-in model: the shipped real training examples, the
subject exclusion, the training/calibration split and the cache key; scripts/make_real_training_set.py.

Shipped data: CMU Graphics Lab Motion Capture Database ("The data used in this project was obtained from
mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217.") and the biomechZoo sample study
(Apache-2.0; Dixon et al., Comput. Methods Programs Biomed. 140, 2017); credits in vision_motion/model/data/NOTICE.md.
"""
from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest

from vision_motion import model as M
from vision_motion.containers import N_STEPS
from vision_motion.markers import N_MARKERS
from vision_motion.errors import InputError
from vision_motion.markers import HEAD, HIP

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
SHIPPABLE = {"cmu", "biomechzoo"}


def _script():
    spec = importlib.util.spec_from_file_location("make_real_training_set", ROOT / "scripts" / "make_real_training_set.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_shipped_training_patterns_are_labelled_real_gaits_of_the_training_subjects():
    pats = M.real_training_patterns()
    assert len(pats) >= 40
    assert {p.meta["subject"] for p in pats} == set(M.REAL_TRAINING_SUBJECTS)
    assert {p.meta["source"] for p in pats} <= SHIPPABLE  # never an evaluation-only source
    assert {p.label for p in pats} == {"walk", "run"}
    for p in pats:
        assert p.points.shape == (N_STEPS, N_MARKERS, 2) and np.isfinite(p.points).all()
        assert set(p.params) == {"direction_deg", "azimuth_deg", "elevation_deg"}
        assert p.params["direction_deg"] == p.params["azimuth_deg"]
        assert np.allclose(p.points[:, HIP], 0.0, atol=2e-3)  # hip-centred (float16 storage)
        assert 0.2 < p.period_s < 2.0
    # a normalised cycle: mean hip-head distance 1 (make_pattern's scale)
    hh = np.mean([np.linalg.norm(p.points[:, HEAD] - p.points[:, HIP], axis=-1).mean() for p in pats])
    assert hh == pytest.approx(1.0, abs=0.05)
    dirs = {p.params["direction_deg"] for p in pats}
    elevs = {p.params["elevation_deg"] for p in pats}
    assert min(dirs) == -45.0 and max(dirs) == 45.0 and min(elevs) == 0.0 and max(elevs) == 20.0
    assert {p.meta["kind"] for p in pats} == {"tracked"}  # the product's path (rendered, tracked)
    size = M.REAL_TRAINING_DATA.stat().st_size
    assert size < 400_000, size  # package data stays small


def test_exclude_subjects_leaves_out_exactly_those_subjects():
    every = M.real_training_patterns()
    less = M.real_training_patterns(exclude_subjects={"cmu09", "HC002D"})
    assert {p.meta["subject"] for p in less} == set(M.REAL_TRAINING_SUBJECTS) - {"cmu09", "HC002D"}
    assert len(every) - len(less) == sum(p.meta["subject"] in ("cmu09", "HC002D") for p in every) > 0
    assert [p.meta["tag"] for p in M.real_training_patterns(subjects={"cmu09"})] == [p.meta["tag"] for p in every if p.meta["subject"] == "cmu09"]
    with pytest.raises(InputError, match="exclude_subjects: expected a collection of subject names"):
        M.real_training_patterns(exclude_subjects="cmu07")
    with pytest.raises(InputError, match="exclude_subjects: expected a collection of subject names"):
        M.builtin_model("cmu07")


def test_missing_file_gives_no_patterns(tmp_path):
    assert M.load_patterns(tmp_path / "absent.npz") == []


def test_default_training_set_appends_the_real_examples_as_network_examples():
    syn, syn_proto = M.default_training_set(real=False)
    pats, proto = M.default_training_set(real=True)
    real = M.real_training_patterns()
    assert len(pats) == len(syn) + len(real)
    assert proto.sum() == syn_proto.sum() and not proto[len(syn):].any()  # examples, never prototypes
    assert [p.meta["tag"] for p in pats[len(syn):]] == [p.meta["tag"] for p in real]
    held, _ = M.default_training_set(real=True, exclude_subjects={"cmu09"})
    # without cmu09: its real examples and the run prototypes with the curves fitted to it (RUN_REAL_SUBJECT)
    fitted = sum("run_blend" in p.meta for p in pats)
    assert M.RUN_REAL_SUBJECT == "cmu09" and fitted == len(M.DEFAULT_RUN_BLENDS) * len(M.DEFAULT_PROTOTYPE_VIEWS) > 0
    assert len(held) == len(pats) - sum(p.meta["subject"] == "cmu09" for p in real) - fitted
    assert not any("run_blend" in p.meta for p in held)
    other, _ = M.default_training_set(real=True, exclude_subjects={"HC002D"})
    assert len(other) == len(pats) - sum(p.meta["subject"] == "HC002D" for p in real)
    assert "cmu09" not in M.training_groups(held) and "cmu09" in M.training_groups(pats)
    default, _ = M.default_training_set()
    assert len(default) == (len(pats) if M.DEFAULT_REAL_EXAMPLES else len(syn))


@pytest.mark.parametrize("real_examples", [False, True])
def test_calibration_patterns_are_never_of_a_training_subject(monkeypatch, real_examples):
    from vision_motion.model import _builtin

    monkeypatch.setattr(_builtin, "DEFAULT_REAL_EXAMPLES", real_examples)
    pats, _ = M.default_training_set()
    trained = {p.meta.get("subject") for p in pats}
    cal = M.default_calibration_set()
    real = [p for p in cal if p.meta.get("source") in SHIPPABLE]
    assert real, "the built-in model is calibrated on real people too"
    subjects = {p.meta["subject"] for p in real}
    assert not subjects & trained
    shipped = {p.meta["subject"] for p in M.real_calibration_patterns()}
    assert subjects == (shipped - set(M.REAL_TRAINING_SUBJECTS) if real_examples else shipped)
    one = sorted(subjects)[0]
    less = M.default_calibration_set(exclude_subjects={one})
    assert len(less) == len(cal) - sum(p.meta["subject"] == one for p in real)
    assert one not in {p.meta.get("subject") for p in less}


def test_cache_key_follows_the_real_data_and_the_exclusion(tmp_path, monkeypatch):
    from vision_motion.model import _builtin

    key = _builtin._default_model_key()
    assert _builtin._default_model_key(frozenset()) == key
    a = _builtin._default_model_key(frozenset({"cmu07"}))
    assert a != key and a.startswith(key) and a != _builtin._default_model_key(frozenset({"cmu09"}))
    copy = tmp_path / "training_real.npz"
    shutil.copy(M.REAL_TRAINING_DATA, copy)
    monkeypatch.setattr(_builtin, "REAL_TRAINING_DATA", copy)
    assert _builtin._default_model_key() == key
    with open(copy, "ab") as fh:
        fh.write(b"\0")
    assert _builtin._default_model_key() != key


def test_builtin_model_without_exclusion_is_the_default_model():
    assert M.builtin_model() is M.default_model()
    assert M.builtin_model(exclude_subjects=()) is M.default_model()


@pytest.mark.slow
def test_held_out_model_differs_and_is_cached(tmp_path, monkeypatch):
    from vision_motion.walker import walker_pattern

    monkeypatch.setenv(M.CACHE_ENV, str(tmp_path / "cache"))
    held = M.builtin_model(exclude_subjects={"cmu07"})
    assert M.builtin_model(exclude_subjects=["cmu07"]) is held
    full = M.default_model()
    assert held.calibration_ != full.calibration_  # calibrated without CMU 07's patterns
    probe = [walker_pattern("walk", azimuth=30.0, elevation=10.0)]
    assert held.analyse_batch(probe)[0]["label"] == full.analyse_batch(probe)[0]["label"] == "walk"


def test_script_refuses_a_folder_without_the_data(tmp_path, capsys):
    assert _script().main(["--shared", str(tmp_path), "--out", str(tmp_path / "x.npz")]) == 2
    assert "holds no mocap/ and gait/" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


@pytest.mark.slow
@pytest.mark.skipif(not (SHARED / "mocap" / "cmu-amc" / "09").is_dir(), reason="../shared motion capture not found")
def test_script_reproduces_a_shipped_pattern(tmp_path):
    """A shipped pattern is what the script writes from ../shared: CMU subject 09's run rendered, tracked, normalised."""
    mod = _script()
    old = M.real_training_patterns(subjects={"cmu09"})
    assert len(old) >= 5
    want = next(p for p in old if p.params["direction_deg"] == 15.0)
    clip = next(c for c in mod.real_clips(SHARED) if c["subject"] == "cmu09")
    e = want.params["elevation_deg"]
    tag, pat = mod.tracked_pattern((str(clip["path"]), "run", 15.0, e, mod.prototype_reference(), str(tmp_path), want.meta["tag"]))
    assert tag == want.meta["tag"] == f"cmu_{clip['path'].stem}_tracked_d+15_e{e:.0f}"
    assert np.allclose(pat.points, want.points, atol=2e-3)  # float16 storage
    assert pat.period_s == pytest.approx(want.period_s, rel=1e-6)


@pytest.mark.skipif(not (SHARED / "mocap" / "cmu-amc" / "09").is_dir(), reason="../shared motion capture not found")
def test_projected_patterns_are_labelled_views_of_the_clip():
    """--kind projected: every direction of CMU subject 09's run, each a moving cycle with the clip's period."""
    pats = _script().collect(SHARED, {"cmu09"})
    assert [p.params["direction_deg"] for p in pats[::3]] == list(_script().DIRECTIONS)
    assert {p.label for p in pats} == {"run"} and {p.meta["kind"] for p in pats} == {"projected"}
    periods = np.array([p.period_s for p in pats])
    assert np.ptp(periods) < 0.05 * periods.mean()  # one clip: one gait period whatever the view
