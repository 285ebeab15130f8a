import csv
import json

import pytest

from vision_motion import cli, demo

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("style, degree, expected", [("walk", 0.0, "walk"), ("march", 0.0, "walk"), ("march", 0.5, "march"), ("run", 0.0, "run")])
def test_expected_label(style, degree, expected):
    assert demo.expected_label(style, degree) == expected


def test_quick_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli.main(["demo", "--quick", "-o", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["true_style"] for r in rows] == ["walk", "run", "limp", "march"]
    assert all(r["error"] == "" for r in rows)
    assert all(r["predicted"] == r["expected"] for r in rows)  # one clip per style, recognised through video
    doc = json.loads((out / "results.json").read_text())
    assert doc["n_correct"] == 4 and doc["accuracy"] == 1.0
    for name in ("tracks", "pattern", "weights", "confusion"):
        assert (out / f"{name}.png").read_bytes()[:8] == PNG
    assert (out / "morph_walk_run.mp4").stat().st_size > 0 and (out / "morph_walk_run.pattern.npz").is_file()
    assert "accuracy: 4/4 = 100%" in text
    for r in rows:
        assert r["clip"] in text


@pytest.mark.slow
def test_demo_renders_when_no_bundled_clips(tmp_path, monkeypatch):
    monkeypatch.setattr(demo, "BUNDLED_CLIPS", tmp_path / "none")
    res = demo.run_demo(tmp_path / "demo", quick=True)
    assert res["n_clips"] == 4 and (tmp_path / "demo" / "clips").is_dir()
    assert sorted(p.name for p in (tmp_path / "demo" / "clips").glob("*.mp4")) == sorted(
        r["clip"] for r in res["rows"])
    assert res["n_correct"] == 4


def test_clips_folder_that_does_not_exist_is_an_error(tmp_path, capsys):
    """An explicit --clips must hold a manifest.csv: no rendering of the demo's own clips, exit 2, nothing written."""
    out = tmp_path / "demo"
    assert cli.main(["demo", "--clips", str(tmp_path / "no" / "such"), "-o", str(out), "--quiet"]) == 2
    assert capsys.readouterr().err == (f"error: --clips: expected a folder of clips with a manifest.csv, got {tmp_path / 'no' / 'such'} "
                                       "(no such folder). Point it at a folder made by scripts/make_synthetic_videos.py, or leave "
                                       "it out to use the bundled clips.\n")
    (tmp_path / "empty").mkdir()
    assert cli.main(["demo", "--clips", str(tmp_path / "empty"), "-o", str(out), "--quiet"]) == 2
    assert "(no manifest.csv)" in capsys.readouterr().err
    assert not out.exists()


HEADER = "file,style,direction,azimuth,elevation,march_degree,projection"


@pytest.mark.parametrize("text, pattern", [
    ("file,style\na.mp4,walk\n", r"^error: --clips: expected a manifest\.csv with the columns file, style, projection, march_degree, "
                                  r"direction, azimuth, elevation, got .*manifest\.csv without projection, march_degree, direction"),
    (HEADER + "\na.mp4,walk,0,abc,10,0,parallel\n", r"^error: .*manifest\.csv:2: azimuth: expected a finite number, got 'abc'"),
    (HEADER + "\na.mp4,walk,0,0,10,0,sideways\n", r"^error: .*manifest\.csv:2: projection: expected one of 'parallel', 'perspective', got 'sideways'"),
    (HEADER + "\n,walk,0,0,10,0,parallel\n", r"^error: .*manifest\.csv:2: file: expected a clip file name, got an empty cell"),
    (HEADER + "\n", r"^error: --clips: expected a manifest\.csv listing at least one clip"),
    # a byte-order mark (a spreadsheet's "CSV UTF-8") does not hide the first column
    ("\ufeff" + HEADER + "\na.mp4,walk,0,0,1e999,0,parallel\n", r"manifest\.csv:2: elevation: expected a finite number, got inf"),
])
def test_bad_manifest_is_one_error_line(tmp_path, capsys, text, pattern):
    import re

    clips = tmp_path / "clips"
    clips.mkdir()
    (clips / "manifest.csv").write_text(text, encoding="utf-8")
    assert cli.main(["demo", "--clips", str(clips), "-o", str(tmp_path / "demo"), "--quiet"]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), lines
    assert not (tmp_path / "demo").exists()


def test_report_folder_may_not_hold_the_clips_outputs_would_replace(tmp_path):
    from vision_motion.errors import InputError

    clips = tmp_path / "clips"
    clips.mkdir()
    (clips / "results.csv").write_bytes(b"a clip named like a report file")
    (clips / "manifest.csv").write_text(HEADER + "\nresults.csv,walk,0,0,0,0,parallel\n")
    with pytest.raises(InputError, match=r"^out_dir: expected a path other than the input"):
        demo.run_demo(clips, clips_dir=clips)
