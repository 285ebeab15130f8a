import csv
import hashlib
import re
from pathlib import Path

import pytest

from vision_motion import batch
from vision_motion.errors import InputError


def fake_analyse(path, rel, model_dir):
    """Per-clip stand-in for the pipeline: deterministic fields from the file content; 'bad' files fail."""
    data = Path(path).read_bytes()
    if b"bad" in data:
        return {"file": rel, "error": f"{rel}: cannot decode"}
    h = int(hashlib.sha1(data).hexdigest(), 16)
    return {"file": rel, "label": "walk" if h % 2 else "run", "scores": {"walk": 0.8, "run": 0.2},
            "direction_deg": float(h % 90 - 45), "azimuth_deg": None, "elevation_deg": 0.0, "march_degree": None,
            "period_s": 1.1, "seconds": 0.01}


@pytest.fixture
def clips(tmp_path):
    d = tmp_path / "clips"
    (d / "sub").mkdir(parents=True)
    for i in range(5):
        (d / f"c{i}.mp4").write_bytes(f"clip {i}".encode())
    (d / "sub" / "deep.MOV").write_bytes(b"deep clip")
    (d / "sub" / "broken.avi").write_bytes(b"bad bytes")
    (d / "notes.txt").write_text("not a clip")
    (d / ".hidden.mp4").write_bytes(b"x")
    return d


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_find_videos_recursive_and_filtered(clips):
    names = [p.relative_to(clips).as_posix() for p in batch.find_videos(clips)]
    assert names == ["c0.mp4", "c1.mp4", "c2.mp4", "c3.mp4", "c4.mp4", "sub/broken.avi", "sub/deep.MOV"]


def test_batch_rows_errors_and_resume(clips, tmp_path):
    out = tmp_path / "results.csv"
    s = batch.run_batch(clips, out, analyse_fn=fake_analyse)
    assert (s.total, s.skipped, s.succeeded, s.failed) == (7, 0, 6, 1)
    rows = _rows(out)
    assert tuple(rows[0].keys()) == batch.COLUMNS
    by_file = {r["file"]: r for r in rows}
    assert by_file["sub/broken.avi"]["error"] == "sub/broken.avi: cannot decode"
    assert by_file["c1.mp4"]["best_score"] == "0.8" and by_file["c1.mp4"]["azimuth_deg"] == ""
    s2 = batch.run_batch(clips, out, analyse_fn=fake_analyse)
    assert (s2.skipped, s2.succeeded, s2.failed) == (7, 0, 0)
    assert len(_rows(out)) == 7


def test_killed_run_partial_row_is_redone(clips, tmp_path):
    out = tmp_path / "results.csv"
    batch.run_batch(clips, out, analyse_fn=fake_analyse)
    text = out.read_text()
    lines = text.splitlines(keepends=True)
    out.write_text("".join(lines[:3]) + lines[3][:10])  # header + 2 rows + a cut row
    s = batch.run_batch(clips, out, analyse_fn=fake_analyse)
    assert s.skipped == 2 and s.succeeded + s.failed == 5
    rows = _rows(out)
    assert sorted(r["file"] for r in rows) == sorted(r["file"] for r in _rows_from_text(text))


def _rows_from_text(text):
    import io

    return list(csv.DictReader(io.StringIO(text)))


def test_two_workers_same_rows(clips, tmp_path):
    one, two = tmp_path / "one.csv", tmp_path / "two.csv"
    batch.run_batch(clips, one, analyse_fn=fake_analyse)
    batch.run_batch(clips, two, analyse_fn=fake_analyse, workers=2)
    strip = lambda rows: sorted((r["file"], r["label"], r["direction_deg"], r["error"]) for r in rows)  # noqa: E731
    assert strip(_rows(one)) == strip(_rows(two))


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(workers=0), r"^workers: expected a value in \[1, inf\], got 0"),
    (dict(workers=1.5), r"^workers: expected a whole number, got 1\.5"),
    (dict(max_cycles=0), r"^max_cycles: expected a value in \[1, inf\], got 0"),
])
def test_bad_options(clips, tmp_path, kwargs, pattern):
    with pytest.raises(InputError, match=pattern):
        batch.run_batch(clips, tmp_path / "r.csv", analyse_fn=fake_analyse, **kwargs)


def test_bad_folders(tmp_path):
    with pytest.raises(InputError, match=r"^input_dir: expected an existing folder of clips"):
        batch.run_batch(tmp_path / "nope", tmp_path / "r.csv", analyse_fn=fake_analyse)
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match=r"^input_dir: expected a folder containing videos .*, got none in"):
        batch.run_batch(tmp_path / "empty", tmp_path / "r.csv", analyse_fn=fake_analyse)


def test_foreign_csv_is_not_touched(clips, tmp_path):
    out = tmp_path / "results.csv"
    out.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match=r"^output: expected a results CSV with columns file,label"):
        batch.run_batch(clips, out, analyse_fn=fake_analyse)
    assert out.read_text() == "a,b\n1,2\n"


@pytest.mark.parametrize("where, extra, pattern", [
    ("clips", ["--workers", "0"], r"^error: --workers: expected a value in \[1, inf\], got 0\. Choose --workers within \[1, inf\]\.$"),
    ("nope", [], r"^error: INPUT_DIR: expected an existing folder of clips"),
    ("empty", [], r"^error: INPUT_DIR: expected a folder containing videos .*, got none in"),
    ("clips", ["-o", "foreign"], r"^error: --output: expected a results CSV with columns file,label"),
    ("clips", ["--max-cycles", "-2"], r"^error: --max-cycles: expected a value in \[1, inf\], got -2"),
])
def test_cli_names_its_options(clips, tmp_path, capsys, where, extra, pattern):
    """The library's parameter names (workers, input_dir, output) come out as the command's option names."""
    import re

    from vision_motion import cli

    (tmp_path / "empty").mkdir()
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("a,b\n1,2\n")
    extra = [str(foreign) if a == "foreign" else a for a in extra]
    argv = ["batch", str(clips if where == "clips" else tmp_path / where), "-o", str(tmp_path / "r.csv"), *extra, "-q"]
    assert cli.main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), lines
    assert not (tmp_path / "r.csv").exists() and foreign.read_text() == "a,b\n1,2\n"


@pytest.mark.dask
def test_dask_local_cluster_same_rows(clips, tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    ref, out = tmp_path / "ref.csv", tmp_path / "dask.csv"
    batch.run_batch(clips, ref, analyse_fn=fake_analyse)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            s = batch.run_batch(clips, out, analyse_fn=fake_analyse, scheduler=client)
    assert (s.succeeded, s.failed) == (6, 1)
    strip = lambda rows: sorted((r["file"], r["label"], r["direction_deg"], r["error"]) for r in rows)  # noqa: E731
    assert strip(_rows(ref)) == strip(_rows(out))


def test_real_pipeline_rows(tmp_path):
    """The default per-clip analysis on two bundled clips and a broken file: two labelled rows, one error row."""
    import shutil

    src = Path(__file__).resolve().parents[1] / "synthetic_videos"
    d = tmp_path / "clips"
    d.mkdir()
    for name in ("02_walk_par_azp25_elp00.mp4", "07_run_par_azm20_elp15.mp4"):
        shutil.copyfile(src / name, d / name)
    (d / "broken.mp4").write_bytes(b"\x00" * 100)
    s = batch.run_batch(d, tmp_path / "r.csv")
    assert (s.succeeded, s.failed) == (2, 1)
    rows = {r["file"]: r for r in _rows(tmp_path / "r.csv")}
    assert rows["02_walk_par_azp25_elp00.mp4"]["label"] == "walk"
    assert rows["07_run_par_azm20_elp15.mp4"]["label"] == "run"
    assert abs(float(rows["07_run_par_azm20_elp15.mp4"]["azimuth_deg"]) + 20) < 3
    assert "expected a video file OpenCV can decode" in rows["broken.mp4"]["error"]
    import json

    for name in ("02_walk_par_azp25_elp00.mp4", "07_run_par_azm20_elp15.mp4"):
        r = rows[name]
        assert 0.5 < float(r["probability"]) <= 1 and float(r["fit_quality"]) > 0
        assert float(r["azimuth_deg_lo"]) < float(r["azimuth_deg"]) < float(r["azimuth_deg_hi"])
        assert int(r["n_warnings"]) == len(json.loads(r["warnings"]))
        assert r["quality_poor"] == "false" and 0 < int(r["frames_used"]) <= int(r["frames_decoded"])
        assert 0 < float(r["min_visible_fraction"]) <= 1 and r["csv_version"] == "2"
    assert rows["broken.mp4"]["probability"] == rows["broken.mp4"]["frames_used"] == ""


def test_two_warm_workers_give_the_serial_rows(tmp_path):
    """Workers forked from the warmed-up parent (model, kernels loaded) give exactly the rows of one worker."""
    import shutil

    src = Path(__file__).resolve().parents[1] / "synthetic_videos"
    d = tmp_path / "clips"
    d.mkdir()
    for name in ("02_walk_par_azp25_elp00.mp4", "07_run_par_azm20_elp15.mp4", "01_walk_par_azp00_elp10.mp4"):
        shutil.copyfile(src / name, d / name)
    batch.run_batch(d, tmp_path / "one.csv")
    batch.run_batch(d, tmp_path / "two.csv", workers=2)
    one, two = ({r["file"]: {k: v for k, v in r.items() if k != "seconds"} for r in _rows(tmp_path / f)} for f in ("one.csv", "two.csv"))
    assert len(one) == 3 and all(r["label"] and not r["error"] for r in one.values())
    assert one == two


def test_warm_up_loads_the_model_and_kernels_in_the_parent():
    from vision_motion._compiled import compiled

    batch._model.cache_clear()
    batch.warm_up(None)
    assert batch._model.cache_info().currsize == 1
    assert compiled("correspondence._kernel", "solve_local").signatures  # compiled (or loaded) for the real argument types


def test_warm_up_loads_every_kernel_with_the_argument_types_of_a_clip():
    """After warm_up a clip with hidden markers (symmetry fill) adds no kernel signature: the parent loaded them all before forking."""
    from vision_motion._compiled import compiled
    from vision_motion.tracking import detect

    batch.warm_up(None)
    kernels = [compiled("tracking._kernel", k) for k in detect.KERNELS] + [compiled("symmetry._kernel", "delay_residual")]
    before = [list(k.signatures) for k in kernels]
    assert all(len(sig) >= 1 for sig in before)
    clip = Path(__file__).resolve().parents[1] / "synthetic_videos" / "20_limp_per_dirp20_elp10.mp4"
    result = batch.analyse_one(str(clip), clip.name, None)
    assert not result.get("error") and result["label"]
    assert [list(k.signatures) for k in kernels] == before


def test_largest_first_orders_by_size_keeping_ties_and_missing_files_last(tmp_path):
    sizes = {"a.mp4": 5, "b.mp4": 30, "c.mp4": 5, "d.mp4": 12}
    for name, n in sizes.items():
        (tmp_path / name).write_bytes(b"x" * n)
    jobs = [(str(tmp_path / n), n) for n in ("gone.mp4", *sizes)]
    assert [rel for _, rel in batch.largest_first(jobs)] == ["b.mp4", "d.mp4", "a.mp4", "c.mp4", "gone.mp4"]


def test_decoder_threads_share_out_the_cores():
    cores = batch._cores()
    assert batch.decoder_threads(1) == cores
    assert batch.decoder_threads(2) == max(1, cores // 2)
    assert batch.decoder_threads(4 * cores) == 1


def env_analyse(path, rel, model_dir):
    """fake_analyse whose label is the FFmpeg decoder-thread setting the worker sees."""
    import os

    return {**fake_analyse(path, rel, model_dir), "label": os.environ.get(batch.DECODER_THREADS_ENV, "unset")}


@pytest.mark.parametrize("user", [None, "3"])
def test_workers_set_the_decoder_threads_unless_the_user_did(clips, tmp_path, monkeypatch, user):
    if user is None:
        monkeypatch.delenv(batch.DECODER_THREADS_ENV, raising=False)
    else:
        monkeypatch.setenv(batch.DECODER_THREADS_ENV, user)
    batch.run_batch(clips, tmp_path / "two.csv", analyse_fn=env_analyse, workers=2)
    labels = {r["label"] for r in _rows(tmp_path / "two.csv") if not r["error"]}
    assert labels == {user or str(batch.decoder_threads(2))}
    batch.run_batch(clips, tmp_path / "one.csv", analyse_fn=env_analyse)  # one worker: FFmpeg's own default
    assert {r["label"] for r in _rows(tmp_path / "one.csv") if not r["error"]} == {user or "unset"}


def test_only_the_default_analysis_loads_the_model_in_workers():
    from functools import partial

    assert batch._uses_model(batch.analyse_one) and batch._uses_model(partial(batch.analyse_one, max_cycles=3))
    assert not batch._uses_model(fake_analyse)


# ---------------------------------------------------------------------------- concurrent runs, damaged CSVs, workers

_GATE = {}


def gated_analyse(path, rel, model_dir):
    """fake_analyse that waits for the test to open the gate (in-process runs only)."""
    _GATE["started"].set()
    _GATE["open"].wait(30)
    return fake_analyse(path, rel, model_dir)


def test_second_run_on_the_same_csv_is_refused(clips, tmp_path):
    import threading

    out = tmp_path / "results.csv"
    _GATE.update(started=threading.Event(), open=threading.Event())
    first = threading.Thread(target=batch.run_batch, args=(clips, out), kwargs={"analyse_fn": gated_analyse})
    first.start()
    try:
        assert _GATE["started"].wait(30)
        before = out.read_bytes()
        with pytest.raises(InputError, match=r"^output: expected a results file no other batch run is writing, got .*results\.csv "
                                             r"\(another 'vision-motion batch' holds it\)\. Wait for that run"):
            batch.run_batch(clips, out, analyse_fn=fake_analyse)
        assert out.read_bytes() == before
    finally:
        _GATE["open"].set()
        first.join()
    assert len(_rows(out)) == 7  # each clip once
    assert batch.run_batch(clips, out, analyse_fn=fake_analyse).skipped == 7  # the lock went with the first run


@pytest.mark.parametrize("damage, pattern", [
    (lambda t: bytes(range(128, 256)) + b"\n", r"line 1: not UTF-8 text"),  # binary
    (lambda t: t.encode() + b"c9.mp4,walk,\xff\xfe,,,,,,,,\n", r"line 9: not UTF-8 text"),
    (lambda t: t.encode() + b"c9.mp4,walk\0,,,,,,,,,\n", r"line 9: a NUL byte \(binary data\)"),
    (lambda t: t.encode() + b"c9.mp4," + b"x" * 200_000 + b",,,,,,,,,\n", r"line 9: field larger than field limit"),
    (lambda t: t.encode() + b'"c9.mp4,walk,,,,,,,,,\nc8.mp4,walk,,,,,,,,,\n', r"line 9: unexpected end of data"),
    (lambda t: t.encode() + b"c9.mp4,walk\n", rf"line 9: 2 fields instead of {len(batch.COLUMNS)}"),
    (lambda t: t.encode() + b",walk,,,,,,,,,\n", r"line 9: no file name"),
])
def test_damaged_results_csv_is_refused_naming_the_line(clips, tmp_path, damage, pattern):
    out = tmp_path / "results.csv"
    batch.run_batch(clips, out, analyse_fn=fake_analyse)
    out.write_bytes(damage(out.read_text()))
    before = out.read_bytes()
    with pytest.raises(InputError, match=r"^output: expected a results CSV written by 'vision-motion batch', got .*results\.csv, "
                                         + pattern + r".*it is not appended to\.$"):
        batch.run_batch(clips, out, analyse_fn=fake_analyse)
    assert out.read_bytes() == before


@pytest.mark.parametrize("address", ["not-an-address", "foo://host:8786", "tcp://host:99999", "tcp://127.0.0.1:1"])
def test_bad_scheduler_fails_before_anything_is_written(clips, tmp_path, address):
    pytest.importorskip("distributed", reason="dask.distributed is not installed")
    with pytest.raises(InputError, match=r"^scheduler: expected the address of a (running )?Dask scheduler"):
        batch.run_batch(clips, tmp_path / "r.csv", analyse_fn=fake_analyse, scheduler=address)
    assert not (tmp_path / "r.csv").exists()


def test_output_may_not_be_one_of_the_clips(clips, tmp_path):
    before = (clips / "c0.mp4").read_bytes()
    with pytest.raises(InputError, match=r"^output: expected a path other than the input"):
        batch.run_batch(clips, clips / "c0.mp4", analyse_fn=fake_analyse)
    assert (clips / "c0.mp4").read_bytes() == before


def pid_analyse(path, rel, model_dir):
    """Records the worker's pid beside the clip, then works for a minute (killed by the test)."""
    import os
    import time

    Path(path).with_suffix(f".{os.getpid()}.pid").write_text("")
    time.sleep(60)
    return fake_analyse(path, rel, model_dir)


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


def run_workers_and_kill_parent(clips, out, sig):
    """Start a 2-worker batch in a child process, kill that process with ``sig``; return the worker pids still alive after 10 s."""
    import os
    import signal  # noqa: F401
    import subprocess
    import sys
    import time

    code = ("import sys; sys.path.insert(0, sys.argv[3]); import test_batch; from vision_motion import batch; "
            "batch.run_batch(sys.argv[1], sys.argv[2], workers=2, analyse_fn=test_batch.pid_analyse)")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    parent = subprocess.Popen([sys.executable, "-c", code, str(clips), str(out), str(Path(__file__).parent)], env=env)
    try:
        deadline = time.time() + 60
        while len(list(clips.rglob("*.pid"))) < 2 and time.time() < deadline:
            time.sleep(0.1)
        pids = [int(p.suffixes[-2][1:]) for p in clips.rglob("*.pid")]
        assert len(pids) >= 2 and all(_alive(p) for p in pids)
        parent.send_signal(sig)
        parent.wait(30)
        deadline = time.time() + 10
        while any(_alive(p) for p in pids) and time.time() < deadline:
            time.sleep(0.1)
        return [p for p in pids if _alive(p)]
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_workers_exit_when_the_batch_process_is_killed(clips, tmp_path):
    import os
    import signal

    left = run_workers_and_kill_parent(clips, tmp_path / "r.csv", signal.SIGKILL)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert left == []


# ---------------------------------------------------------------------------- CSV format 2: confidence and quality columns

FULL = {
    "file": "a/clip.mp4", "label": "walk", "scores": {"walk": 0.9, "run": 0.1}, "weights": {"w0": 1.0},
    "direction_deg": 12.5, "azimuth_deg": 12.5, "elevation_deg": None, "march_degree": 0.0,
    "probability": 0.97, "probabilities": {"walk": 0.97, "run": 0.03}, "fit_residual": 0.2, "correspondence_cost": 0.1,
    "fit_quality": 0.45, "limp_probability": 0.125, "warnings": ["outside the model's span, \"quoted\""],
    "direction_deg_interval": [9.25, 15.75], "azimuth_deg_interval": [9.25, 15.75], "elevation_deg_interval": None,
    "march_degree_interval": [-0.1, 0.125], "period_s": 1.1, "seconds": 0.5,
    "quality": {"frames_decoded": 120, "frames_used": 100, "subject_span": [10, 110], "trimmed": [10, 10],
                "visible": {"head": 1.0, "hip": 0.75, "left_knee": 0.8}, "filled": {}, "segment_cv": 0.05,
                "calibration": None, "warnings": ["subject in view in frames 10..109 of 120; 10 before and 10 after left out"],
                "poor": False, "cause": "subject out of view"},
}


def full_analyse(path, rel, model_dir):
    """A stand-in returning every key of pipeline.analyse (a quality report, intervals, warnings); 'bad' files fail."""
    if b"bad" in Path(path).read_bytes():
        return {"file": rel, "error": f"{rel}: cannot decode"}
    return {**FULL, "file": rel}


def test_format_row_writes_every_confidence_and_quality_column():
    import io
    import json

    row = next(csv.DictReader(io.StringIO(",".join(batch.COLUMNS) + "\n" + batch.format_row(FULL))))
    assert tuple(row) == batch.COLUMNS and batch.COLUMNS[:len(batch.V1_COLUMNS)] == batch.V1_COLUMNS
    assert (row["probability"], row["fit_quality"], row["limp_probability"]) == ("0.97", "0.45", "0.125")
    assert (row["direction_deg_lo"], row["direction_deg_hi"], row["march_degree_lo"], row["march_degree_hi"]) == ("9.25", "15.75", "-0.1", "0.125")
    assert row["elevation_deg"] == row["elevation_deg_lo"] == row["elevation_deg_hi"] == ""
    warnings = json.loads(row["warnings"])
    assert warnings == [*FULL["warnings"], *FULL["quality"]["warnings"]] and row["n_warnings"] == "2"
    assert (row["quality_poor"], row["quality_cause"], row["frames_used"], row["frames_decoded"], row["min_visible_fraction"]) == (
        "false", "subject out of view", "100", "120", "0.75")
    assert row["csv_version"] == str(batch.CSV_VERSION) == "2"
    # an error row: no confidence, no quality, no warnings count; a pattern file (no quality report): warnings only
    err = next(csv.DictReader(io.StringIO(",".join(batch.COLUMNS) + "\n" + batch.format_row({"file": "x.mp4", "error": "boom"}))))
    assert err["error"] == "boom" and err["csv_version"] == "2"
    assert all(err[c] == "" for c in batch.COLUMNS if c not in ("file", "error", "csv_version"))
    pat = next(csv.DictReader(io.StringIO(",".join(batch.COLUMNS) + "\n" + batch.format_row({**FULL, "quality": None, "warnings": []}))))
    assert (pat["n_warnings"], pat["warnings"], pat["frames_used"], pat["quality_poor"]) == ("0", "[]", "", "")


def test_results_csv_reads_with_pandas(clips, tmp_path):
    pd = pytest.importorskip("pandas")
    out = tmp_path / "results.csv"
    batch.run_batch(clips, out, analyse_fn=full_analyse)
    df = pd.read_csv(out)
    assert tuple(df.columns) == batch.COLUMNS and len(df) == 7
    assert set(df["csv_version"]) == {batch.CSV_VERSION}
    ok = df[df["error"].isna()]
    assert (ok["probability"] == 0.97).all() and (ok["frames_used"] == 100).all() and (ok["direction_deg_hi"] == 15.75).all()
    assert df.loc[df["file"] == "sub/broken.avi", "probability"].isna().all()


def _v1_file(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(batch.V1_COLUMNS)
        w.writerows(rows)
    return path.read_text()


V1_ROWS = [
    ["c0.mp4", "walk", "0.8", "-3", "", "0", "", "1.1", "0.01", "", '{"run": 0.2, "walk": 0.8}'],
    ["c1.mp4", "run", "0.7", "12", "", "0", "", "0.7", "0.02", "", '{"run": 0.7, "walk": 0.3}'],
    ["sub/broken.avi", "", "", "", "", "", "", "", "0.01", "sub/broken.avi: cannot decode", ""],
]


def test_format_1_file_is_upgraded_and_resumed(clips, tmp_path, caplog):
    """A results CSV of the previous format keeps its rows (new columns empty, csv_version 1) and gets format-2 rows."""
    import logging

    out = tmp_path / "results.csv"
    _v1_file(out, V1_ROWS)
    with caplog.at_level(logging.WARNING, logger="vision_motion"):
        s = batch.run_batch(clips, out, analyse_fn=full_analyse)
    assert (s.total, s.skipped, s.succeeded, s.failed) == (7, 3, 4, 0)
    assert re.search(r"results\.csv: upgraded from results format 1 to 2; its 3 rows keep their answers .* delete those rows",
                     caplog.text)
    rows = _rows(out)
    assert tuple(rows[0]) == batch.COLUMNS and len(rows) == 7
    for old, new in zip(V1_ROWS, rows[:3]):
        assert [new[c] for c in batch.V1_COLUMNS] == old and new["csv_version"] == "1"
        assert all(new[c] == "" for c in batch.COLUMNS[len(batch.V1_COLUMNS):-1])
    assert {r["csv_version"] for r in rows[3:]} == {"2"} and all(r["probability"] == "0.97" for r in rows[3:])
    # resumed again: nothing to do, nothing rewritten
    before = out.read_bytes()
    assert batch.run_batch(clips, out, analyse_fn=full_analyse).skipped == 7 and out.read_bytes() == before


def test_format_1_file_with_a_cut_row_is_upgraded_without_it(clips, tmp_path):
    out = tmp_path / "results.csv"
    text = _v1_file(out, V1_ROWS)
    out.write_text(text + "c2.mp4,walk,0.")  # killed while writing c2
    s = batch.run_batch(clips, out, analyse_fn=full_analyse)
    assert s.skipped == 3 and sorted(r["file"] for r in _rows(out)) == sorted(
        p.relative_to(clips).as_posix() for p in batch.find_videos(clips))


def test_damaged_format_1_file_is_refused_and_untouched(clips, tmp_path):
    out = tmp_path / "results.csv"
    _v1_file(out, [*V1_ROWS, ["c3.mp4", "walk"]])
    before = out.read_bytes()
    with pytest.raises(InputError, match=rf"results\.csv, line 5: 2 fields instead of {len(batch.V1_COLUMNS)}\. Repair or delete"):
        batch.run_batch(clips, out, analyse_fn=full_analyse)
    assert out.read_bytes() == before


def test_a_newer_format_is_refused_naming_the_fix(clips, tmp_path):
    out = tmp_path / "results.csv"
    out.write_text(",".join([*batch.COLUMNS, "something_new"]) + "\n")
    with pytest.raises(InputError, match=r"^output: expected a results CSV of format 2 or 1, got .*results\.csv of another format "
                                         r".*written by a newer vision_motion: use that version, or choose another output file\.$"):
        batch.run_batch(clips, out, analyse_fn=full_analyse)


def test_tracker_options_reach_every_clip_and_are_checked_first(clips, tmp_path, monkeypatch):
    from vision_motion import pipeline

    seen = []
    monkeypatch.setattr(pipeline, "analyse", lambda path, **kw: seen.append(kw["tracker_options"]) or {**FULL, "file": path})
    s = batch.run_batch(clips, tmp_path / "r.csv", tracker_options={"hue_tol_deg": 9, "min_fraction_visible": 0.25})
    assert s.succeeded == 7 and seen == [pipeline.TrackingOptions(hue_tol_deg=9.0, min_fraction_visible=0.25)] * 7
    with pytest.raises(InputError, match=r"^tracker_options: expected settings among hue_tol_deg, min_fraction_visible, window, got 'hue'"):
        batch.run_batch(clips, tmp_path / "r2.csv", tracker_options={"hue": 9})
    with pytest.raises(InputError, match=r"^window: expected a whole number, got 2\.5"):
        batch.run_batch(clips, tmp_path / "r2.csv", tracker_options={"window": 2.5})
    assert not (tmp_path / "r2.csv").exists()
