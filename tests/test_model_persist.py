"""Model folders as fit would have them (model/_persist) and the built-in model's disk cache (model/_builtin), issue 14."""
import json
import shutil

import numpy as np
import pytest

from test_model import _small_training
from vision_motion import model as mm
from vision_motion.errors import InputError


@pytest.fixture(scope="module")
def default():
    return mm.default_model()


@pytest.fixture(scope="module")
def small():
    args, kw = _small_training()
    return mm.MorphableModel().fit(*args, **kw)


def _edit_model(path, what):
    """Break one of fit's rules in a saved model folder."""
    h = json.loads((path / "model.json").read_text())
    if what == "one class":
        h["labels"] = [h["labels"][0]] * len(h["labels"])
        h["classes"] = [h["labels"][0]]
        h["networks"] = {k: v for k, v in h["networks"].items() if k == h["labels"][0]}
        h["cadence"] = None
    elif what == "duplicate names":
        h["names"][1] = h["names"][0]
    elif what in ("network width", "network examples"):
        data = dict(np.load(path / "model.npz"))
        key = next(iter(next(iter(h["networks"].values())).values()))["arrays"]
        X = data[f"{key}_X"]
        data[f"{key}_X"] = np.hstack([X, X[:, :1]]) if what == "network width" else X[:1]
        data[f"{key}_y"] = data[f"{key}_y"][: len(data[f"{key}_X"])]
        np.savez(path / "model.npz", **data)
    elif what == "network parameter":
        style = next(iter(h["networks"]))
        h["networks"][style]["speed"] = next(iter(h["networks"][style].values()))
    else:
        name, value = what.split("=")
        h["hyper_parameters"][name] = json.loads(value)
    (path / "model.json").write_text(json.dumps(h))


@pytest.mark.parametrize("what, match", [
    ("one class", r"a consistent model folder, got {folder} \(ValueError: prototypes of one style only"),
    ("duplicate names", r"a consistent model folder, got {folder} \(ValueError: prototype names not distinct"),
    ("network width", r"a consistent model folder, got {folder} \(InputError: network \w+/\w+ X: expected an array of shape \(n, 3\)"),
    ("network examples", r"a consistent model folder, got {folder} \(ValueError: network \w+/\w+ of 1 examples"),
    ("network parameter", r"a consistent model folder, got {folder} \(ValueError: network for unknown parameter 'speed'"),
    ("cadence_weight=1e308", r"hyper-parameters in the ranges fit allows in {folder}/model\.json, got cadence_weight: expected a value in \[0, 1000\], got 1e\+308"),
    ("sigma=1e-300", r"ranges fit allows in {folder}/model\.json, got sigma: expected a value in \[1e-06, 1000\]"),
    ("threshold=0.2", r"ranges fit allows in {folder}/model\.json, got threshold: expected a value in \[0.5, 1\)"),
    ('rbf_kernel="foo"', r"ranges fit allows in {folder}/model\.json, got rbf_kernel: expected one of 'thin_plate_spline'"),
    ('solver="X"', r"got solver: expected one of 'exact', 'CLARABEL'"),
    ("same_view=2", r"got same_view: expected a value in \[0, 1\]"),
    ('mirror_styles=["swim"]', r"got mirror_styles: expected styles of the prototypes \(run, walk\), got 'swim'"),
])
def test_load_refuses_a_model_that_breaks_fits_rules(tmp_path, small, what, match):
    import re

    path = small.save(tmp_path / "m")
    _edit_model(path, what)
    with pytest.raises(InputError, match="^model: expected .*" + match.format(folder=re.escape(str(path)))):
        mm.load_model(path)


def test_save_refuses_hyper_parameters_load_would_refuse(tmp_path, small):
    import copy

    with pytest.raises(InputError, match=r"cadence_weight: expected a value in \[0, 1000\]"):
        copy.copy(small).set_params(cadence_weight=1e308).save(tmp_path / "m")
    assert not (tmp_path / "m").exists()


def _damage_cache(folder, how):
    if how == "truncated npz":
        data = (folder / "model.npz").read_bytes()
        (folder / "model.npz").write_bytes(data[: len(data) // 2])
    elif how == "flipped byte":
        data = bytearray((folder / "model.npz").read_bytes())
        data[len(data) // 3] ^= 0xFF
        (folder / "model.npz").write_bytes(bytes(data))
    elif how == "no json":
        (folder / "model.json").unlink()
    elif how == "json is a folder":
        (folder / "model.json").unlink()
        (folder / "model.json").mkdir()
    elif how == "entry is a file":
        shutil.rmtree(folder)
        folder.write_bytes(b"junk")
    elif how == "deep json":
        (folder / "model.json").write_text("[" * 100000 + "]" * 100000)
    elif how == "empty npz":
        (folder / "model.npz").write_bytes(b"")


DAMAGES = ["truncated npz", "flipped byte", "no json", "json is a folder", "entry is a file", "deep json", "empty npz"]


@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # np.load leaks the file of a bad zip
def test_a_damaged_default_model_cache_is_rebuilt_with_a_warning(tmp_path, monkeypatch, caplog, default, how):
    """Whatever load raises on a damaged entry, the next command rebuilds it, says so, and rewrites the entry."""
    from vision_motion import model as M
    from vision_motion.model import _builtin

    monkeypatch.setenv(M.CACHE_ENV, str(tmp_path / "cache"))
    folder = tmp_path / "cache" / _builtin._default_model_key()
    folder.parent.mkdir()
    default.save(folder)
    _damage_cache(folder, how)
    fits = []

    class Quick:  # the rebuild itself is tested by test_default_model_disk_cache; here it returns the built model
        def __init__(self, **kw):
            pass

        def fit(self, *args, **kw):
            fits.append(1)
            return default

    monkeypatch.setattr(_builtin, "MorphableModel", Quick)
    M.default_model.cache_clear()
    try:
        with caplog.at_level("WARNING", logger="vision_motion"):
            assert M.default_model() is default
        assert fits == [1]
        assert f"ignoring a damaged cached model in {folder}" in caplog.text and "rebuilding it" in caplog.text
        assert M.load_model(folder).names_ == default.names_          # the entry is whole again
        assert not [p for p in folder.parent.iterdir() if p.name.startswith(".")]
    finally:
        M.default_model.cache_clear()


def test_trained_ranges_round_trip_and_old_folders_take_them_from_the_networks(tmp_path, small):
    path = small.save(tmp_path / "m")
    h = json.loads((path / "model.json").read_text())
    assert h["trained_ranges"] == small.trained_ranges_ == {s: {"direction_deg": [-30.0, 30.0], "elevation_deg": [-10.0, 10.0]}
                                                             for s in ("run", "walk")}
    assert mm.load_model(path).trained_ranges_ == small.trained_ranges_
    del h["trained_ranges"]  # a folder written before them
    (path / "model.json").write_text(json.dumps(h))
    assert mm.load_model(path).trained_ranges_ == small.trained_ranges_


@pytest.mark.parametrize("ranges, match", [
    ({"swim": {"direction_deg": [0.0, 1.0]}}, "trained range of unknown style 'swim'"),
    ({"walk": {"direction_deg": [1.0, 0.0]}}, r"trained range walk/direction_deg \[1.0, 0.0\]"),
    ({"walk": {"speed": [0.0, 1.0]}}, r"trained range walk/speed"),
])
def test_load_refuses_broken_trained_ranges(tmp_path, small, ranges, match):
    path = small.save(tmp_path / "m")
    h = json.loads((path / "model.json").read_text())
    h["trained_ranges"] = ranges
    (path / "model.json").write_text(json.dumps(h))
    with pytest.raises(InputError, match=r"a consistent model folder, got .*\(ValueError: " + match):
        mm.load_model(path)


def _network_outputs(model, C):
    return {(k, n): net.predict(C[:, : net.X_.shape[1]]) for k, d in model.networks_.items() for n, net in d.items()}


def test_saved_networks_load_without_a_refit_and_folders_without_coefficients_refit(tmp_path, small, monkeypatch):
    """The networks' coefficients round-trip exactly; a folder written before they were saved still loads (refitted)."""
    from vision_motion import recognition as rec

    path = small.save(tmp_path / "m")
    C = np.random.default_rng(5).dirichlet(np.ones(len(small.names_)), size=20)
    want = _network_outputs(small, C)
    with monkeypatch.context() as m:
        m.setattr(rec.RBFNetwork, "fit", lambda *a: pytest.fail("a saved network was refitted on loading"))
        loaded = mm.load_model(path)
    got = _network_outputs(loaded, C)
    assert list(got) == list(want) and len(want) >= 2
    for key in want:
        np.testing.assert_array_equal(got[key], want[key])
    h = json.loads((path / "model.json").read_text())
    for d in h["networks"].values():
        for spec in d.values():
            spec.pop("degree_used")
    (path / "model.json").write_text(json.dumps(h))
    data = {k: v for k, v in np.load(path / "model.npz").items() if not k.endswith(tuple(f"_{a}" for a in rec.FITTED_ARRAYS))}
    np.savez(path / "model.npz", **data)
    old = mm.load_model(path)
    for key, value in _network_outputs(old, C).items():
        np.testing.assert_array_equal(value, want[key])


def test_classifying_a_pattern_with_the_builtin_model_imports_no_scipy_interpolate(tmp_path, default):
    """Loading the cached built-in model restores its networks: no refit, so no scipy.interpolate (issue 15)."""
    import os
    import subprocess
    import sys

    from vision_motion.containers import save
    from vision_motion.model import _builtin
    from vision_motion.walker import walker_pattern

    assert mm.load_model(mm.default_model_cache_dir() / _builtin._default_model_key()).names_ == default.names_  # cached
    path = save(tmp_path / "walk.pattern.npz", walker_pattern("walk", azimuth=10.0, random_state=3))
    code = ("import json, sys\nfrom vision_motion.cli import main\n"
            f"assert main(['classify', {str(path)!r}, '--json', '-q']) == 0\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('scipy.interpolate'))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=dict(os.environ)).stdout
    result, modules = out.strip().rsplit("\n", 1)
    assert json.loads(result)["label"] == "walk"
    assert json.loads(modules) == []
