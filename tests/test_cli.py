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
        "heavy = [m for m in ('cv2', 'cvxpy', 'sklearn', 'matplotlib', 'scipy') if m in sys.modules]; print(heavy)"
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


def test_track_fill_choices_are_the_library_methods():
    from vision_motion.cli import track
    from vision_motion.gaps import METHODS

    p = argparse.ArgumentParser()
    track.add_arguments(p)
    assert p.parse_args(["v.mp4"]).fill == "periodic"
    listed = "{" + ",".join(["periodic", *(m for m in METHODS if m != "periodic")]) + "}"
    assert f"[--fill {listed}]" in p.format_usage()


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
