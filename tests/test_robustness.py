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


# ============================================================================ the attacker's view (issue 14)
# every reader: each damaged file in each command that reads it; every writer: each hostile output path;
# every signal: SIGINT, SIGTERM, SIGKILL during a write, and the batch process killed under its workers.

import io  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import zipfile  # noqa: E402

from vision_motion import _io  # noqa: E402

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def _tracks(n=80, fps=25.0):
    from vision_motion.camera import parallel_project
    from vision_motion.walker import simulate_walker

    mo = simulate_walker("walk", cycles=n / fps / 1.1, fps=fps, random_state=3)
    p2 = parallel_project(mo.joints3d)
    px = np.stack([320.0 + 200.0 * p2[..., 0], 420.0 - 200.0 * p2[..., 1]], axis=-1)
    return vm.Trajectories(px, np.ones(px.shape[:2], bool), fps, frame_size=(640, 480))


def _header(kind_fields, **arrays):
    buf = {"header_json": np.array(json.dumps({"kind": "trajectories", "schema_version": 1, "fields": kind_fields}))}
    return {**arrays, **buf}


def _npy_declaring(shape):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return buf.getvalue() + b"\0" * 64


def _damage(kind, good: Path, out: Path) -> Path:
    """Write a damaged copy of the NPZ ``good`` to ``out``."""
    raw = good.read_bytes()
    pts, vis = np.zeros((40, vm.N_MARKERS, 2)), np.ones((40, vm.N_MARKERS), bool)
    fields = {"fps": 25.0, "frame_size": [640, 480], "meta": {}}
    if kind == "flipped byte":  # in the middle of the compressed data
        out.write_bytes(raw[: len(raw) // 3] + bytes([raw[len(raw) // 3] ^ 0xFF]) + raw[len(raw) // 3 + 1:])
    elif kind == "truncated zip":
        out.write_bytes(raw[: len(raw) // 2])
    elif kind == "10**12 floats":
        with zipfile.ZipFile(out, "w") as z:
            with np.load(good) as data:
                for k in data.files:
                    buf = io.BytesIO()
                    np.lib.format.write_array(buf, data[k])
                    z.writestr(k + ".npy", _npy_declaring((10**6, 10**6)) if k in ("points", "prototype_points") else buf.getvalue())
    elif kind == "zip bomb":  # 64 MiB of zeros in a small file, over the (lowered) limit: refused without inflating
        with zipfile.ZipFile(good) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            for info in src.infolist():
                z.writestr(info, src.read(info))
            with z.open("zeros.npy", "w") as fh:
                fh.write(_npy_declaring((1 << 23,))[:-64])
                for _ in range(4):
                    fh.write(bytes(1 << 24))
    elif kind == "extra field":
        np.savez(out, **_header({**fields, "evil": 1}, points=pts, visible=vis))
    elif kind == "no points":
        np.savez(out, **_header(fields, visible=vis))
    elif kind == "no fps":
        np.savez(out, **_header({"meta": {}}, points=pts, visible=vis))
    elif kind == "meta a list":
        np.savez(out, **_header({**fields, "meta": [1]}, points=pts, visible=vis))
    elif kind == "frame_size a string":
        np.savez(out, **_header({**fields, "frame_size": "640x480"}, points=pts, visible=vis))
    elif kind == "deep header JSON":
        np.savez(out, header_json=np.array("[" * 100_000 + "]" * 100_000), points=pts)
    return out


NPZ_DAMAGE = ["flipped byte", "truncated zip", "10**12 floats", "zip bomb", "extra field", "no points", "no fps",
              "meta a list", "frame_size a string", "deep header JSON"]
@pytest.fixture(scope="module")
def zip_bomb_source(tmp_path_factory):
    return tmp_path_factory.mktemp("bomb")


@pytest.fixture(scope="module")
def good_files(tmp_path_factory):
    import json as _json

    d = tmp_path_factory.mktemp("good")
    tracks = vm.save(d / "w.tracks.npz", _tracks())
    clips = d / "clips"
    clips.mkdir()
    for style in ("walk", "run"):
        for az in (0, 20):
            vm.save(clips / f"{style}{az}.pattern.npz", vm.walker_pattern(style, azimuth=az))
            (clips / f"{style}{az}.json").write_text(_json.dumps({"label": style, "azimuth_deg": az}))
    assert cli.main(["train", str(clips), "-o", str(d / "model"), "--styles", "walk,run", "-q"]) == 0
    return {"tracks": tracks, "model": d / "model", "pattern": clips / "walk0.pattern.npz"}


READERS = ["classify", "estimate", "pattern", "pattern --reference", "classify --model", "batch --model"]


@pytest.mark.parametrize("damage", NPZ_DAMAGE)
@pytest.mark.parametrize("reader", READERS)
def test_every_reader_refuses_every_damaged_npz(good_files, tmp_path, capsys, monkeypatch, reader, damage):
    monkeypatch.setattr(_io, "NPZ_MAX_BYTES", 32 << 20)  # the bomb stays small; the check is the same
    model_reader = reader.endswith("--model")
    if model_reader and damage not in ("flipped byte", "truncated zip", "10**12 floats", "zip bomb"):
        pytest.skip("a model.npz has no trajectories header")
    out = tmp_path / "out"
    out.mkdir()
    if model_reader:
        import shutil

        model = shutil.copytree(good_files["model"], tmp_path / "model")
        _damage(damage, good_files["model"] / "model.npz", model / "model.npz")
        (tmp_path / "clips").mkdir()
        (tmp_path / "clips" / "a.mp4").write_bytes(b"never read: the model is checked first")
        argv = (["classify", str(good_files["pattern"]), "--model", str(model)] if reader == "classify --model" else
                ["batch", str(tmp_path / "clips"), "-o", str(out / "r.csv"), "--model", str(model)])
        pattern = r"^error: --model: expected (a valid NPZ file|a consistent model folder|an NPZ of at most)"
    else:
        bad = _damage(damage, good_files["tracks"], tmp_path / "bad.tracks.npz")
        argv = {"classify": ["classify", str(bad)], "estimate": ["estimate", str(bad)],
                "pattern": ["pattern", str(bad), "-o", str(out / "p.pattern.npz")],
                "pattern --reference": ["pattern", str(good_files["tracks"]), "--reference", str(bad), "-o", str(out / "p.pattern.npz")],
                }[reader]
        pattern = r"^error: (INPUT|--reference|input): expected "
    import gc

    failure = None
    try:
        _check_error(capsys, argv + ["-q"], pattern, out)
    except BaseException as exc:  # noqa: BLE001 - reported below, once its traceback (and the files it holds) is gone
        failure = f"{type(exc).__name__}: {exc}"
    gc.collect()  # np.load leaks its file on a bad zip: let that count here, not in a later test
    if failure:
        pytest.fail(failure)


@pytest.mark.parametrize("reader", ["classify --model", "train sidecar", "train manifest"])
def test_deep_json_is_refused_by_every_json_reader(good_files, tmp_path, capsys, reader):
    import shutil

    deep = "[" * 100_000 + "]" * 100_000
    out = tmp_path / "out"
    out.mkdir()
    if reader == "classify --model":
        model = shutil.copytree(good_files["model"], tmp_path / "model")
        (model / "model.json").write_text(deep)
        argv = ["classify", str(good_files["pattern"]), "--model", str(model)]
    else:
        clips = shutil.copytree(good_files["pattern"].parent, tmp_path / "clips")
        if reader == "train sidecar":
            (clips / "run20.json").write_text(deep)
            argv = ["train", str(clips), "-o", str(out / "m"), "--styles", "walk,run"]
        else:
            (clips / "m.csv").write_text("path,label,azimuth_deg\nwalk0.pattern.npz,walk,abc\n")
            argv = ["train", str(clips / "m.csv"), "-o", str(out / "m"), "--styles", "walk,run"]
    _check_error(capsys, argv + ["-q"], r"expected (JSON nested at most \d+ levels deep|a finite number, got 'abc')", out)


def test_nul_bytes_in_paths(good_files, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    for argv in (["classify", "a\0b.pattern.npz"], ["pattern", str(good_files["tracks"]), "-o", str(out / "p\0.pattern.npz")],
                 ["track", "a\0.mp4", "-o", str(out / "t.tracks.npz")], ["train", "a\0b", "-o", str(out / "m")],
                 ["batch", "a\0b", "-o", str(out / "r.csv")], ["demo", "--clips", "a\0b", "-o", str(out / "d")]):
        _check_error(capsys, argv + ["-q"], r"(expected a path without NUL bytes|expected an existing)", out)


# ---------------------------------------------------------------------------- every writer

WRITERS = ["track", "pattern", "import-bvh", "train", "batch"]


def _writer_argv(writer, good_files, tmp_path, output):
    clips = tmp_path / "clips"
    clips.mkdir(exist_ok=True)
    (clips / "a.mp4").write_bytes(b"x")
    return {"track": ["track", str(tmp_path / "in.mp4"), "-o", str(output)],
            "pattern": ["pattern", str(good_files["tracks"]), "-o", str(output)],
            "import-bvh": ["import-bvh", str(tmp_path / "in.bvh"), "-o", str(output)],
            "train": ["train", str(good_files["pattern"].parent), "-o", str(output), "--styles", "walk,run"],
            "batch": ["batch", str(clips), "-o", str(output)]}[writer]


@pytest.mark.parametrize("writer", WRITERS)
def test_no_writer_replaces_a_fifo(good_files, tmp_path, capsys, writer):
    out = tmp_path / "out"
    out.mkdir()
    fifo = out / "o.npz"
    os.mkfifo(fifo)
    (tmp_path / "in.mp4").write_bytes(b"x")
    (tmp_path / "in.bvh").write_bytes(b"x")
    pattern = r"expected a (new or regular file, got .*o\.npz \(a named pipe\)|new folder for the model)"
    _check_error(capsys, _writer_argv(writer, good_files, tmp_path, fifo) + ["-q"], pattern, out)
    assert fifo.is_fifo()


@pytest.mark.parametrize("writer", WRITERS)
def test_no_writer_writes_over_its_input(good_files, tmp_path, capsys, writer):
    import shutil

    src = {"track": tmp_path / "in.npz", "pattern": shutil.copy(good_files["tracks"], tmp_path / "in.tracks.npz"),
           "import-bvh": tmp_path / "in.bvh", "train": None, "batch": None}[writer]
    if src is not None and not Path(src).exists():
        Path(src).write_bytes(b"the input")
    argv = _writer_argv(writer, good_files, tmp_path, src or "x")
    if writer in ("track", "pattern"):
        argv[1] = str(src)
    if writer == "train":
        argv[3] = argv[1]
    if writer == "batch":
        argv[3] = str(tmp_path / "clips" / "a.mp4")
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    _check_error(capsys, argv + ["-q"], r"^error: --output: expected a path other than the input", tmp_path)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_npz_output_names_any_ending_and_any_length(good_files, tmp_path, capsys):
    for name in ("x.dat", "noext", "a" * 243 + ".pattern.npz"):
        assert cli.main(["pattern", str(good_files["tracks"]), "-o", str(tmp_path / name), "-q"]) == 0, capsys.readouterr().err
        assert vm.load(tmp_path / name, "pattern").points.shape == (vm.N_STEPS, vm.N_MARKERS, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["x.dat", "noext", "a" * 243 + ".pattern.npz"])


# ---------------------------------------------------------------------------- every signal

WRITE_AND_WAIT = ("import sys, time; from vision_motion import _io\n"
                  "with _io.atomic_path(sys.argv[1]) as tmp:\n"
                  "    tmp.write_bytes(b'half a result'); print(tmp, flush=True); time.sleep(60)\n")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_a_signal_during_a_write_keeps_the_old_file_and_the_next_write_cleans_up(good_files, tmp_path, sig):
    target = tmp_path / "p.pattern.npz"
    target.write_bytes(b"previous good result")
    child = subprocess.Popen([sys.executable, "-c", WRITE_AND_WAIT, str(target)], stdout=subprocess.PIPE, text=True, env=ENV,
                             stderr=subprocess.DEVNULL)
    try:
        tmp = Path(child.stdout.readline().strip())
        assert tmp.is_file()
        child.send_signal(sig)
        child.wait(30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        child.stdout.close()
    assert target.read_bytes() == b"previous good result"
    assert tmp.exists() == (sig != signal.SIGINT)  # SIGINT unwinds and removes it; the others cannot
    if sig == signal.SIGKILL:  # the next command writing that output
        subprocess.run([sys.executable, "-m", "vision_motion", "pattern", str(good_files["tracks"]), "-o", str(target), "-q"],
                       check=True, env=ENV)
        assert vm.load(target, "pattern").points.shape == (vm.N_STEPS, vm.N_MARKERS, 2)
    else:  # any later write of it (a new process: the temporary is older than it)
        subprocess.run([sys.executable, "-c", "import sys; from vision_motion import _io; _io.save_json(sys.argv[1], [1])",
                        str(target)], check=True, env=ENV)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.pattern.npz"]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_batch_workers_exit_with_their_parent(tmp_path, sig):
    sys.path.insert(0, str(Path(__file__).parent))
    from test_batch import run_workers_and_kill_parent

    clips = tmp_path / "clips"
    clips.mkdir()
    for i in range(4):
        (clips / f"c{i}.mp4").write_bytes(f"clip {i}".encode())
    left = run_workers_and_kill_parent(clips, tmp_path / "r.csv", sig)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert left == []


def test_two_batch_runs_on_one_csv(tmp_path, capsys):
    clips = tmp_path / "clips"
    clips.mkdir()
    for i in range(3):
        (clips / f"c{i}.mp4").write_bytes(f"clip {i}".encode())
    out = tmp_path / "r.csv"
    code = ("import sys; sys.path.insert(0, sys.argv[3]); import test_batch; from vision_motion import batch; "
            "batch.run_batch(sys.argv[1], sys.argv[2], analyse_fn=test_batch.pid_analyse)")
    first = subprocess.Popen([sys.executable, "-c", code, str(clips), str(out), str(Path(__file__).parent)], env=ENV)
    try:
        deadline = time.time() + 60
        while not list(clips.glob("*.pid")) and time.time() < deadline:
            time.sleep(0.1)
        assert list(clips.glob("*.pid"))
        (tmp_path / "keep").mkdir()
        _check_error(capsys, ["batch", str(clips), "-o", str(out), "-q"],
                     r"^error: --output: expected a results file no other batch run is writing", tmp_path / "keep")
        assert out.read_text() == ",".join(__import__("vision_motion.batch", fromlist=["COLUMNS"]).COLUMNS) + "\n"
    finally:
        first.kill()
        first.wait()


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
