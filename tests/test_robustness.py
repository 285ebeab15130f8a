"""Fuzz-style robustness of the command line (issue 6).

Every bad input gives exit code 2, one ``error: ...`` line naming the problem,
no traceback, and leaves the output folder exactly as it was.
"""
import json
import shutil

import numpy as np
import pytest

import vision_motion as vm
from vision_motion import cli
from vision_motion.markers import MARKER_COLORS_BGR
from vision_motion.tracking.video import write_video

from pathlib import Path

SYNTHETIC_VIDEOS = Path(__file__).resolve().parents[1] / "synthetic_videos"


def _discs(n_markers, n=30, w=160, h=120):
    yy, xx = np.mgrid[:h, :w]
    for i in range(n):
        f = np.full((h, w, 3), 90, np.uint8)
        for k in range(n_markers):
            f[(xx - 30 - 35 * k - i) ** 2 + (yy - 60) ** 2 < 16] = MARKER_COLORS_BGR[k]
        yield f


@pytest.fixture(scope="module")
def bad(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    src = sorted(SYNTHETIC_VIDEOS.glob("*.mp4"))[0].read_bytes()
    (d / "truncated.mp4").write_bytes(src[: len(src) // 2])
    (d / "random.mp4").write_bytes(np.random.default_rng(0).bytes(5000))
    (d / "image.mp4").write_bytes(b"\x89PNG\r\n\x1a\n" + np.random.default_rng(1).bytes(300))
    (d / "empty.mp4").write_bytes(b"")
    write_video(d / "nomarkers.mp4", (np.full((120, 160, 3), 90, np.uint8) for _ in range(30)), fps=25)
    write_video(d / "three.mp4", _discs(3), fps=25)
    vm.render_clip(d / "half.mp4", "walk", cycles=0.5, size=(320, 240), seed=1, azimuth=25)
    write_video(d / "huge.mp4", (np.zeros((4200, 4200, 3), np.uint8) for _ in range(2)), fps=25)
    vm.save(d / "nan.tracks.npz", vm.Trajectories(points=np.full((50, vm.N_MARKERS, 2), np.nan),
                                                  visible=np.zeros((50, vm.N_MARKERS), bool), fps=25))
    model = d / "model"
    model.mkdir()
    (model / "model.json").write_text('{"format": "vision_motion.model", "schema_')
    (model / "model.npz").write_bytes(b"not an npz")
    return d


CASES = [
    ("truncated.mp4", r"expected a video file OpenCV can decode"),
    ("random.mp4", r"expected a video file OpenCV can decode"),
    ("image.mp4", r"expected a video file, got a PNG image"),
    ("empty.mp4", r"expected a non-empty video file, got .*\(0 bytes\)"),
    ("nomarkers.mp4", r"expected all 12 coloured markers of the protocol, got 0 .*missing in all 30 frames"),
    ("three.mp4", r"expected all 12 coloured markers of the protocol, got 3 .*missing in all 30 frames: left_elbow"),
    ("half.mp4", r"expected a clip of at least [\d.]+ gait cycles"),
    ("huge.mp4", r"expected frames of at most \d+ pixels, got 4200x4200"),
    ("nan.tracks.npz", r"expected no NaN values"),
]


def _snapshot(folder):
    return sorted((p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in folder.iterdir())


def _check_error(capsys, argv, pattern, out_dir):
    before = _snapshot(out_dir)
    rc = cli.main(argv)
    err = capsys.readouterr().err
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    import re

    assert re.search(pattern, lines[0]), lines[0]
    assert _snapshot(out_dir) == before


@pytest.mark.parametrize("name, pattern", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("command", ["track", "pattern", "classify"])
def test_bad_input_exit_2_nothing_written(bad, tmp_path, capsys, name, pattern, command):
    if command == "track" and name.endswith(".npz"):
        pytest.skip("track takes videos only")
    if command == "track" and name == "half.mp4":
        pytest.skip("tracking half a cycle is fine; the gait cycle is checked when the pattern is made")
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("an earlier result")
    argv = {"track": ["track", str(bad / name), "-o", str(out / "x.tracks.npz")],
            "pattern": ["pattern", str(bad / name), "-o", str(out / "x.pattern.npz")],
            "classify": ["classify", str(bad / name), "--json"]}[command]
    _check_error(capsys, argv + ["--quiet"], pattern, out)


def test_corrupt_model(bad, tmp_path, capsys):
    pattern = vm.walker_pattern("walk")
    p = vm.save(tmp_path / "w.pattern.npz", pattern)
    _check_error(capsys, ["classify", str(p), "--model", str(bad / "model"), "--quiet"], r"model", tmp_path)


def test_existing_output_survives_a_failed_run(bad, tmp_path, capsys):
    good = tmp_path / "x.tracks.npz"
    good.write_bytes(b"previous good result")
    rc = cli.main(["track", str(bad / "three.mp4"), "-o", str(good), "--quiet"])
    assert rc == 2
    assert good.read_bytes() == b"previous good result"
    capsys.readouterr()


def test_debug_shows_traceback(bad):
    with pytest.raises(vm.InputError):
        cli.main(["track", str(bad / "empty.mp4"), "-o", "x.npz", "--debug"])


# --------------------------------------------------------------------------- writers: one command's outputs together

def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def _check_error_keeps(capsys, argv, pattern, folder):
    before = _files(folder)
    rc = cli.main(argv)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: "), err
    import re

    assert re.search(pattern, lines[0]), lines[0]
    assert _files(folder) == before
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


RENDER = ["render", "--style", "run", "--cycles", "0.3", "--size", "96x72", "--elevation", "10", "--quiet"]


@pytest.mark.parametrize("blocked", ["c.json", "c.truth.npz"])
def test_render_over_an_old_clip_with_a_blocked_output_keeps_it(tmp_path, capsys, blocked):
    vm.render_clip(tmp_path / "c.mp4", "walk", cycles=0.3, size=(96, 72), elevation=10)
    (tmp_path / blocked).unlink()
    (tmp_path / blocked).mkdir()
    _check_error_keeps(capsys, RENDER + ["-o", str(tmp_path / "c.mp4")], rf"{blocked.replace('.', '[.]')} \(a folder\)", tmp_path)


def test_render_interrupted_in_the_rename_phase_keeps_the_old_clip(tmp_path, monkeypatch):
    from vision_motion import _outputs

    vm.render_clip(tmp_path / "c.mp4", "walk", cycles=0.3, size=(96, 72), elevation=10)
    before = _files(tmp_path)

    def interrupt(target):
        if target.name == "c.json":
            raise KeyboardInterrupt

    monkeypatch.setattr(_outputs, "_after_rename", interrupt)
    assert cli.main(RENDER + ["-o", str(tmp_path / "c.mp4")]) == 130
    assert _files(tmp_path) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_morph_with_a_blocked_pattern_path_keeps_the_old_video(tmp_path, capsys):
    (tmp_path / "m.mp4").write_bytes(b"an earlier morph")
    (tmp_path / "m.pattern.npz").mkdir()
    _check_error_keeps(capsys, ["morph", "--weights", "walk=1", "-o", str(tmp_path / "m.mp4"), "--quiet"],
                       r"m[.]pattern[.]npz \(a folder\)", tmp_path)


def test_morph_refuses_odd_sizes(tmp_path, capsys):
    _check_error_keeps(capsys, ["morph", "--weights", "walk=1", "--size", "481x481", "-o", str(tmp_path / "m.mp4")],
                       r"error: --size: expected an even width and height for mp4 video, got 481x481", tmp_path)


# --------------------------------------------------------------------------- readers: a pattern must be a moving cycle

def _not_cycles():
    walk = vm.walker_pattern("walk").points
    noise = np.random.default_rng(0).normal(size=walk.shape)
    noise[-1] = noise[0]
    return {"zeros": np.zeros_like(walk), "constant": np.broadcast_to(walk[5], walk.shape), "noise": noise, "negated": -walk}


@pytest.mark.parametrize("name", list(_not_cycles()))
@pytest.mark.parametrize("command", ["classify", "estimate", "pattern --reference", "train"])
def test_a_pattern_that_is_not_a_moving_cycle_is_refused(tmp_path, capsys, name, command):
    bad = vm.save(tmp_path / f"{name}.pattern.npz", vm.Pattern(points=_not_cycles()[name], label="walk"))
    out = tmp_path / "out"
    out.mkdir()
    if command == "pattern --reference":
        tracks = vm.save(tmp_path / "w.tracks.npz", vm.Trajectories(points=np.zeros((60, vm.N_MARKERS, 2)),
                                                                  visible=np.ones((60, vm.N_MARKERS), bool), fps=25))
        argv = ["pattern", str(tracks), "--reference", str(bad), "-o", str(out / "p.pattern.npz")]
    elif command == "train":
        rows = tmp_path / "rows"
        rows.mkdir()
        vm.save(rows / "run.pattern.npz", vm.walker_pattern("run").replace(label="run"))
        shutil.copy(bad, rows / bad.name)
        argv = ["train", str(rows), "-o", str(out / "model")]
    else:
        argv = [command, str(bad), "--json"]
    _check_error(capsys, argv + ["--quiet"], r"expected a normalised moving gait cycle", out)


# --------------------------------------------------------------------------- readers: model folders and the model cache

@pytest.fixture(scope="module")
def saved_model(tmp_path_factory):
    pats = [vm.walker_pattern(s, azimuth=a).replace(params={"direction_deg": a}) for s in ("walk", "run") for a in (-20, 0, 20)]
    return vm.MorphableModel().fit(pats).save(tmp_path_factory.mktemp("saved") / "m")


MODEL_EDITS = {
    "one class": lambda h: h.update(labels=[h["labels"][0]] * len(h["labels"]), classes=[h["labels"][0]], cadence=None,
                                    networks={k: v for k, v in h["networks"].items() if k == h["labels"][0]}),
    "cadence_weight 1e308": lambda h: h["hyper_parameters"].update(cadence_weight=1e308),
    "sigma 0": lambda h: h["hyper_parameters"].update(sigma=0),
    "rbf_kernel": lambda h: h["hyper_parameters"].update(rbf_kernel="nope"),
    "unknown network parameter": lambda h: h["networks"]["walk"].update(speed=h["networks"]["walk"]["direction_deg"]),
}


@pytest.mark.parametrize("name", list(MODEL_EDITS))
def test_a_model_folder_that_breaks_fits_rules_is_refused_naming_it(saved_model, tmp_path, capsys, name):
    folder = tmp_path / "m"
    shutil.copytree(saved_model, folder)
    header = json.loads((folder / "model.json").read_text())
    MODEL_EDITS[name](header)
    (folder / "model.json").write_text(json.dumps(header))
    p = vm.save(tmp_path / "w.pattern.npz", vm.walker_pattern("walk"))
    import re

    _check_error(capsys, ["classify", str(p), "--model", str(folder), "--quiet"], re.escape(str(folder)), tmp_path)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # np.load leaks the file of a bad zip
def test_a_damaged_model_cache_is_rebuilt_and_the_command_succeeds(tmp_path, monkeypatch, capsys):
    from vision_motion import model as M
    from vision_motion.model import _builtin

    built = M.default_model()
    monkeypatch.setenv(M.CACHE_ENV, str(tmp_path / "cache"))
    folder = tmp_path / "cache" / _builtin._default_model_key()
    folder.parent.mkdir()
    built.save(folder)
    data = (folder / "model.npz").read_bytes()
    (folder / "model.npz").write_bytes(data[: len(data) // 2])
    monkeypatch.setattr(_builtin, "MorphableModel", lambda **kw: type("Q", (), {"fit": lambda self, *a, **k: built})())
    M.default_model.cache_clear()
    p = vm.save(tmp_path / "w.pattern.npz", vm.walker_pattern("walk"))
    try:
        for i in range(2):   # the first command says it rebuilds the entry, the second loads the rewritten one
            M.default_model.cache_clear()
            assert cli.main(["classify", str(p), "--json"]) == 0
            out = capsys.readouterr()
            assert json.loads(out.out)["label"] == "walk"
            assert ("damaged cached model" in out.err and "rebuilding it" in out.err) == (i == 0), out.err
        assert vm.load_model(folder).names_ == built.names_
    finally:
        M.default_model.cache_clear()


# --------------------------------------------------------------------------- messages

def test_markers_never_seen_are_all_listed(tmp_path, capsys):
    seen = [vm.MARKER_NAMES.index(n) for n in vm.MARKER_NAMES
            if n not in ("head", "left_elbow", "right_elbow", "left_wrist", "left_knee")]
    yy, xx = np.mgrid[:120, :320]

    def frames():
        for i in range(30):
            f = np.full((120, 320, 3), 90, np.uint8)
            for j, k in enumerate(seen):
                f[(xx - 30 - 40 * j - i) ** 2 + (yy - 60) ** 2 < 16] = MARKER_COLORS_BGR[k]
            yield f

    write_video(tmp_path / "seven.mp4", frames(), fps=25)
    out = tmp_path / "out"
    out.mkdir()
    _check_error(capsys, ["track", str(tmp_path / "seven.mp4"), "-o", str(out / "t.tracks.npz"), "--quiet"],
                 r"got 7 in .*; missing in all 30 frames: head, left_elbow, right_elbow, left_wrist, left_knee "
                 r"\(left_wrist, left_knee can be reconstructed from the partner, head, left_elbow, right_elbow cannot\)", out)
