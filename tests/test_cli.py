import subprocess
import sys

import pytest

from vision_motion import cli


def test_help_lists_and_exits_zero(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    assert "vision-motion" in capsys.readouterr().out


def test_no_command_is_usage_error(capsys):
    assert cli.main([]) == 2
    assert "usage" in capsys.readouterr().err


def test_unknown_command_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["no-such-command"])
    assert exc.value.code == 2


def test_python_dash_m_entry_point():
    out = subprocess.run([sys.executable, "-m", "vision_motion", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("vision-motion ")


def test_help_does_not_import_heavy_modules():
    code = (
        "import sys; from vision_motion import cli; cli.build_parser(); "
        "heavy = [m for m in ('numpy', 'cv2', 'cvxpy', 'sklearn', 'matplotlib', 'scipy') if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ---------------------------------------------------------------------------- library parameter -> option name

import argparse  # noqa: E402

from vision_motion._validation import check_number, fail  # noqa: E402
from vision_motion.cli._common import error_message, flag_names  # noqa: E402


def _parser():
    p = argparse.ArgumentParser()
    p.add_argument("input", metavar="INPUT")
    p.add_argument("video")
    p.add_argument("-o", "--output")
    p.add_argument("--max-gap", type=int)
    p.add_argument("-n")
    return p


def test_flag_names_from_argparse():
    names = flag_names(_parser(), {"background": "--no-background"})
    assert {k: names[k] for k in ("input", "video", "output", "max_gap", "n", "background", "help")} == {
        "input": "INPUT", "video": "video", "output": "--output", "max_gap": "--max-gap", "n": "-n",
        "background": "--no-background", "help": "--help"}


def test_error_message_renames_the_leading_param():
    names = flag_names(_parser())
    assert error_message(fail("max_gap", "a positive number", 0), names) == "--max-gap: expected a positive number, got 0."
    assert error_message(fail("input", "a file", "x", "Fix it."), names) == "INPUT: expected a file, got x. Fix it."
    assert error_message(fail("output width", "even", 3), names) == "--output width: expected even, got 3."
    with pytest.raises(ValueError) as exc:
        check_number(0, "max_gap", low=1, integer=True)
    assert error_message(exc.value, names) == "--max-gap: expected a value in [1, inf], got 0. Choose --max-gap within [1, inf]."
    # not an option of this command, already an option name, or no param: unchanged
    for err in (fail("traj", "a clip", "none"), fail("--output", "a path", "x"), ValueError("input: bad")):
        assert error_message(err, names) == str(err)


def test_cli_error_names_the_option(tmp_path, capsys):
    assert cli.main(["pattern", str(tmp_path / "none.npz"), "-o", str(tmp_path / "no" / "p.pattern.npz")]) == 2
    assert capsys.readouterr().err == f"error: --output: expected a path in an existing folder, got {tmp_path / 'no' / 'p.pattern.npz'}. Create the folder first: mkdir -p {tmp_path / 'no'}\n"
    assert cli.main(["classify", str(tmp_path / "none.npz")]) == 2
    assert capsys.readouterr().err.startswith(f"error: INPUT: expected an existing NPZ file, got {tmp_path / 'none.npz'}.")
    assert cli.main(["train", str(tmp_path / "none"), "-o", str(tmp_path / "m"), "--styles", "walk"]) == 2
    assert capsys.readouterr().err == "error: --styles: expected at least two style names other than 'unknown', got 'walk'.\n"
    assert cli.main(["train", str(tmp_path / "none"), "-o", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err.startswith("error: CLIPS_DIR_OR_MANIFEST: expected an existing folder or .csv manifest")


def test_track_fill_lists_the_library_methods_and_the_library_checks_them(tmp_path, capsys):
    """--fill is plain text for argparse (no numpy at start-up); its help lists gaps.METHODS; a bad one is refused early."""
    from vision_motion.cli import track
    from vision_motion.gaps import METHODS

    p = argparse.ArgumentParser()
    track.add_arguments(p)
    assert p.parse_args(["v.mp4"]).fill == "periodic"
    assert track.FILL_METHODS == ", ".join(["periodic", *(m for m in METHODS if m != "periodic")])
    assert track.FILL_METHODS in " ".join(p.format_help().split())
    video = tmp_path / "v.mp4"
    video.write_bytes(b"not decoded: the method is checked first")
    assert cli.main(["track", str(video), "-o", str(tmp_path / "v.tracks.npz"), "--fill", "cubic"]) == 2
    assert capsys.readouterr().err.startswith("error: --fill: expected one of 'kinematic', 'periodic'")


def test_help_does_not_import_numpy():
    out = subprocess.run([sys.executable, "-c", "import sys, runpy; sys.argv = ['vision-motion', '--help']\n"
                          "try:\n    runpy.run_module('vision_motion', run_name='__main__')\nexcept SystemExit:\n    pass\n"
                          "print('numpy' in sys.modules)"], capture_output=True, text=True, check=True)
    assert out.stdout.strip().endswith("False")


# ---------------------------------------------------------------------------- global options and usage errors

@pytest.mark.parametrize("argv, expected", [
    (["-q", "track", "v.mp4"], (True, False, False)),
    (["track", "v.mp4", "-q"], (True, False, False)),
    (["--quiet", "-v", "track", "v.mp4"], (True, True, False)),
    (["--debug", "classify", "x.npz", "-v"], (False, True, True)),
    (["classify", "x.npz"], (False, False, False)),
])
def test_global_options_before_or_after_the_command(argv, expected):
    args = cli.build_parser().parse_args(argv)
    assert (args.quiet, args.verbose, args.debug) == expected


def test_global_options_reach_the_command(tmp_path, monkeypatch):
    """-q turns progress off, -v logs INFO and --debug re-raises, also when given before the command."""
    import logging

    from vision_motion.cli import classify

    seen = []
    monkeypatch.setattr(classify, "run", lambda args: seen.append(cli.progress_enabled(args)) or 0)
    assert cli.main(["-q", "-v", "classify", "x.npz"]) == 0 and seen == [False]
    assert logging.getLogger("vision_motion").level == logging.INFO
    with pytest.raises(Exception, match=r"expected an existing video file"):
        cli.main(["--debug", "track", str(tmp_path / "none.mp4"), "-o", str(tmp_path / "t.tracks.npz")])


@pytest.mark.parametrize("argv, pattern", [
    (["track"], r"^error: the following arguments are required: video\. See 'vision-motion track --help'\.$"),
    (["track", "v.mp4", "--max-gap", "z"], r"^error: argument --max-gap: invalid int value: 'z'\. See 'vision-motion track --help'\.$"),
    (["no-such-command"], r"^error: argument COMMAND: invalid choice: 'no-such-command' .*See 'vision-motion --help'\.$"),
    (["--bogus", "track", "v.mp4"], r"^error: unrecognized arguments: --bogus\. See 'vision-motion --help'\.$"),
])
def test_usage_errors_are_one_error_line(capsys, argv, pattern):
    import re

    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and re.search(pattern, err.strip()), err


# ---------------------------------------------------------------------------- train -o, outputs that are inputs

@pytest.fixture
def labelled(tmp_path):
    import json

    import vision_motion as vm

    clips = tmp_path / "clips"
    clips.mkdir()
    for style in ("walk", "run"):
        for az in (0, 20):
            vm.save(clips / f"{style}{az}.pattern.npz", vm.walker_pattern(style, azimuth=az))
            (clips / f"{style}{az}.json").write_text(json.dumps({"label": style, "azimuth_deg": az}))
    return clips


def test_train_twice_says_what_it_expects_and_overwrite_replaces(labelled, tmp_path, capsys):
    model = tmp_path / "model"
    argv = ["train", str(labelled), "-o", str(model), "--styles", "walk,run", "-q"]
    assert cli.main(argv) == 0
    assert cli.main(argv) == 2
    assert capsys.readouterr().err == (f"error: --output: expected a new or empty folder for the model, got {model} (holds a model). "
                                       "Choose a new folder, or add --overwrite to replace that model.\n")
    assert cli.main(argv + ["--overwrite", "--sigma", "0.3"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clips", "model"]  # no temporary folder left
    from vision_motion.model import load_model

    assert load_model(model).hyper_["sigma"] == 0.3


@pytest.mark.parametrize("case, pattern", [
    ("file", r"expected a new folder for the model, got .*out \(a file\)"),
    ("other files", r"expected a new or empty folder for the model, got .*out \(a folder with other files\)\. "
                    r"Choose a new folder; --overwrite replaces only a model folder"),
    ("the inputs", r"expected a path other than the input"),
    ("holds the inputs", r"expected a model folder outside the training inputs, got .*out \(it holds .*clips\)"),
])
def test_train_output_checked_before_training(labelled, tmp_path, capsys, case, pattern):
    import re

    out = tmp_path / "out"
    if case == "file":
        out.write_text("x")
    elif case == "other files":
        out.mkdir()
        (out / "notes.txt").write_text("x")
    elif case == "the inputs":
        out = labelled
    else:  # --overwrite would delete the clips with the old model
        out.mkdir()
        (out / "model.json").write_text("{}")
        labelled = labelled.rename(out / "clips")
    argv = ["train", str(labelled), "-o", str(out), "--styles", "walk,run", "-q", "--overwrite"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert re.search(r"^error: --output: " + pattern, err), err


def test_train_into_an_empty_folder(labelled, tmp_path):
    (tmp_path / "empty").mkdir()
    assert cli.main(["train", str(labelled), "-o", str(tmp_path / "empty"), "--styles", "walk,run", "-q"]) == 0
    assert (tmp_path / "empty" / "model.json").is_file()


@pytest.mark.parametrize("command", ["pattern", "pattern --reference", "track", "import-bvh"])
def test_output_equal_to_an_input_is_refused(tmp_path, capsys, command):
    import vision_motion as vm

    src = {"pattern": "x.tracks.npz", "pattern --reference": "r.pattern.npz", "track": "x.npz", "import-bvh": "x.bvh"}[command]
    path = tmp_path / src
    if command == "pattern --reference":
        vm.save(path, vm.walker_pattern("walk"))
    else:
        path.write_bytes(b"an input that must survive")
    before = path.read_bytes()
    argv = {"pattern": ["pattern", str(path), "-o", str(path)],
            "pattern --reference": ["pattern", str(tmp_path / "in.tracks.npz"), "--reference", str(path), "-o", str(path)],
            "track": ["track", str(path), "-o", str(tmp_path / "." / src)],
            "import-bvh": ["import-bvh", str(path), "-o", str(path)]}[command]
    assert cli.main(argv + ["-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --output: expected a path other than the input, got "), err
    assert path.read_bytes() == before


def _bad_patterns(tmp_path):
    import numpy as np

    from vision_motion.containers import Pattern, save
    from vision_motion.walker import walker_pattern

    walk = walker_pattern("walk").points
    return {"zeros": save(tmp_path / "zeros.pattern.npz", Pattern(points=np.zeros_like(walk))),
            "negated": save(tmp_path / "negated.pattern.npz", Pattern(points=-walk))}


@pytest.mark.parametrize("command", ["classify", "estimate"])
def test_inputs_that_are_not_a_moving_cycle_are_refused(tmp_path, capsys, command):
    for name, path in _bad_patterns(tmp_path).items():
        assert cli.main([command, str(path), "--json"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: INPUT: expected a normalised moving gait cycle") and f"in {path}." in err, err


def test_pattern_refuses_a_reference_that_is_not_a_moving_cycle(tmp_path, capsys):
    path = _bad_patterns(tmp_path)["negated"]
    out = tmp_path / "p.pattern.npz"
    assert cli.main(["pattern", str(path), "--reference", str(path), "-o", str(out)]) == 2
    assert capsys.readouterr().err.startswith("error: --reference: expected a normalised moving gait cycle (hip at the origin")
    assert not out.exists()


def test_cli_analyse_is_classify_and_estimate_in_one_pass(tmp_path, capsys):
    import json

    from vision_motion import walker_pattern
    from vision_motion.containers import save

    run_pattern = tmp_path / "run.pattern.npz"
    save(run_pattern, walker_pattern("run", azimuth=15, elevation=-8, random_state=21))

    def _json_out(capsys):
        return json.loads(capsys.readouterr().out)

    assert cli.main(["analyse", str(run_pattern), "--json"]) == 0
    res = _json_out(capsys)
    assert cli.main(["classify", str(run_pattern), "--json"]) == 0
    cls = _json_out(capsys)
    assert cli.main(["estimate", str(run_pattern), "--json", "--max-cycles", "0"]) == 0
    est = _json_out(capsys)
    assert list(res)[:3] == ["label", "scores", "weights"] and {**cls, **est}.items() <= res.items()
    assert cli.main(["analyse", str(run_pattern)]) == 0
    out = capsys.readouterr().out
    assert "label: run" in out and "direction_deg" in out
    assert cli.main(["classify", str(run_pattern), "--max-cycles", "-1"]) == 2
    assert capsys.readouterr().err.startswith("error: --max-cycles: ")


# ---------------------------------------------------------------------------- import-motion (alias import-bvh)

import csv  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


def _table(path: Path, n: int = 6) -> np.ndarray:
    from vision_motion.markers import MARKER_NAMES

    j = np.random.default_rng(3).normal(size=(n, len(MARKER_NAMES), 3))
    j[:, :, 0] += np.arange(n)[:, None] * 0.05  # moving along +x
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"{m}_{a}" for m in MARKER_NAMES for a in "xyz"])
        w.writerows(j.reshape(n, -1).tolist())
    return j


@pytest.mark.parametrize("command", ["import-motion", "import-bvh"])
def test_import_motion_table_and_alias(tmp_path, capsys, command):
    from vision_motion.motion import load_motion3d

    j = _table(tmp_path / "t.csv")
    out = tmp_path / "t.motion.npz"
    assert cli.main([command, str(tmp_path / "t.csv"), "--fps", "40", "-o", str(out), "--json", "--quiet"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "table" and info["skeleton"] == "markers" and info["frames"] == 6 and info["fps"] == 40.0
    m = load_motion3d(out)
    np.testing.assert_allclose(m.joints3d, j, atol=1e-12)
    assert m.fps == 40.0 and m.meta["format"] == "table"


def test_import_motion_overrides_and_errors(tmp_path, capsys):
    from vision_motion.motion import load_motion3d

    j = _table(tmp_path / "t.txt")
    out = tmp_path / "t.motion.npz"
    assert cli.main(["import-motion", str(tmp_path / "t.txt"), "--format", "table", "--skeleton", "markers", "--fps", "10",
                     "--scale", "0.5", "-o", str(out)]) == 0
    np.testing.assert_allclose(load_motion3d(out).joints3d, 0.5 * j, atol=1e-12)
    for extra, pattern in ((["--skeleton", "BN"], "error: --skeleton: expected one of"),
                           (["--format", "fbx"], "error: --format: expected one of"),
                           ([], "error: --fps: expected the frame rate of the table"),  # a table without one
                           ):
        assert cli.main(["import-motion", str(tmp_path / "t.txt"), *extra, "-o", str(tmp_path / "x.npz")]) == 2
        err = capsys.readouterr().err
        assert err.startswith(pattern) and err.count("\n") == 1, err
    assert cli.main(["import-motion", str(tmp_path / "none.c3d"), "-o", str(tmp_path / "x.npz")]) == 2
    assert capsys.readouterr().err.startswith("error: FILE: expected an existing motion file")
    assert not (tmp_path / "x.npz").exists()


@pytest.mark.mocap
@pytest.mark.parametrize("rel, fmt, skeleton, fps", [
    ("mocap/cmu-amc/07/07_01.amc", "amc", "CMU-ASF", 120.0),
    ("gait/biomechzoo/HC002D_Straight_HC002D06.c3d", "c3d", "PiG", 100.0),
    ("gait/ucalgary/subject10_Seq_1_Gen_M_GeometricPositions_N.csv", "table", "kinect_v2", 30.0),
    ("mocap/walk/dataset-2_walk_normal_001.bvh", "bvh", "BN", 30.0),
])
def test_import_motion_real_files(tmp_path, capsys, rel, fmt, skeleton, fps):
    path = SHARED / rel
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    from vision_motion.motion import load_motion3d, read_motion

    out = tmp_path / "r.motion.npz"
    assert cli.main(["import-motion", str(path), "-o", str(out), "--json", "--quiet"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["format"], info["skeleton"], info["fps"]) == (fmt, skeleton, fps)
    m = load_motion3d(out)
    np.testing.assert_array_equal(m.joints3d, read_motion(path).joints3d)
