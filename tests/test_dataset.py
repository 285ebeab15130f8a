import dataclasses
import json
from pathlib import Path

import pytest

from vision_motion import dataset
from vision_motion.containers import save
from vision_motion.errors import InputError
from vision_motion.walker import walker_pattern

STYLES = ("walk", "run", "limp", "march")


@pytest.fixture
def folder(tmp_path):
    """Two labelled patterns (one in a sub-folder), one unlabelled pattern that carries its own label, a note."""
    root = tmp_path / "clips"
    (root / "sub").mkdir(parents=True)
    save(root / "b_run.pattern.npz", walker_pattern("run", azimuth=10.0))
    (root / "b_run.json").write_text(json.dumps({"style": "run", "azimuth_deg": 10, "prototype": "no"}))
    save(root / "sub" / "a_walk.pattern.npz", walker_pattern("walk"))
    (root / "sub" / "a_walk.json").write_text(json.dumps({"label": "walk", "direction_deg": "-5", "march_degree": ""}))
    save(root / "c_own.pattern.npz", walker_pattern("limp").replace(label="limp", params={"azimuth_deg": 3.0}))
    (root / "notes.txt").write_text("not an input")
    return root


def test_input_names():
    assert dataset.input_stem("x/a.tracks.npz") == "a" and dataset.input_stem("a.pattern.npz") == "a"
    assert dataset.input_stem("clip.mp4") == "clip" and dataset.input_stem("a.b.npz") == "a.b"


def test_scan_folder(folder):
    ds = dataset.scan_folder(folder)
    assert ds.source == folder and len(ds) == 3
    assert [e.path.relative_to(folder).as_posix() for e in ds] == ["b_run.pattern.npz", "c_own.pattern.npz", "sub/a_walk.pattern.npz"]
    run, own, walk = ds.inputs
    assert (run.label, dict(run.params), run.prototype, run.where) == ("run", {"azimuth_deg": 10.0}, False, str(folder / "b_run.json"))
    assert (own.label, own.params, own.prototype, own.where) == (None, None, True, str(folder / "c_own.pattern.npz"))
    assert (walk.label, dict(walk.params), walk.prototype) == ("walk", {"direction_deg": -5.0}, True)
    assert ds.prototypes == [False, True, True]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ds.inputs = ()


def test_scan_folder_errors(tmp_path):
    root = tmp_path / "d"
    root.mkdir()
    with pytest.raises(InputError, match=r"^source: expected a folder with videos, \.tracks\.npz or \.pattern\.npz files, got .*\(none found\)\.$"):
        dataset.scan_folder(root)
    (root / "a.tracks.npz").write_bytes(b"x")
    with pytest.raises(InputError, match=r"a\.tracks\.npz: expected a label sidecar a\.json, got none\. Add NAME\.json"):
        dataset.scan_folder(root)
    (root / "a.json").write_text("[1, 2]")
    with pytest.raises(InputError, match=r"a\.json: expected a JSON object with a 'label', got list"):
        dataset.scan_folder(root)
    (root / "a.json").write_text(json.dumps({"label": "walk", "prototype": "maybe"}))
    with pytest.raises(InputError, match=r"a\.json: prototype: expected 1/0 or true/false, got 'maybe'"):
        dataset.scan_folder(root)
    (root / "a.json").write_text(json.dumps({"label": "walk", "elevation_deg": float("inf")}))
    with pytest.raises(InputError, match=r"a\.json: elevation_deg: expected a finite number"):
        dataset.scan_folder(root)


def _manifest(folder, lines):
    path = folder / "manifest.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_read_manifest(folder):
    path = _manifest(folder, ["path,label,direction_deg,prototype", "sub/a_walk.pattern.npz,walk,-5,1",
                              "b_run.pattern.npz, run ,,0", "c_own.pattern.npz,,,"])
    ds = dataset.read_manifest(path)
    assert ds.source == path
    assert [e.path for e in ds] == [(folder / p).resolve() for p in ("sub/a_walk.pattern.npz", "b_run.pattern.npz", "c_own.pattern.npz")]
    assert [e.label for e in ds] == ["walk", "run", None]
    assert [dict(e.params) for e in ds] == [{"direction_deg": -5.0}, {}, {}]
    assert ds.prototypes == [True, False, True]
    assert [e.where for e in ds] == [f"{path}:{i}" for i in (2, 3, 4)]


def test_read_manifest_paths(folder, tmp_path):
    save(tmp_path / "outside.pattern.npz", walker_pattern("run"))
    path = _manifest(folder, ["path,label", "../outside.pattern.npz,run"])
    with pytest.raises(InputError, match=r"manifest\.csv:2: expected a path inside the manifest's folder .*, got '\.\./outside\.pattern\.npz'"):
        dataset.read_manifest(path)
    assert dataset.read_manifest(path, allow_absolute=True).inputs[0].path == (tmp_path / "outside.pattern.npz").resolve()
    _manifest(folder, ["path,label", f"{tmp_path / 'outside.pattern.npz'},run"])
    with pytest.raises(InputError, match=r"manifest\.csv:2: expected a path inside the manifest's folder"):
        dataset.read_manifest(path)
    assert len(dataset.read_manifest(path, allow_absolute=True)) == 1


@pytest.mark.parametrize("lines, pattern", [
    (["path,label", "missing.pattern.npz,walk"], r"manifest\.csv:2: expected an existing input file, got .*missing\.pattern\.npz"),
    (["path,label", ",walk"], r"manifest\.csv:2: expected a path, got an empty path column"),
    (["file,style", "b_run.pattern.npz,run"], r"manifest\.csv: expected a CSV with a header row containing 'path' and 'label', got the columns 'file', 'style'\. First line"),
    (["path,label"], r"manifest\.csv: expected a CSV with a header row containing 'path' and 'label', got no rows"),
    (["path,label,prototype", "b_run.pattern.npz,run,2"], r"manifest\.csv:2: prototype: expected 1/0 or true/false, got '2'"),
    (["path,label,direction_deg", "b_run.pattern.npz,run,abc"], r"manifest\.csv:2: direction_deg: expected a finite number, got 'abc'"),
    (["path,label,direction_deg", "b_run.pattern.npz,run,1e999"], r"manifest\.csv:2: direction_deg: expected a finite number, got inf"),
    (["path,label", "b_run\0.pattern.npz,run"], r"manifest\.csv:2: expected a path without NUL bytes, got 'b_run\\x00\.pattern\.npz'"),
])
def test_read_manifest_errors(folder, lines, pattern):
    with pytest.raises(InputError, match=pattern):
        dataset.read_manifest(_manifest(folder, lines))


def test_read_manifest_not_utf8(folder):
    path = folder / "manifest.csv"
    path.write_bytes(b"path,label\n\xff\xfe,walk\n")
    with pytest.raises(InputError, match=r"manifest\.csv: expected a CSV manifest \(UTF-8, header path,label,\.\.\.\), got unreadable"):
        dataset.read_manifest(path)


def test_read_manifest_accepts_a_byte_order_mark(folder):
    """A spreadsheet's "CSV UTF-8" starts with a BOM; the header is still path,label."""
    path = folder / "manifest.csv"
    path.write_bytes("\ufeffpath,label,azimuth_deg\nb_run.pattern.npz,run,10\n".encode("utf-8"))
    ds = dataset.read_manifest(path)
    assert [(e.label, dict(e.params)) for e in ds] == [("run", {"azimuth_deg": 10.0})]


def test_sidecar_non_numeric_and_deep_json(folder):
    (folder / "b_run.json").write_text(json.dumps({"style": "run", "azimuth_deg": "abc"}))
    with pytest.raises(InputError, match=r"b_run\.json: azimuth_deg: expected a finite number, got 'abc'"):
        dataset.scan_folder(folder)
    (folder / "b_run.json").write_text(json.dumps({"style": "run", "azimuth_deg": [1]}))
    with pytest.raises(InputError, match=r"b_run\.json: azimuth_deg: expected a finite number, got \[1\]"):
        dataset.scan_folder(folder)
    (folder / "b_run.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputError, match=r"b_run\.json: expected JSON nested at most \d+ levels deep"):
        dataset.scan_folder(folder)


def test_read_labelled_dispatch(folder, tmp_path):
    assert dataset.read_labelled(folder) == dataset.scan_folder(folder)
    path = _manifest(folder, ["path,label", "b_run.pattern.npz,run"])
    assert dataset.read_labelled(path) == dataset.read_manifest(path)
    with pytest.raises(InputError, match=r"^source: expected a folder or a \.csv manifest, got .*notes\.txt\.$"):
        dataset.read_labelled(folder / "notes.txt")
    with pytest.raises(InputError, match=r"^source: expected an existing folder or \.csv manifest, got .*nope\. Check the path"):
        dataset.read_labelled(tmp_path / "nope")
    with pytest.raises(InputError, match=r"^source: expected a path without NUL bytes"):
        dataset.read_labelled(str(tmp_path / "no\0pe"))


def test_load_patterns(folder):
    ds = dataset.scan_folder(folder)
    pats = dataset.load_patterns(ds, STYLES)
    assert [p.label for p in pats] == ["run", "limp", "walk"]
    assert [dict(p.params) for p in pats] == [{"azimuth_deg": 10.0}, {"azimuth_deg": 3.0}, {"direction_deg": -5.0}]
    assert (pats[0].points == walker_pattern("run", azimuth=10.0).points).all()


def test_load_patterns_checks_labels_first(folder, tmp_path):
    never_read = dataset.LabelledInput(path=tmp_path / "nope.pattern.npz", label="walk", params={}, prototype=True, where="row 1")
    bad = dataset.LabelledInput(path=tmp_path / "nope.pattern.npz", label="skip", params={}, prototype=True, where="row 2")
    with pytest.raises(InputError, match=r"^row 2: expected a label among walk, run, got 'skip'\. Fix the label"):
        dataset.load_patterns(dataset.LabelledSet(inputs=(never_read, bad), source=Path("x")), ("walk", "run"))
    own = dataset.scan_folder(folder).inputs[1]  # its pattern says limp
    with pytest.raises(InputError, match=r"c_own\.pattern\.npz: expected a label among walk, run, got 'limp'\. Add a sidecar"):
        dataset.load_patterns(dataset.LabelledSet(inputs=(own,), source=folder), ("walk", "run"))


def test_load_patterns_refuses_a_row_that_is_not_a_moving_cycle(folder):
    import numpy as np

    from vision_motion.containers import Pattern

    save(folder / "b_run.pattern.npz", Pattern(points=-walker_pattern("run").points))
    with pytest.raises(InputError, match=r"b_run\.json: expected a normalised moving gait cycle .*upside down.* in .*b_run\.pattern\.npz"):
        dataset.load_patterns(dataset.scan_folder(folder), STYLES)
    save(folder / "b_run.pattern.npz", Pattern(points=np.zeros_like(walker_pattern("run").points)))
    with pytest.raises(InputError, match=r"a mean hip-head distance of 0"):
        dataset.load_patterns(dataset.scan_folder(folder), STYLES)
