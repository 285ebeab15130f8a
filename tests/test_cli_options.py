"""The tracker options of the commands that track a clip, the renaming of advised settings, and progress bars."""
import argparse
import io
import re
from pathlib import Path

import numpy as np
import pytest

import vision_motion as vm
from vision_motion import cli, pipeline
from vision_motion._validation import fail
from vision_motion.cli._common import MIN_VISIBLE_DEFAULT, HUE_TOL_DEFAULT_DEG, add_tracker_arguments, error_message, flag_names

CLIPS = Path(__file__).resolve().parents[1] / "synthetic_videos"
WALK = CLIPS / "02_walk_par_azp25_elp00.mp4"

TRACKING_COMMANDS = ("track", "pattern", "classify", "estimate", "analyse", "batch")


def _argv(command, tmp_path, *extra):
    """A command line of ``command`` on the walk clip (outputs in tmp_path), plus ``extra``."""
    if command == "track":
        return [command, str(WALK), "-o", str(tmp_path / "w.tracks.npz"), *extra]
    if command == "pattern":
        return [command, str(WALK), "-o", str(tmp_path / "w.pattern.npz"), *extra]
    if command == "batch":
        return [command, str(CLIPS), "-o", str(tmp_path / "r.csv"), *extra]
    return [command, str(WALK), *extra]


def test_help_defaults_are_the_library_defaults():
    """The --help texts (the parser imports no numpy) give the library's defaults and bounds."""
    from vision_motion.symmetry import MIN_FRACTION
    from vision_motion.tracking.detect import HUE_TOL_DEG

    assert HUE_TOL_DEFAULT_DEG == HUE_TOL_DEG and MIN_VISIBLE_DEFAULT == MIN_FRACTION
    p = argparse.ArgumentParser()
    add_tracker_arguments(p)
    text = " ".join(p.format_help().split())
    lo, hi = pipeline.HUE_TOL_RANGE_DEG
    assert f"{lo:g}-{hi:g} degrees (default {HUE_TOL_DEG:g})" in text
    assert f"0-1 (default {MIN_FRACTION:g})" in text
    assert "{}-{} (default: from the marker size)".format(*pipeline.WINDOW_RANGE_PX) in text
    names = flag_names(p)
    assert (names["hue_tol_deg"], names["min_fraction_visible"], names["window"]) == ("--hue-tolerance", "--min-visible", "--search-window")


@pytest.mark.parametrize("command", TRACKING_COMMANDS)
@pytest.mark.parametrize("extra, pattern", [
    (["--hue-tolerance", "20"], r"^error: --hue-tolerance: expected a value in \[1, 15\], got 20\.0\. Choose --hue-tolerance within \[1, 15\] degrees"),
    (["--hue-tolerance", "nan"], r"^error: --hue-tolerance: expected a finite number, got nan"),
    (["--min-visible", "1.5"], r"^error: --min-visible: expected a value in \[0, 1\], got 1\.5\. Choose --min-visible within \[0, 1\]: a share of the frames"),
    (["--min-visible", "-0.1"], r"^error: --min-visible: expected a value in \[0, 1\], got -0\.1\."),
    (["--search-window", "1"], r"^error: --search-window: expected a value in \[2, 512\], got 1\. Choose --search-window within \[2, 512\]\.$"),
    (["--search-window", "1000"], r"^error: --search-window: expected a value in \[2, 512\], got 1000\."),
])
def test_every_tracking_command_checks_its_tracker_options_naming_the_flag(tmp_path, capsys, monkeypatch, command, extra, pattern):
    """Checked before anything is tracked or written: one error line naming the option, exit 2."""
    from vision_motion import tracking

    monkeypatch.setattr(tracking, "track_video", lambda *a, **k: pytest.fail("tracked before the options were checked"))
    assert cli.main(_argv(command, tmp_path, *extra)) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and re.search(pattern, err.strip()), err
    assert list(tmp_path.iterdir()) == []


def test_usage_error_for_a_non_number():
    with pytest.raises(SystemExit) as exc:
        cli.main(["classify", str(WALK), "--search-window", "wide"])
    assert exc.value.code == 2


def _spy_tracker(monkeypatch, traj=None):
    """Replace the tracker by a spy returning ``traj`` (default: the walk clip's real tracks); returns the calls."""
    from vision_motion import tracking

    real = tracking.track_video
    calls = []

    def spy(path, **kw):
        calls.append(kw)
        return real(path, **kw) if traj is None else traj

    monkeypatch.setattr(tracking, "track_video", spy)
    return calls


@pytest.mark.parametrize("command", TRACKING_COMMANDS)
def test_options_reach_the_tracker(tmp_path, monkeypatch, command):
    """Each command hands the options to track_video (and its visibility floor to the chain's check)."""
    calls = _spy_tracker(monkeypatch)
    checks = []
    from vision_motion import symmetry

    real_check = symmetry.check_recoverable
    monkeypatch.setattr(symmetry, "check_recoverable", lambda traj, **kw: checks.append(kw["min_fraction"]) or real_check(traj, **kw))
    argv = _argv(command, tmp_path, "--hue-tolerance", "10", "--search-window", "20", "--min-visible", "0.3", "-q")
    if command == "batch":
        clips = tmp_path / "clips"
        clips.mkdir()
        (clips / WALK.name).symlink_to(WALK)
        argv[1] = str(clips)
    assert cli.main(argv) == 0
    assert calls and all(kw == {"progress": False, "hue_tol_deg": 10.0, "window": 20, "min_fraction_visible": 0} for kw in calls)
    assert checks and set(checks) == {0.3}


def test_defaults_pass_no_tracker_settings(tmp_path, monkeypatch):
    """Without options the tracker runs with its own defaults, and the visibility floor is symmetry.MIN_FRACTION."""
    from vision_motion import symmetry

    calls = _spy_tracker(monkeypatch)
    checks = []
    real_check = symmetry.check_recoverable
    monkeypatch.setattr(symmetry, "check_recoverable", lambda traj, **kw: checks.append(kw["min_fraction"]) or real_check(traj, **kw))
    assert cli.main(["estimate", str(WALK), "-q"]) == 0
    assert calls == [{"progress": False, "min_fraction_visible": 0}] and checks == [symmetry.MIN_FRACTION]


def _rare_head_tracks(seen=33, n=100):
    """Tracks of a still figure whose head is seen in ``seen`` of ``n`` frames (the head has no partner)."""
    pts = np.tile(np.arange(vm.N_MARKERS * 2, dtype=float).reshape(1, vm.N_MARKERS, 2) * 5.0 + 50.0, (n, 1, 1))
    vis = np.ones((n, vm.N_MARKERS), bool)
    vis[seen:, vm.MARKER_NAMES.index("head")] = False
    pts[~vis] = np.nan
    return vm.Trajectories(points=pts, visible=vis, fps=25.0, frame_size=(640, 480), meta={"source": "rare.mp4"})


def test_visibility_refusal_advises_the_flag_that_accepts_the_clip(tmp_path, monkeypatch, capsys):
    """The chain's visibility check names the lower --min-visible that accepts the clip; that value does accept it."""
    _spy_tracker(monkeypatch, _rare_head_tracks())
    out = tmp_path / "r.tracks.npz"
    assert cli.main(["track", str(WALK), "-o", str(out), "--no-fill"]) == 2
    err = capsys.readouterr().err
    m = re.search(r"Or accept markers seen this rarely with --min-visible (\S+) \(their gaps", err)
    assert err.startswith("error: video: expected every marker visible in at least 50% of the frames, got head missing in 67 of 100 frames.")
    assert m and "min_fraction_visible" not in err, err
    assert float(m[1]) == 0.3  # the largest multiple of 0.05 that accepts 33 of 100 frames
    assert cli.main(["track", str(WALK), "-o", str(out), "--no-fill", "--min-visible", "0.35"]) == 2
    assert "--min-visible 0.3 " in capsys.readouterr().err
    assert cli.main(["track", str(WALK), "-o", str(out), "--no-fill", "--min-visible", m[1]]) == 0 and out.exists()


def test_batch_error_rows_advise_the_flag(tmp_path, monkeypatch, capsys):
    import csv

    _spy_tracker(monkeypatch, _rare_head_tracks())
    clips = tmp_path / "clips"
    clips.mkdir()
    (clips / WALK.name).symlink_to(WALK)
    assert cli.main(["batch", str(clips), "-o", str(tmp_path / "r.csv"), "-q"]) == 0
    with open(tmp_path / "r.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert "head missing in 67 of 100 frames" in row["error"] and "with --min-visible 0.3 (their gaps" in row["error"]
    assert "min_fraction_visible" not in row["error"]


def test_library_advice_names_the_library_parameter(monkeypatch):
    _spy_tracker(monkeypatch, _rare_head_tracks())
    with pytest.raises(vm.InputError, match=r"Or accept markers seen this rarely with min_fraction_visible=0\.3 \(their gaps"):
        pipeline.load_trajectories(WALK, fill=False)
    assert pipeline.load_trajectories(WALK, fill=False, tracker_options={"min_fraction_visible": 0.3}).n_frames == 100


def test_never_seen_marker_gets_no_advice(monkeypatch):
    """No setting but 0 (no check at all) accepts a marker never seen: the message gives no visibility advice."""
    _spy_tracker(monkeypatch, _rare_head_tracks(seen=0))
    with pytest.raises(vm.InputError, match=r"missing in all 100 frames: head") as exc:
        pipeline.load_trajectories(WALK, fill=False)
    assert "min_fraction_visible" not in str(exc.value)


def test_error_message_renames_advised_settings():
    p = argparse.ArgumentParser()
    p.add_argument("input")
    p.add_argument("--min-visible", dest="min_fraction_visible")
    p.add_argument("--fps", type=float)
    p.add_argument("--skeleton")
    p.add_argument("--cycles")
    names = flag_names(p)
    err = fail("video", "every marker seen", "head missing", "Or accept it with min_fraction_visible=0.3 (gaps filled).")
    assert error_message(err, names) == "video: expected every marker seen, got head missing. Or accept it with --min-visible 0.3 (gaps filled)."
    assert error_message(ValueError("Pass fps=25 or max_gap_s=2."), names) == "Pass --fps 25 or max_gap_s=2."
    assert error_message(ValueError("Use cycles='auto' or fewer."), names) == "Use --cycles 'auto' or fewer."
    assert error_message(ValueError("Pass fps=... or a clip."), names) == "Pass --fps ... or a clip."
    # positionals, names inside other words, names without a value and values with no option form are left alone
    for text in ("use input=clip.mp4", "see a.min_fraction_visible=1", "set fps= later", "x_fps=3",
                 "Pass skeleton={marker point: joint name}.", "skeleton=dict(a=1)", "fps==3"):
        assert error_message(ValueError(text), names) == text


# ---------------------------------------------------------------------------- progress bars


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_only_on_a_terminal_and_never_with_quiet(monkeypatch):
    parser = cli.build_parser()
    args = parser.parse_args(["classify", "x.npz"])
    quiet = parser.parse_args(["classify", "x.npz", "-q"])
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert cli.progress_enabled(args) is False  # a file or a pipe: no bars (tqdm's disable=None)
    monkeypatch.setattr("sys.stderr", _Terminal())
    assert cli.progress_enabled(args) is True and cli.progress_enabled(quiet) is False


@pytest.mark.parametrize("command", ["track", "classify"])
def test_tracking_a_clip_shows_a_bar_on_a_terminal_and_quiet_silences_it(tmp_path, monkeypatch, capsys, command):
    term = _Terminal()
    monkeypatch.setattr("sys.stderr", term)
    assert cli.main(_argv(command, tmp_path)) == 0
    assert re.search(r"tracking: +\d+%.*\d+/\d+ \[", term.getvalue()), term.getvalue()[-300:]
    for quiet in (["-q"], ["--quiet"]):
        term = _Terminal()
        monkeypatch.setattr("sys.stderr", term)
        assert cli.main([*_argv(command, tmp_path), *quiet]) == 0
        assert term.getvalue() == ""
    monkeypatch.undo()
    capsys.readouterr()
    assert cli.main(_argv(command, tmp_path)) == 0  # stderr captured (not a terminal): no bar
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------------------- the quality report in the commands' outputs


def test_quality_report_in_every_result(tmp_path, capsys):
    """The JSON of analyse, classify and estimate ends with the tracks' quality report ("quality"); their text has its line."""
    import json

    from vision_motion.quality import QualityReport

    docs = {}
    assert cli.main(["analyse", str(WALK), "--json"]) == 0
    q = json.loads(capsys.readouterr().out)["quality"]
    for command in ("analyse", "classify", "estimate"):
        assert cli.main([command, str(WALK), "--json"]) == 0
        docs[command] = json.loads(capsys.readouterr().out)
        assert cli.main([command, str(WALK)]) == 0
        text = capsys.readouterr().out
        worst = min(q["visible"], key=q["visible"].get)
        assert f"quality: {q['frames_used']} of {q['frames_decoded']} frames used, least visible marker {worst} " in text
        if command != "classify":  # the intervals to 2 decimals
            assert re.search(r"direction_deg_interval \[-?\d+\.\d{2}, -?\d+\.\d{2}\]\n", text), text
    assert docs["analyse"]["quality"] == q and list(docs["analyse"])[-1] == "quality"
    assert set(q) == set(QualityReport.__dataclass_fields__) and q["poor"] is False and q["frames_used"] > 0
    for command in ("classify", "estimate"):  # the model's keys first (tests/test_model.py pins them), then the report
        assert docs[command]["quality"] == q and list(docs[command])[-1] == "quality"
    # a pattern file has no tracks: null
    pat = tmp_path / "w.pattern.npz"
    vm.save(pat, vm.walker_pattern("walk"))
    assert cli.main(["analyse", str(pat), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["quality"] is None


def test_format_quality_names_poor_tracks_and_their_warnings():
    from vision_motion.cli._common import format_field, format_quality

    q = {"frames_used": 80, "frames_decoded": 100, "visible": {"head": 0.9, "hip": 0.3}, "poor": True, "cause": "clutter",
         "warnings": ["markers that do not move with the body: hip"]}
    assert format_quality(q) == ["quality: POOR, 80 of 100 frames used, least visible marker hip (30%), likely cause: clutter",
                                 "warning: markers that do not move with the body: hip"]
    assert format_quality(None) == []
    assert (format_field(None), format_field(1.234), format_field([1.0, -2.5]), format_field("walk")) == ("-", "1.23", "[1.00, -2.50]", "walk")
