import json

import numpy as np
import pytest

from vision_motion import model as mm
from vision_motion import symmetry
from vision_motion.containers import N_STEPS, Pattern
from vision_motion.correspondence import correspond
from vision_motion.errors import InputError
from vision_motion.markers import N_MARKERS
from vision_motion.walker import STYLES, projected_pattern, walker_pattern


@pytest.fixture(scope="module")
def default():
    return mm.default_model()


def _small_training():
    """Walk and run at three views (prototypes) plus a 5 x 3 grid of directions x elevations (network examples)."""
    pats, proto = [], []
    for s in ("walk", "run"):
        for d in (-30.0, 0.0, 30.0):
            pats.append(walker_pattern(s, azimuth=d).replace(params={"direction_deg": d}))
            proto.append(True)
        for d in (-30.0, -15.0, 0.0, 15.0, 30.0):
            for e in (-10.0, 0.0, 10.0):
                pats.append(walker_pattern(s, azimuth=d, elevation=e).replace(params={"direction_deg": d, "elevation_deg": e}))
                proto.append(False)
    return (pats,), {"prototypes": np.array(proto)}


@pytest.fixture(scope="module")
def small():
    args, kw = _small_training()
    return mm.MorphableModel().fit(*args, **kw)


@pytest.mark.parametrize("style", ["walk", "run", "limp", "march"])
@pytest.mark.parametrize("seed", [11, 12])
def test_default_model_classifies_and_estimates(default, style, seed):
    rng = np.random.default_rng(seed)
    d, e = rng.uniform(-40, 40), rng.uniform(-20, 20)
    m = rng.uniform(0.6, 1.0) if style == "march" else 0.0
    pat = walker_pattern(style, azimuth=d, elevation=e, march_degree=m, random_state=seed)
    cls = default.classify(pat)
    assert cls["label"] == style
    assert cls["scores"][style] > 0.5
    assert np.isclose(sum(cls["scores"].values()), 1.0)
    assert set(cls["weights"]) == set(default.names_)
    w = np.array(list(cls["weights"].values()))
    assert (w >= 0).all() and np.isclose(w.sum(), 1.0)
    est = default.estimate(pat)
    assert set(est) == {"label", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree", *mm.INTERVAL_KEYS, "probability", "warnings",
                        "limp_probability"}
    # the built-in limp detector (fitted on walks and limps): the walker's limp is clearly asymmetric, its walk clearly not
    assert 0.0 <= cls["limp_probability"] <= 1.0 and set(cls["asymmetry"]) == set(symmetry.FEATURE_NAMES)
    if style in ("walk", "limp"):
        assert (cls["limp_probability"] > 0.9) if style == "limp" else (cls["limp_probability"] < 0.1)
        assert not any("gait: limp probability" in w for w in cls["warnings"])
    # population members differ in body and cadence from the training walkers:
    # scripts/bench_recognition.py measures RMS 0.8-1.9 deg, max 5 deg over 120 of them
    assert abs(est["direction_deg"] - d) < 5.0
    assert abs(est["elevation_deg"] - e) < 5.0
    assert est["azimuth_deg"] == pytest.approx(est["direction_deg"])  # indistinguishable in a pattern
    if style == "march":
        assert abs(est["march_degree"] - m) < 0.15
    else:
        assert est["march_degree"] is None


def test_default_model_is_cached_and_deterministic(default):
    assert mm.default_model() is default
    pats, proto = mm.default_training_set()
    again = mm.MorphableModel().fit(pats, prototypes=proto, reference_prototypes=mm.reference_prototypes(pats, proto),
                                    names=mm.prototype_names(pats, proto))
    np.testing.assert_array_equal(again.proto_weights_, default.proto_weights_)
    assert again.names_ == default.names_


def test_prototypes_classify_as_themselves(default):
    res = default.analyse_batch(default.prototype_points_)
    assert [r["label"] for r in res] == default.labels_


def test_share_on_true_style_is_high_for_msrm_and_low_for_ls(small):
    pats = [walker_pattern(s, azimuth=a, random_state=i) for i, (s, a) in enumerate([("walk", -20), ("walk", 12), ("run", 5), ("run", 25)])]
    labels = np.array(small.labels_)
    for method, low, high in (("msrm", 0.9, 1.0 + 1e-9), ("ls", -np.inf, 0.9)):
        C = np.abs(small.weights(pats, method=method))
        share = [C[i, labels == p.label].sum() / C[i].sum() for i, p in enumerate(pats)]
        assert low <= np.mean(share) <= high, (method, share)


def test_unknown_when_no_class_passes(small):
    """A very wide sigma drives every D_k to the class share (1/2 here): below a 0.6 threshold."""
    import copy

    vague = copy.copy(small).set_params(sigma=50.0, threshold=0.6)  # analysis parameters: no refit
    vague.cadence_ = None  # the sigma alone: the walker's period would decide (cadence prior tests below)
    res = vague.classify(walker_pattern("walk"))
    assert res["label"] == "unknown"
    assert max(res["scores"].values()) <= 0.6
    assert small.classify(walker_pattern("walk"))["label"] == "walk"
    est = vague.estimate(walker_pattern("walk"))
    assert est["label"] == "unknown" and est["direction_deg"] is not None  # soft mix of both styles' networks


def test_save_load_round_trip(tmp_path, small):
    out = small.save(tmp_path / "m")
    assert sorted(p.name for p in out.iterdir()) == ["model.json", "model.npz"]
    loaded = mm.load_model(out)
    pats = [walker_pattern("walk", azimuth=7, elevation=3, random_state=3), walker_pattern("run", azimuth=-12, random_state=4)]
    for p in pats:
        a, b = loaded.analyse(p), small.analyse(p)
        assert a["label"] == b["label"] and list(a["weights"]) == list(b["weights"]) and list(a["scores"]) == list(b["scores"])
        # same arrays, same programme: equal up to the interior-point solver's accuracy
        np.testing.assert_allclose(list(a["weights"].values()), list(b["weights"].values()), atol=1e-8)
        np.testing.assert_allclose(list(a["scores"].values()), list(b["scores"].values()), atol=1e-8)
        for k in ("direction_deg", "elevation_deg"):
            assert a[k] == pytest.approx(b[k], abs=1e-6)
        assert a["march_degree"] is None and b["march_degree"] is None
    assert loaded.names_ == small.names_ and loaded.hyper_ == small.hyper_
    # saving again over the model folder replaces it atomically
    small.save(out)
    assert mm.load_model(out).names_ == small.names_
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_save_refuses_foreign_folder(tmp_path, small):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "keep.txt").write_text("x")
    with pytest.raises(InputError, match="output: expected a new folder, an empty folder or an existing model folder"):
        small.save(tmp_path / "data")
    assert (tmp_path / "data" / "keep.txt").read_text() == "x"


def _corrupt(path, what):
    if what == "json":
        (path / "model.json").write_text("{not json")
    elif what == "version":
        h = json.loads((path / "model.json").read_text())
        h["schema_version"] = 99
        (path / "model.json").write_text(json.dumps(h))
    elif what == "npz":
        (path / "model.npz").write_bytes(b"garbage" * 10)
    elif what == "no_npz":
        (path / "model.npz").unlink()
    elif what == "shapes":
        data = dict(np.load(path / "model.npz"))
        data["W"] = np.zeros((2, 2))
        np.savez(path / "model.npz", **data)
    elif what == "format":
        h = json.loads((path / "model.json").read_text())
        h["format"] = "something else"
        (path / "model.json").write_text(json.dumps(h))


@pytest.mark.parametrize("what,match", [
    ("json", "model: expected a valid JSON file"),
    ("version", "model: expected model schema version 1, got version 99"),
    ("npz", "model: expected a valid NPZ file"),
    ("no_npz", "model: expected a model folder with model.npz"),
    ("shapes", r"model: expected a consistent model folder.*W: expected an array of shape"),
    ("format", "model: expected a vision_motion model.json"),
])
def test_load_bad_model(tmp_path, small, what, match):
    path = small.save(tmp_path / "m")
    _corrupt(path, what)
    with pytest.raises(InputError, match=match):
        mm.load_model(path)


def test_load_missing_and_not_a_folder(tmp_path):
    with pytest.raises(InputError, match="model: expected an existing model folder"):
        mm.load_model(tmp_path / "nope")
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match=r"model: expected a model folder \(with model.json and model.npz\)"):
        mm.load_model(tmp_path / "f")


def test_fit_errors():
    walk = [walker_pattern("walk", azimuth=a) for a in (-10, 0, 10)]
    with pytest.raises(InputError, match="labels: expected prototypes of at least 2 styles"):
        mm.MorphableModel().fit(walk)
    with pytest.raises(InputError, match="labels: expected 3 labels"):
        mm.MorphableModel().fit(walk, labels=["walk", "run"])
    with pytest.raises(InputError, match=r"patterns: expected an array of shape \(n, 21, 12, 2\)"):
        mm.MorphableModel().fit(np.zeros((3, N_STEPS, N_MARKERS, 3)), labels=["a", "b", "a"])
    with pytest.raises(InputError, match="labels: expected style names other than 'unknown'"):
        mm.MorphableModel().fit(walk, labels=["walk", "unknown", "walk"])
    with pytest.raises(InputError, match="model: expected a fitted MorphableModel"):
        mm.MorphableModel().classify(walk[0])


def test_classify_wrong_shape(default):
    with pytest.raises(InputError, match=r"pattern: expected an array of shape \(21, 12, 2\), got shape \(20, 12, 2\)"):
        default.classify(np.zeros((N_STEPS - 1, N_MARKERS, 2)))


def test_synthesize_one_hot_and_names(default):
    i = default.names_.index("run_dir0_el0")
    one = np.eye(len(default.names_))[i]
    pat = default.synthesize(one)
    np.testing.assert_allclose(pat.points, default.prototype_points_[i], atol=1e-6)
    by_style = default.synthesize({"run": 1.0})
    np.testing.assert_allclose(by_style.points, pat.points)
    mix = default.synthesize({"walk": 0.5, "run": 0.5})
    assert isinstance(mix, Pattern)
    assert default.classify(mix)["label"] in ("walk", "run")
    with pytest.raises(InputError, match="weights: expected prototype names or styles of the model, got 'skip'"):
        default.synthesize({"skip": 1.0})
    with pytest.raises(InputError, match=rf"weights: expected an array of shape \({len(default.names_)},\)"):
        default.synthesize(np.ones(3))


def test_reference_is_centroid(default):
    c = correspond(default.reference, default.prototype_points_[0], default.hyper_["lam"], upsample=default.hyper_["upsample"])
    np.testing.assert_allclose(c.tau, default.proto_tau_[0], atol=1e-9)


# ---------------------------------------------------------------------------- CLI: train, classify, estimate, morph

from vision_motion import cli  # noqa: E402
from vision_motion.containers import save as save_container  # noqa: E402


@pytest.fixture
def run_pattern(tmp_path):
    path = tmp_path / "run.pattern.npz"
    save_container(path, walker_pattern("run", azimuth=15, elevation=-8, random_state=21))
    return path


def _json_out(capsys):
    return json.loads(capsys.readouterr().out)


def test_cli_classify_and_estimate_pattern(run_pattern, capsys):
    assert cli.main(["classify", str(run_pattern), "--json"]) == 0
    res = _json_out(capsys)
    assert set(res) == {"label", "scores", "weights", "probability", "probabilities", "fit_residual", "correspondence_cost",
                        "fit_quality", "warnings", "limp_probability", "asymmetry", "quality"} and res["label"] == "run"
    assert res["quality"] is None  # a pattern file has no tracks, hence no quality report
    assert np.isclose(sum(res["scores"].values()), 1.0)
    assert cli.main(["estimate", str(run_pattern), "--json"]) == 0
    est = _json_out(capsys)
    assert set(est) == {"label", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree", *mm.INTERVAL_KEYS, "probability", "warnings",
                        "limp_probability", "quality"} and est["quality"] is None
    assert est["limp_probability"] == res["limp_probability"] and 0.0 <= res["limp_probability"] <= 1.0
    assert abs(est["direction_deg"] - 15) < 4 and abs(est["elevation_deg"] + 8) < 4
    assert est["azimuth_deg"] == pytest.approx(est["direction_deg"]) and est["march_degree"] is None
    assert cli.main(["classify", str(run_pattern)]) == 0
    assert "label: run" in capsys.readouterr().out


def test_cli_with_saved_model_and_bad_models(tmp_path, small, run_pattern, capsys):
    good = small.save(tmp_path / "good")
    assert cli.main(["classify", str(run_pattern), "--model", str(good), "--json"]) == 0
    assert _json_out(capsys)["label"] == "run"
    cases = {"missing": ("nope", "model: expected an existing model folder")}
    bad = small.save(tmp_path / "v99")
    _corrupt(bad, "version")
    cases["version"] = ("v99", "expected model schema version 1, got version 99")
    broken = small.save(tmp_path / "broken")
    _corrupt(broken, "json")
    cases["corrupt"] = ("broken", "model: expected a valid JSON file")
    for name, (folder, msg) in cases.items():
        assert cli.main(["estimate", str(run_pattern), "--model", str(tmp_path / folder)]) == 2, name
        err = capsys.readouterr().err
        assert err.startswith("error: ") and msg in err and err.count("\n") == 1


def test_cli_pattern_of_wrong_shape(tmp_path, capsys):
    bad = tmp_path / "bad.pattern.npz"
    header = {"kind": "pattern", "schema_version": 1, "fields": {"label": None, "params": {}, "meta": {}}}
    np.savez(bad, points=np.zeros((N_STEPS - 1, N_MARKERS, 2)), header_json=np.array(json.dumps(header)))
    assert cli.main(["classify", str(bad)]) == 2
    assert "points: expected an array of shape (21, 12, 2), got shape (20, 12, 2)" in capsys.readouterr().err


def _labelled_folder(root, styles=("walk", "run"), views=(-30.0, 0.0, 30.0, -15.0, 15.0)):
    root.mkdir()
    rows = ["path,label,direction_deg,prototype"]
    for s in styles:
        for d in views:
            name = f"{s}_{int(d)}"
            save_container(root / f"{name}.pattern.npz", walker_pattern(s, azimuth=d))
            proto = d in (-30.0, 0.0, 30.0)
            (root / f"{name}.json").write_text(json.dumps({"label": s, "direction_deg": d, "prototype": proto}))
            rows.append(f"{name}.pattern.npz,{s},{d},{int(proto)}")
    (root / "manifest.csv").write_text("\n".join(rows) + "\n")
    return root


@pytest.mark.parametrize("source", ["folder", "manifest"])
def test_cli_train_then_estimate(tmp_path, run_pattern, capsys, source):
    root = _labelled_folder(tmp_path / "clips")
    arg = root if source == "folder" else root / "manifest.csv"
    assert cli.main(["train", str(arg), "-o", str(tmp_path / "model"), "--json", "-q"]) == 0
    summary = _json_out(capsys)
    assert summary["n_inputs"] == 10 and summary["n_prototypes"] == 6
    assert summary["networks"] == {"run": ["direction_deg"], "walk": ["direction_deg"]}
    assert cli.main(["estimate", str(run_pattern), "--model", str(tmp_path / "model"), "--json"]) == 0
    est = _json_out(capsys)
    assert est["label"] == "run" and abs(est["direction_deg"] - 15) < 4 and est["elevation_deg"] is None


@pytest.mark.parametrize("row,msg", [
    ("walk_0.pattern.npz,skip", "manifest.csv:2: expected a label among walk, run, limp, march, got 'skip'"),
    ("missing.pattern.npz,walk", "manifest.csv:2: expected an existing input file"),
    ("../outside.pattern.npz,walk", "manifest.csv:2: expected a path inside the manifest's folder"),
])
def test_cli_train_bad_manifest(tmp_path, capsys, row, msg):
    root = _labelled_folder(tmp_path / "clips", styles=("walk",), views=(0.0,))
    save_container(tmp_path / "outside.pattern.npz", walker_pattern("run"))
    (root / "manifest.csv").write_text("path,label\n" + row + "\n")
    assert cli.main(["train", str(root / "manifest.csv"), "-o", str(tmp_path / "model"), "-q"]) == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "model").exists()


def test_cli_train_folder_without_labels(tmp_path, capsys):
    root = tmp_path / "clips"
    root.mkdir()
    (root / "a.tracks.npz").write_bytes(b"x")
    assert cli.main(["train", str(root), "-o", str(tmp_path / "model"), "-q"]) == 2
    assert "expected a label sidecar a.json" in capsys.readouterr().err


@pytest.mark.parametrize("weights,msg", [
    ("walk=0.5,skip=0.5", "weights: expected prototype names or styles of the model, got 'skip'"),
    ("walk", "--weights: expected name=value pairs separated by commas, got 'walk'"),
    ("walk=half", "--weights: expected a number after 'walk=', got 'half'"),
])
def test_cli_morph_bad_weights(tmp_path, capsys, weights, msg):
    out = tmp_path / "m.mp4"
    assert cli.main(["morph", "--weights", weights, "-o", str(out)]) == 2
    assert msg in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_cli_morph_writes_video_and_pattern(tmp_path, capsys):
    from vision_motion.containers import load
    from vision_motion.tracking.video import read_video_info

    out = tmp_path / "m.mp4"
    assert cli.main(["morph", "--weights", "walk=0.5,run=0.5", "-o", str(out), "--cycles", "0.5", "--size", "96x96", "--json", "-q"]) == 0
    doc = _json_out(capsys)
    assert doc["weights"] == {"walk_dir0_el0": 0.5, "run_dir0_el0": 0.5}
    info = read_video_info(out)
    assert (info.width, info.height) == (96, 96) and info.n_frames == doc["n_frames"]
    pat = load(tmp_path / "m.pattern.npz", "pattern")
    np.testing.assert_allclose(pat.points, mm.default_model().synthesize({"walk": 0.5, "run": 0.5}).points)


def test_cli_morph_warns_when_unnatural(tmp_path, capsys):
    """Different styles at far-apart views (Table I: '-') are flagged; same view is not."""
    out = tmp_path / "m.mp4"
    common = ["-o", str(out), "--cycles", "0.25", "--size", "64x64", "--json"]
    assert cli.main(["morph", "--weights", "walk_dir-45_el0=0.5,run_dir45_el0=0.5", *common]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["naturalness"]["natural"] is False
    assert "flagged as unnatural" in cap.err
    assert cli.main(["morph", "--weights", "walk=0.5,run=0.5", *common]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["naturalness"]["natural"] is True and "unnatural" not in cap.err


@pytest.mark.slow
def test_cli_train_and_classify_rendered_clips(tmp_path, capsys):
    """End to end on video: render -> train from the clips' sidecars -> classify a new clip."""
    from vision_motion.render import render_clip

    clips = tmp_path / "clips"
    clips.mkdir()
    for style in ("walk", "run"):
        for az in (-20.0, 20.0):
            render_clip(clips / f"{style}_{az:+.0f}.mp4", style, azimuth=az, elevation=10.0, cycles=2.0, fps=25.0)
    test = tmp_path / "test.mp4"
    render_clip(test, "run", azimuth=12.0, elevation=8.0, cycles=2.0, fps=25.0, walker_seed=5)
    assert cli.main(["train", str(clips), "-o", str(tmp_path / "model"), "--json", "-q"]) == 0
    summary = _json_out(capsys)
    assert summary["n_prototypes"] == 4 and summary["classes"] == ["run", "walk"]
    assert cli.main(["classify", str(test), "--model", str(tmp_path / "model"), "--json", "-q"]) == 0
    assert _json_out(capsys)["label"] == "run"


def _same_results(a, b):
    assert [r["label"] for r in a] == [r["label"] for r in b]
    for ra, rb in zip(a, b):
        for key in ("scores", "weights"):
            assert ra[key] == pytest.approx(rb[key], abs=1e-6)
        for key in ("direction_deg", "elevation_deg", "march_degree"):
            assert (ra[key] is None and rb[key] is None) or ra[key] == pytest.approx(rb[key], abs=1e-4)


def test_default_model_disk_cache(tmp_path, monkeypatch):
    from vision_motion import model as M
    from vision_motion.model import _builtin

    monkeypatch.setenv(M.CACHE_ENV, str(tmp_path / "cache"))
    probe = np.stack([walker_pattern(s, azimuth=12.0, elevation=-7.0).points for s in ("walk", "run", "limp")])
    M.default_model.cache_clear()
    try:
        built = M.default_model()
        folder = tmp_path / "cache" / _builtin._default_model_key()
        assert (folder / M.JSON_NAME).is_file()
        M.default_model.cache_clear()
        loaded = M.default_model()
        assert loaded is not built
        _same_results(loaded.analyse_batch(probe), built.analyse_batch(probe))
        (folder / M.JSON_NAME).write_text("{broken")  # a damaged entry is rebuilt, not fatal
        M.default_model.cache_clear()
        rebuilt = M.default_model()
        _same_results(rebuilt.analyse_batch(probe), built.analyse_batch(probe))
        assert M.load_model(folder).names_ == built.names_
    finally:
        M.default_model.cache_clear()


@pytest.mark.parametrize("value, expected", [("off", None), ("", None), ("/x/y", "/x/y")])
def test_cache_dir_setting(monkeypatch, value, expected):
    from vision_motion import model as M

    monkeypatch.setenv(M.CACHE_ENV, value)
    got = M.default_model_cache_dir()
    assert (None if got is None else str(got)) == expected


# ---------------------------------------------------------------------- cadence prior


def _no_period(p):
    return p.replace(period_s=None)


def test_walker_patterns_carry_their_period():
    for s, seed in (("walk", None), ("run", 3)):
        p = walker_pattern(s, random_state=seed)
        assert p.period_s == pytest.approx(1.0 / p.meta["cadence_hz"])


def test_cadence_prior_fitted_from_training_periods(small):
    from vision_motion.walker import sample_params

    for s in ("walk", "run"):
        lp = np.log(1.0 / sample_params(s).cadence_hz)  # the fixture's canonical walkers: one period per class
        mu, sd = small.cadence_[s]
        assert mu == pytest.approx(lp)
        assert sd == mm.DEFAULT_CADENCE_SD_FLOOR  # identical periods: the floor


@pytest.mark.parametrize("style", ["walk", "run"])
def test_cadence_prior_changes_nothing_without_period(small, style):
    p = walker_pattern(style, azimuth=12.0, elevation=5.0, random_state=7)
    args, kw = _small_training()
    off = mm.MorphableModel(cadence_prior=False).fit(*args, **kw)
    a = small.analyse_batch([_no_period(p)])[0]
    b = small.analyse_batch(p.points[None])[0]  # arrays carry no period
    c = off.analyse_batch([p])[0]
    for r in (b, c):
        assert r["scores"] == a["scores"] and r["label"] == a["label"] and r["weights"] == a["weights"]
    assert off.cadence_ is None



def D_amb_odds(model, pattern):
    """walk : run odds of ``pattern`` by shape alone (no period)."""
    s = model.analyse_batch([pattern], periods=[None])[0]["scores"]
    return s["walk"] / s["run"]


@pytest.mark.parametrize("w", [None, 1.0, 0.0])
def test_cadence_prior_formula_and_direction(small, w):
    """A run-shaped pattern given a walk period (and vice versa): D'_k = D_k L_k^w / sum_j D_j L_j^w with the ratios of
    L_k^w capped at exp(cadence_cap), checked numerically (w = the default, plain Bayes, no prior)."""
    import copy

    if w is None:
        assert small.hyper_["cadence_weight"] == mm.DEFAULT_CADENCE_WEIGHT
    else:
        small = copy.copy(small).set_params(cadence_weight=w)
    w = small.hyper_["cadence_weight"]
    # a 50/50 morph is ambiguous in shape, so the period decides
    amb = small.synthesize({"walk": 0.5, "run": 0.5})
    cls = small.classes_
    for style in ("walk", "run", None):
        pats = [amb] if style is None else [walker_pattern(style, azimuth=10.0, random_state=5)]
        D0 = np.array([small.analyse_batch(pats, periods=[None])[0]["scores"][k] for k in cls])
        for T in (0.5, 0.71, 0.9, 1.11, 1.6):
            got = np.array([small.analyse_batch(pats, periods=[T])[0]["scores"][k] for k in cls])
            mu = np.array([small.cadence_[k][0] for k in cls])
            sd = np.array([small.cadence_[k][1] for k in cls])
            ll = w * (-((np.log(T) - mu) ** 2) / (2 * sd**2) - np.log(sd))
            L = np.exp(np.maximum(ll - ll.max(), -small.cadence_cap))  # capped: at most exp(cap) between two classes
            want = D0 * L / (D0 * L).sum()
            if np.isfinite(want).all() and (D0 * L).sum() > 1e-300:
                np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
            assert np.isclose(got.sum(), 1.0)
    if w == 0:
        return
    ia, ib = cls.index("walk"), cls.index("run")
    sw = small.analyse_batch([amb], periods=[1.0 / 0.9])[0]["scores"]
    sr = small.analyse_batch([amb], periods=[1.0 / 1.4])[0]["scores"]
    # the period decides the ambiguous shape, by at most exp(cadence_cap) in odds (D of the morph: about 0.23 walk)
    assert sw["walk"] > 0.5 and sr["run"] > 0.9, (sw, sr, ia, ib)
    assert sw["walk"] / sw["run"] <= np.exp(small.cadence_cap) * (1 + 1e-9) * D_amb_odds(small, amb)
    # the period is read from Pattern meta by default, and by analyse / classify
    assert small.analyse(amb.replace(period_s=1.0 / 1.4))["label"] == "run"
    assert small.classify(amb.replace(period_s=1.0 / 0.9))["label"] == "walk"


@pytest.mark.parametrize("T", [1e-6, 1e-3, 1e3, 1e9])
def test_cadence_prior_extreme_periods_no_nan(small, T):
    p = walker_pattern("run", azimuth=0.0)
    s = small.analyse_batch([p], periods=[T])[0]["scores"]
    v = np.array(list(s.values()))
    assert np.isfinite(v).all() and np.isclose(v.sum(), 1.0) and (v >= 0).all()


@pytest.mark.parametrize("periods, match", [
    ([0.0], "periods: expected positive finite gait periods"),
    ([-1.0], "periods: expected positive finite gait periods"),
    ([np.inf], "periods: expected positive finite gait periods"),
    ([1.0, 1.0], "periods: expected 1 periods"),
    (["x"], "periods: expected gait periods in seconds"),
])
def test_cadence_prior_bad_periods(small, periods, match):
    with pytest.raises(InputError, match=match):
        small.analyse_batch([walker_pattern("walk")], periods=periods)


def test_cadence_prior_off_when_a_class_has_no_period():
    pats = [walker_pattern("walk", azimuth=d) for d in (-20.0, 20.0)] + [_no_period(walker_pattern("run", azimuth=d)) for d in (-20.0, 20.0)]
    m = mm.MorphableModel().fit(pats)
    assert m.cadence_ is None
    p = walker_pattern("run", azimuth=5.0)
    assert m.analyse_batch([p], periods=[1.11])[0]["scores"] == m.analyse_batch([p])[0]["scores"] == m.analyse_batch(p.points[None])[0]["scores"]


def test_cadence_prior_save_load_round_trip(tmp_path, small):
    loaded = mm.load_model(small.save(tmp_path / "m"))
    assert loaded.cadence_ == small.cadence_
    amb = small.synthesize({"walk": 0.5, "run": 0.5})
    for T in (None, 0.7, 1.1):
        assert loaded.analyse_batch([amb], periods=[T])[0]["scores"] == pytest.approx(small.analyse_batch([amb], periods=[T])[0]["scores"], abs=1e-9)
    # a folder written before the prior (no "cadence", no cadence hyper-parameters) loads without it
    path = tmp_path / "m" / "model.json"
    h = json.loads(path.read_text())
    del h["cadence"]
    for k in ("cadence_prior", "cadence_sd_floor", "cadence_weight"):
        del h["hyper_parameters"][k]
    path.write_text(json.dumps(h))
    old = mm.load_model(tmp_path / "m")
    assert old.cadence_ is None
    assert old.analyse_batch([amb], periods=[0.7])[0]["scores"] == pytest.approx(small.analyse_batch([amb], periods=[None])[0]["scores"], abs=1e-9)
    h["cadence"] = {"walk": {"mu_log_period_s": 0.1, "sd_log_period_s": 0.0}}
    path.write_text(json.dumps(h))
    with pytest.raises(InputError, match="model: expected a consistent model folder"):
        mm.load_model(tmp_path / "m")


@pytest.mark.parametrize("kw, match", [
    ({"cadence_prior": "yes"}, "cadence_prior: expected True or False"),
    ({"cadence_sd_floor": 0.0}, "cadence_sd_floor"),
    ({"cadence_weight": -1.0}, "cadence_weight"),
])
def test_cadence_prior_bad_hyper_parameters(kw, match):
    with pytest.raises(InputError, match=match):
        mm.MorphableModel(**kw).fit([walker_pattern("walk"), walker_pattern("run")])


@pytest.mark.parametrize("style, d, e, m, seed", [("walk", 30.0, 10.0, 0.0, None), ("march", -20.0, 5.0, 0.5, 3),
                                                  ("run", 60.0, -25.0, 0.0, 7), ("limp", -60.0, 10.0, 0.0, 2)])
def test_view_pattern_is_walker_pattern_at_any_direction(style, d, e, m, seed):
    """Brute force: the parallel projection of the walker's joints, hip-centred, mean hip-head distance 1."""
    from vision_motion.camera import parallel_project
    from vision_motion.containers import step_phases
    from vision_motion.markers import HEAD, HIP
    from vision_motion.walker import body_joints, sample_params

    from vision_motion.model._builtin import _view_pattern

    p = _view_pattern(style, d, e, m, seed)
    pts = parallel_project(body_joints(style, step_phases(), march_degree=m, params=sample_params(style, seed)), azimuth=d, elevation=e)
    pts = pts - pts[:, HIP:HIP + 1]
    np.testing.assert_allclose(p.points, pts / np.linalg.norm(pts[:, HEAD] - pts[:, HIP], axis=-1).mean(), atol=1e-12)
    assert p.params["azimuth_deg"] == d and p.label == style
    assert p.period_s == walker_pattern(style, march_degree=m, random_state=seed).period_s
    if abs(d) <= 45:
        np.testing.assert_array_equal(p.points, walker_pattern(style, azimuth=d, elevation=e, march_degree=m, random_state=seed).points)


def test_default_training_examples_span_the_example_directions():
    pats, proto = mm.default_training_set()
    dirs = np.array([p.params["direction_deg"] for p, q in zip(pats, proto) if not q])
    assert dirs.min() == -mm.DEFAULT_EXAMPLE_DIRECTION_DEG and dirs.max() == mm.DEFAULT_EXAMPLE_DIRECTION_DEG
    pdirs = {p.params["direction_deg"] for p, q in zip(pats, proto) if q}
    assert pdirs == {d for d, _ in mm.DEFAULT_PROTOTYPE_VIEWS}
    narrow, _ = mm.default_training_set(45.0)
    assert max(abs(p.params["direction_deg"]) for p in narrow) == 45.0


@pytest.mark.parametrize("style, m", [("walk", 0.0), ("run", 0.0), ("march", 0.5)])
@pytest.mark.parametrize("d, e, seed", [(20.0, 10.0, None), (-35.0, -20.0, 4)])
def test_mirror_body_is_the_walker_at_the_opposite_view(style, m, d, e, seed):
    a = walker_pattern(style, azimuth=d, elevation=e, march_degree=m, random_state=seed).points
    b = walker_pattern(style, azimuth=-d, elevation=-e, march_degree=m, random_state=seed).points
    np.testing.assert_allclose(mm.mirror_body(a), b, atol=3e-3)  # the walker's gaits are left/right symmetric to 1e-4 (walk) .. 1.3e-3 (run)
    np.testing.assert_array_equal(mm.mirror_body(mm.mirror_body(a)), a)
    np.testing.assert_array_equal(mm.mirror_body(np.stack([a, b])), np.stack([mm.mirror_body(a), mm.mirror_body(b)]))


def test_mirror_body_of_a_limp_is_not_a_limp():
    a = walker_pattern("limp", azimuth=20.0, elevation=10.0).points
    b = walker_pattern("limp", azimuth=-20.0, elevation=-10.0).points
    assert np.abs(mm.mirror_body(a) - b).max() > 0.1


def test_mirror_body_rejects_other_shapes():
    with pytest.raises(InputError, match=r"points: expected patterns of shape \(\.\.\., "):
        mm.mirror_body(np.zeros((N_STEPS, N_MARKERS, 3)))


def test_mirror_styles_average_each_estimate_with_the_mirror_image(tmp_path):
    args, kw = _small_training()
    plain = mm.MorphableModel().fit(*args, **kw)
    mir = mm.MorphableModel(mirror_styles=["walk"]).fit(*args, **kw)
    pats = [walker_pattern("walk", azimuth=17.0, elevation=4.0, random_state=5), walker_pattern("run", azimuth=-12.0, random_state=6)]
    res, ref = mir.analyse_batch(pats), plain.analyse_batch(pats)
    mirrored = plain.analyse_batch([p.replace(points=mm.mirror_body(p.points)) for p in pats])
    assert [r["label"] for r in res] == ["walk", "run"]
    for r, q in zip(res, ref):  # classification is untouched
        assert r["scores"] == pytest.approx(q["scores"], abs=1e-12)
    assert res[0]["direction_deg"] == pytest.approx(0.5 * (ref[0]["direction_deg"] - mirrored[0]["direction_deg"]), abs=1e-9)
    assert res[0]["elevation_deg"] == pytest.approx(0.5 * (ref[0]["elevation_deg"] - mirrored[0]["elevation_deg"]), abs=1e-9)
    assert res[1]["direction_deg"] == pytest.approx(ref[1]["direction_deg"], abs=1e-12)  # run is not in mirror_styles
    assert abs(res[0]["direction_deg"] - 17.0) < 3.0
    loaded = mm.load_model(mir.save(tmp_path / "m"))
    assert loaded.hyper_["mirror_styles"] == ["walk"]
    assert loaded.analyse_batch(pats)[0]["direction_deg"] == pytest.approx(res[0]["direction_deg"], abs=1e-9)
    h = json.loads((tmp_path / "m" / "model.json").read_text())  # a folder written before mirror_styles: off
    del h["hyper_parameters"]["mirror_styles"]
    (tmp_path / "m" / "model.json").write_text(json.dumps(h))
    assert mm.load_model(tmp_path / "m").analyse_batch(pats)[0]["direction_deg"] == pytest.approx(ref[0]["direction_deg"], abs=1e-9)


def test_default_model_mirror_styles(default):
    assert default.hyper_["mirror_styles"] == sorted(mm.DEFAULT_MIRROR_STYLES)
    assert "limp" not in mm.DEFAULT_MIRROR_STYLES


@pytest.mark.parametrize("ms, match", [
    ("walk", "mirror_styles: expected a list of style names"),
    ([1], "mirror_styles: expected a list of style names"),
    (["jump"], r"mirror_styles: expected styles of the prototypes \(run, walk\)"),
])
def test_mirror_styles_bad_values(ms, match):
    with pytest.raises(InputError, match=match):
        mm.MorphableModel(mirror_styles=ms).fit([walker_pattern("walk"), walker_pattern("run")])


# ---------------------------------------------------------------------- typed results, the estimator API, the subpackage


def test_analysis_result_is_a_read_only_mapping_with_the_documented_dict(small):
    import dataclasses

    p = walker_pattern("walk", azimuth=10.0, random_state=3)
    res = small.analyse(p)
    assert isinstance(res, mm.AnalysisResult)
    d = res.to_dict()
    stable = ["label", "scores", "weights", "direction_deg", "azimuth_deg", "elevation_deg", "march_degree"]
    confidence = ["probability", "probabilities", "fit_residual", "correspondence_cost", "fit_quality", "warnings",
                  "direction_deg_interval", "azimuth_deg_interval", "elevation_deg_interval", "march_degree_interval",
                  "limp_probability", "asymmetry"]
    assert list(d) == stable + confidence  # the stable keys first, unchanged; the confidence after them
    assert list(d) == list(mm.RESULT_KEYS) and list(res) == list(d) and len(res) == len(d)
    assert list(mm.STABLE_KEYS) == stable and list(mm.CONFIDENCE_KEYS) == confidence
    assert dict(res) == d and res == d
    assert res["label"] == res.label == "walk" and res["scores"] == res.scores and res.get("nocad") is None
    assert small.classify(p) == {k: d[k] for k in ("label", "scores", "weights", "probability", "probabilities", "fit_residual",
                                                   "correspondence_cost", "fit_quality", "warnings", "limp_probability", "asymmetry")}
    assert small.estimate(p) == {k: d[k] for k in ("label", *mm.ESTIMATED_PARAMS, *mm.INTERVAL_KEYS, "probability", "warnings",
                                                   "limp_probability")}
    assert json.loads(json.dumps(d)) == d
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.label = "run"
    with pytest.raises(TypeError):
        res["label"] = "run"
    with pytest.raises(KeyError):
        res["nocad"]
    d["scores"]["walk"] = -1.0  # to_dict gives fresh dicts: the kept result is untouched
    assert small.analyse(p)["scores"]["walk"] != -1.0
    assert small.analyse_batch([p])[0] == res


def test_morphable_model_is_a_sklearn_estimator(small):
    from sklearn.base import clone

    params = small.get_params()
    assert set(params) == set(mm.PARAM_NAMES) and params["lam"] is None and params["upsample"] is None  # stored as given
    assert (small.lam_, small.upsample_, small.lambda_a_) == (small.hyper_["lam"], small.hyper_["upsample"], small.hyper_["lambda_a"])
    assert list(small.hyper_) == list(mm.PARAM_NAMES)
    fresh = clone(small)
    assert fresh.get_params() == params and not hasattr(fresh, "proto_weights_")
    hp = small.hyper_
    hp["sigma"] = 99.0  # a fresh dict: patching it changes nothing
    assert small.hyper_["sigma"] == mm.DEFAULT_SIGMA
    with pytest.raises(AttributeError):
        small.hyper_ = {}
    with pytest.raises(InputError, match="model: expected a fitted MorphableModel"):
        fresh.hyper_


def test_params_protocol_matches_sklearn_base_estimator():
    """The local mixin behaves as sklearn's BaseEstimator (get/set_params, clone, repr) without importing sklearn."""
    import subprocess
    import sys

    from sklearn.base import BaseEstimator, clone

    class Twin(BaseEstimator):  # the same constructor on sklearn's base class
        __init__ = mm.MorphableModel.__init__

    ours, theirs = mm.MorphableModel(sigma=2.0, mirror_styles=("walk",)), Twin(sigma=2.0, mirror_styles=("walk",))
    assert ours.get_params() == theirs.get_params() and list(ours.get_params()) == list(theirs.get_params())
    assert ours.get_params(deep=False) == theirs.get_params(deep=False)
    back = clone(ours)
    assert type(back) is mm.MorphableModel and back is not ours and back.get_params() == ours.get_params()
    assert ours.set_params(threshold=0.7, lam=0.2) is ours and theirs.set_params(threshold=0.7, lam=0.2) is theirs
    assert ours.get_params() == theirs.get_params() and ours.set_params() is ours
    with pytest.raises(ValueError, match="Invalid parameter 'nope'"):
        ours.set_params(nope=1)
    with pytest.raises(ValueError, match="Invalid parameter 'nope'"):
        theirs.set_params(nope=1)
    assert repr(ours) == repr(theirs).replace("Twin", "MorphableModel")
    assert repr(mm.MorphableModel()) == "MorphableModel()"
    code = "import sys, vision_motion.model; print('sklearn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_set_params_changes_the_analysis_of_a_fitted_model(small):
    import copy

    p = walker_pattern("run", azimuth=-5.0, random_state=2)
    before = small.analyse(p).to_dict()
    m = copy.copy(small)
    assert m.set_params(cadence_weight=0.0) is m
    assert m.analyse(p)["scores"] == pytest.approx(small.analyse_batch([p], periods=[None])[0]["scores"], abs=1e-12)  # w = 0: no prior
    assert m.set_params(cadence_weight=small.cadence_weight).analyse(p).to_dict() == before  # the kept result follows the parameters
    assert small.analyse(p).to_dict() == before
    with pytest.raises(InputError, match="sigma"):
        copy.copy(small).set_params(sigma=0.0).analyse(p)


def test_estimate_from_features_is_what_analyse_estimates(default):
    p = walker_pattern("walk", azimuth=20.0, elevation=-6.0, random_state=4)
    res = default.analyse(p)
    c, cm = default.correspond([p]), default.correspond(mm.mirror_body(p.points)[None])
    f, fm = (mm.field_rows(b.tau, b.xi, default.lambda_a_)[0] for b in (c, cm))
    assert default.estimate_from_features(f, res.scores, fm) == {k: res[k] for k in mm.ESTIMATED_PARAMS}
    assert np.array_equal(default.solver_.solve(c.tau, c.xi)[0], list(res.weights.values()))


def test_cadence_prior_pure_functions(small):
    periods = np.array([1.0, 1.1, np.nan, 0.7, 0.72])
    cad = mm.fit_cadence(["walk", "walk", "walk", "run", "run"], periods, ["run", "walk"], 0.08)
    lw = np.log([1.0, 1.1])
    assert cad["walk"] == pytest.approx((lw.mean(), max(lw.std(ddof=1), 0.08)))
    assert cad["run"] == pytest.approx((np.log([0.7, 0.72]).mean(), 0.08))  # the floor
    assert mm.fit_cadence(["walk", "run"], np.array([1.0, np.nan]), ["run", "walk"], 0.08) is None
    D = np.array([[0.5, 0.5], [0.3, 0.7]])
    per = mm.check_periods([0.71, None], 2)
    out = mm.combine_cadence(D, per, cad, ["run", "walk"], 1.0)
    assert out[0, 0] > 0.9 and np.array_equal(out[1], D[1]) and np.allclose(out.sum(1), 1.0)
    assert mm.combine_cadence(D, per, None, ["run", "walk"], 1.0) is D
    ll = mm.cadence_log_likelihood(cad, per, ["run", "walk"], 2.0)
    assert np.array_equal(ll[1], [0.0, 0.0]) and ll[0, 0] > ll[0, 1]
    Ds = np.array([[0.4, 0.6]])
    np.testing.assert_array_equal(small.combine_cadence(Ds, [0.8]),
                                  mm.combine_cadence(Ds, mm.check_periods([0.8], 1), small.cadence_, small.classes_, small.cadence_weight,
                                                     small.cadence_cap))


def _reference_capped_prior(D, T, cad, classes, w, cap):
    """combine_cadence written out for one row: D_k L_k^w with the log-ratios to the best class clipped at -cap."""
    mu = np.array([cad[k][0] for k in classes])
    sd = np.array([cad[k][1] for k in classes])
    ll = w * (-((np.log(T) - mu) ** 2) / (2 * sd**2) - np.log(sd))
    L = np.exp(np.maximum(ll - ll.max(), -cap))
    return D * L / (D * L).sum()


@pytest.mark.parametrize("cap", [3.0, mm.DEFAULT_CADENCE_CAP])
def test_capped_prior_cannot_make_a_confident_label_out_of_a_clear_shape_decision(rng, cap):
    """Random shape scores and periods 0.3-3 s: the capped prior equals the reference formula, keeps every label whose
    shape log-odds exceed the cap, and a label it overturns has log-odds against the shape's label at most
    cap - (the shape's log-odds), so below 0.9 whenever the shape's log-odds are above cap - log 9."""
    classes = ["limp", "march", "run", "walk"]
    cad = {"limp": (np.log(1.08), 0.146), "march": (np.log(1.15), 0.146), "run": (np.log(0.70), 0.146), "walk": (np.log(1.08), 0.146)}
    w = mm.DEFAULT_CADENCE_WEIGHT
    n = 4000
    logits = rng.normal(0.0, 6.0, (n, 4))
    D = np.exp(logits - logits.max(axis=1, keepdims=True))
    D /= D.sum(axis=1, keepdims=True)
    T = np.exp(rng.uniform(np.log(0.3), np.log(3.0), n))
    out = mm.combine_cadence(D, mm.check_periods(T, n), cad, classes, w, cap)
    ref = np.array([_reference_capped_prior(D[i], T[i], cad, classes, w, cap) for i in range(n)])
    np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-15)
    j0, j1 = D.argmax(axis=1), out.argmax(axis=1)
    rows = np.arange(n)
    logD = np.log(D)
    margin = logD[rows, j0] - np.max(np.where(np.eye(4, dtype=bool)[j0], -np.inf, logD), axis=1)  # shape log-odds vs the runner-up
    assert (j1[margin > cap] == j0[margin > cap]).all()
    flipped = j1 != j0
    assert flipped.sum() > 50 and (margin[flipped] <= cap).all()  # the prior does decide the ambiguous ones
    lo = np.log(out[rows, j1]) - np.log(out[rows, j0])
    shape_lo = logD[rows, j0] - logD[rows, j1]
    assert (lo[flipped] <= cap - shape_lo[flipped] + 1e-9).all()
    clear = flipped & (margin >= cap - np.log(9.0))
    assert clear.any() and (out[rows, j1][clear] < 0.9).all()


def test_default_cadence_spread_is_the_real_walks_spread():
    """The floor of the prior's spread is what it says: the spread of the shipped real walks' log period (CMU 07 and
    biomechZoo), wider than the synthetic population's, and it is what the built-in recipe fits with."""
    lw = np.log([p.period_s for p in mm.real_calibration_patterns() if p.label == "walk"])
    assert len(lw) >= 20
    assert mm.DEFAULT_CADENCE_SD_FLOOR == pytest.approx(lw.std(ddof=1), abs=5e-4)
    pop, _ = mm.default_training_set(population=10)
    synthetic = np.log([q.period_s for q in pop if q.label == "walk" and "subject" in q.meta])
    assert synthetic.std(ddof=1) < mm.DEFAULT_CADENCE_SD_FLOOR
    assert mm.MorphableModel().get_params()["cadence_sd_floor"] == mm.DEFAULT_CADENCE_SD_FLOOR


@pytest.mark.parametrize("style, degree", [("walk", 0.0), ("run", 0.0), ("limp", 0.0), ("march", 1.0), ("march", 0.5)])
def test_default_model_keeps_a_clear_shape_label_at_any_period(default, style, degree):
    """The built-in model's capped prior: an unseen walker (clear shape) keeps its label from 0.5 to 2 s per cycle, while
    an ambiguous walk/run morph follows the period, with D_k at most the cap's exp(cap) times its shape odds."""
    p = walker_pattern(style, azimuth=-30.0, elevation=8.0, march_degree=degree, random_state=4242)
    periods = np.linspace(0.5, 2.0, 16)
    res = default.analyse_batch([p.replace(period_s=float(T)) for T in periods])
    assert {r.label for r in res} == {style}
    if style != "walk":
        return
    amb = default.synthesize({"walk": 0.5, "run": 0.5})
    shape = default.analyse_batch([amb], periods=[None])[0].scores
    odds0 = shape["run"] / shape["walk"]
    for T, want in ((0.70, "run"), (1.10, "walk")):
        s = default.analyse_batch([amb], periods=[T])[0].scores
        assert max(s, key=s.get) == want
        odds = s["run"] / s["walk"]
        assert np.exp(-default.cadence_cap) * odds0 * (1 - 1e-9) <= odds <= np.exp(default.cadence_cap) * odds0 * (1 + 1e-9)


def test_default_model_key_hashes_every_file_of_the_model_subpackage(monkeypatch):
    from pathlib import Path

    from vision_motion.model import _builtin

    files = _builtin._source_files("model")
    assert {p.name for p in files} >= {"__init__.py", "_core.py", "_cadence.py", "_persist.py", "_builtin.py", "_result.py"}
    key = _builtin._default_model_key()
    read = Path.read_bytes
    for target in files:
        monkeypatch.setattr(Path, "read_bytes", lambda self, t=target: read(self) + (b"#" if self == t else b""))
        assert _builtin._default_model_key() != key, target.name
    monkeypatch.undo()
    assert _builtin._default_model_key() == key


def test_only_the_builtin_recipe_imports_the_simulator():
    import ast
    from pathlib import Path

    folder = Path(mm.__file__).parent
    for path in sorted(folder.glob("*.py")):
        mods = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                mods.add((node.module or "").split(".")[-1])
                mods.update(a.name for a in node.names)
            elif isinstance(node, ast.Import):
                mods.update(a.name.split(".")[-1] for a in node.names)
        simulator = mods & {"walker", "camera", "render"}
        assert not simulator or path.name == "_builtin.py", (path.name, simulator)


def test_fit_refuses_patterns_that_are_not_a_moving_cycle():
    pats = [walker_pattern("walk"), walker_pattern("run"), walker_pattern("run", azimuth=10)]
    still = np.broadcast_to(pats[1].points[0], pats[1].points.shape)
    with pytest.raises(InputError, match=r"^patterns\[2\]: expected a normalised moving gait cycle .*got no motion"):
        mm.MorphableModel().fit([pats[0], pats[1], pats[2].replace(points=still)])
    with pytest.raises(InputError, match=r"^patterns\[0\]: .*upside down"):
        mm.MorphableModel().fit(-np.stack([p.points for p in pats]), labels=["walk", "run", "run"])



def test_default_population_runs_draw_the_wider_strides():
    """The recipe's run members (training and calibration) are the seeded walkers with the hip amplitude drawn from
    DEFAULT_HIP_AMPLITUDES["run"]; the other styles' members keep the canonical thigh sweep."""
    from vision_motion.walker import projected_pattern, sample_params

    assert set(mm.DEFAULT_HIP_AMPLITUDES) == {"run"}
    low, high = mm.DEFAULT_HIP_AMPLITUDES["run"]
    assert low == 1.0 and high > low
    pats, proto = mm.default_training_set(population=3)
    cal = mm.default_calibration_set(population=2, real=False)
    for style in ("run", "walk"):
        members = [p for p, q in zip(pats, proto) if p.label == style and "subject" in p.meta] + [p for p in cal if p.label == style]
        assert len(members) == 5
        for p in members:
            seed = int(p.meta["subject"].split("-")[1])
            d, e = p.params["direction_deg"], p.params["elevation_deg"]
            want = projected_pattern(style, d, e, 0.0, seed, mm.DEFAULT_HIP_AMPLITUDES.get(style))
            np.testing.assert_allclose(p.points, want.points, atol=1e-12)
            plain = projected_pattern(style, d, e, 0.0, seed)
            differs = not np.allclose(p.points, plain.points, atol=1e-6)
            hip = sample_params(style, seed, hip_amplitude=mm.DEFAULT_HIP_AMPLITUDES.get(style)).hip_amplitude
            assert differs == (style == "run" and hip > low + 1e-3)
            assert (low <= hip <= high) if style == "run" else hip == 1.0


def _with_wide_arm_walks():
    """The small training set plus two walk prototypes with a wide arm swing, kept out of the reference."""
    (pats,), kw = _small_training()
    extra = [projected_pattern("walk", d, 0.0, 0.0, None, arm_amplitude=1.8).replace(params={"direction_deg": d}) for d in (-30.0, 30.0)]
    proto = np.r_[kw["prototypes"], True, True]
    return pats + extra, proto, np.r_[kw["prototypes"], False, False]


def test_reference_prototypes_keep_the_reference_and_the_networks_of_the_others(tmp_path, small):
    pats, proto, ref = _with_wide_arm_walks()
    m = mm.MorphableModel().fit(pats, prototypes=proto, reference_prototypes=ref)
    np.testing.assert_allclose(m.reference_.points, small.reference_.points, atol=1e-12)
    assert len(m.names_) == len(small.names_) + 2 and m.reference_mask_.tolist() == [True] * len(small.names_) + [False, False]
    np.testing.assert_allclose(m.proto_tau_[: len(small.names_)], small.proto_tau_, atol=1e-9)
    np.testing.assert_allclose(m.proto_xi_[: len(small.names_)], small.proto_xi_, atol=1e-9)
    assert [len(m.style_ls_[k][0]) for k in m.classes_] == [len(small.style_ls_[k][0]) for k in small.classes_]  # networks: 3 inputs each
    moved = mm.MorphableModel().fit(pats, prototypes=proto)  # default: every prototype makes the reference
    assert moved.reference_mask_.all() and not np.allclose(moved.reference_.points, small.reference_.points, atol=1e-3)
    loaded = mm.load_model(m.save(tmp_path / "m"))
    np.testing.assert_array_equal(loaded.reference_mask_, m.reference_mask_)
    test = [walker_pattern(s, azimuth=d, random_state=5) for s, d in (("walk", 12.0), ("run", -20.0))]
    for a, b in zip(loaded.analyse_batch(test), m.analyse_batch(test)):
        assert a["label"] == b["label"] and a["direction_deg"] == pytest.approx(b["direction_deg"], abs=1e-9)


def test_reference_prototypes_must_be_prototypes():
    pats, proto, ref = _with_wide_arm_walks()
    with pytest.raises(InputError, match="reference_prototypes: expected a subset of the prototypes, got 30 patterns that are not"):
        mm.MorphableModel().fit(pats, prototypes=proto, reference_prototypes=~proto)
    with pytest.raises(InputError, match="reference_prototypes: expected at least 1 prototype, got 0"):
        mm.MorphableModel().fit(pats, prototypes=proto, reference_prototypes=np.zeros(len(pats), bool))
    with pytest.raises(InputError, match=r"reference_prototypes: expected indices in \[0, 37\], got 0\.\.38"):
        mm.MorphableModel().fit(pats, prototypes=proto, reference_prototypes=[0, 38])


def test_default_model_reference_is_the_centroid_of_the_canonical_prototypes(default):
    from vision_motion.correspondence import centroid_reference

    pats, proto = mm.default_training_set()
    ref = mm.reference_prototypes(pats, proto)
    arms = sum(len(v) * len(mm.DEFAULT_PROTOTYPE_VIEWS) * (len(mm.DEFAULT_MARCH_PROTOTYPES) if k == "march" else 1)
               for k, v in mm.DEFAULT_ARM_PROTOTYPES.items())
    blends = len(mm.DEFAULT_RUN_BLENDS) * len(mm.DEFAULT_PROTOTYPE_VIEWS)
    extra = arms + blends
    assert arms > 0 and blends > 0 and proto.sum() - ref.sum() == extra == (~default.reference_mask_).sum()
    scales = {a for v in mm.DEFAULT_ARM_PROTOTYPES.values() for a in v}
    out = [p for p, q, r in zip(pats, proto, ref) if q and not r]
    assert all(p.meta["arm_scale"] in scales for p in out[:arms])
    assert all(p.label == "run" and p.meta["run_blend"] in mm.DEFAULT_RUN_BLENDS for p in out[arms:])
    assert "march" not in mm.DEFAULT_ARM_PROTOTYPES  # (march prototypes would carry their degree in the name)
    assert [n for n, r in zip(default.names_, default.reference_mask_) if not r] == [
        f"{s}_dir{d:g}_el{e:g}_arm{a:g}" for s in STYLES if s in mm.DEFAULT_ARM_PROTOTYPES
        for a in mm.DEFAULT_ARM_PROTOTYPES[s] for d, e in mm.DEFAULT_PROTOTYPE_VIEWS] + [
        f"run_dir{d:g}_el{e:g}_real{b:g}" for b in mm.DEFAULT_RUN_BLENDS for d, e in mm.DEFAULT_PROTOTYPE_VIEWS]
    assert default.resolve_weights({"walk": 1.0})[default.names_.index("walk_dir0_el0")] == 1.0  # a style: its canonical prototype
    want, _ = centroid_reference([p for p, r in zip(pats, ref) if r], default.lam_, upsample=default.upsample_)
    np.testing.assert_allclose(default.reference_.points, want.points, atol=1e-12)


@pytest.mark.parametrize("style, arm", [("walk", 2.0), ("walk", 2.3), ("run", 2.0), ("march", 2.0)])
def test_default_model_keeps_the_style_of_unseen_walkers_with_a_wide_arm_swing(default, style, arm):
    """Arm swing outside the population's range (x0.8-1.2) must not turn a walk into a march
    (with canonical-arm prototypes only, 3 of these 24 walks were read as march)."""
    rng = np.random.default_rng(31)
    for k in range(12):
        d, e = (float(v) for v in rng.uniform([-45.0, -25.0], [45.0, 25.0]))
        m = float(rng.uniform(0.5, 1.0)) if style == "march" else 0.0
        r = default.analyse(projected_pattern(style, d, e, m, 910000 + k, arm_amplitude=arm))
        assert r["label"] == style, (k, d, e, m, r["label"])


def test_real_run_prototypes_are_the_blended_walker_and_go_with_their_subject():
    """The run-blend prototypes are the canonical run walker with a real runner's curves (WalkerParams.run_blend) at
    every prototype view; a model built without the subject the run_real anchor is fitted to has none of them."""
    assert mm.RUN_REAL_SUBJECT == "cmu09"
    pats, proto = mm.default_training_set(population=2)
    blended = [p for p, q in zip(pats, proto) if q and "run_blend" in p.meta]
    assert [(p.params["direction_deg"], p.params["elevation_deg"]) for p in blended] == [
        (d, e) for _ in mm.DEFAULT_RUN_BLENDS for d, e in mm.DEFAULT_PROTOTYPE_VIEWS]
    for p in blended:
        want = projected_pattern("run", p.params["direction_deg"], p.params["elevation_deg"], 0.0, None, run_blend=p.meta["run_blend"])
        np.testing.assert_allclose(p.points, want.points, atol=1e-12)
        plain = projected_pattern("run", p.params["direction_deg"], p.params["elevation_deg"], 0.0, None)
        assert np.abs(p.points - plain.points).max() > 0.05  # a different gait, not the canonical run again
    without, proto_w = mm.default_training_set(population=2, exclude_subjects={"cmu09"})
    assert not any("run_blend" in p.meta for p in without)
    assert proto_w.sum() == proto.sum() - len(blended)
    other, _ = mm.default_training_set(population=2, exclude_subjects={"cmu07"})
    assert sum("run_blend" in p.meta for p in other) == len(blended)
