"""Several outputs replaced together or not at all (vision_motion._outputs)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest

from conftest import ROOT
from vision_motion import _outputs
from vision_motion._outputs import check_targets, replace_together
from vision_motion.errors import InputError


def _old_set(folder):
    paths = {"a": folder / "x.txt", "b": folder / "x.json"}
    for what, p in paths.items():
        p.write_text(f"old {what}")
    return paths


def _contents(folder):
    return {p.name: p.read_text() for p in sorted(folder.iterdir())}


def _write(tmp, tag="new"):
    for what, t in tmp.items():
        t.write_text(f"{tag} {what}")


def test_all_outputs_are_replaced_and_no_temporary_file_stays(tmp_path):
    paths = _old_set(tmp_path)
    with replace_together(paths) as tmp:
        assert all(t.parent == tmp_path and t.name.startswith(".") for t in tmp.values())
        _write(tmp)
    assert _contents(tmp_path) == {"x.json": "new b", "x.txt": "new a"}


def test_a_failure_before_the_renames_keeps_the_old_outputs(tmp_path):
    paths = _old_set(tmp_path)
    with pytest.raises(OSError, match="disk full"):
        with replace_together(paths) as tmp:
            tmp["a"].write_text("new a")
            raise OSError("disk full")
    assert _contents(tmp_path) == {"x.json": "old b", "x.txt": "old a"}


@pytest.mark.parametrize("exc", [KeyboardInterrupt, OSError])
def test_an_interruption_inside_the_rename_phase_restores_the_old_outputs(tmp_path, monkeypatch, exc):
    paths = {**_old_set(tmp_path), "c": tmp_path / "x.new"}   # "c" had no earlier file

    def interrupt(target):
        if target.name == "x.json":
            raise exc()

    monkeypatch.setattr(_outputs, "_after_rename", interrupt)
    with pytest.raises(exc):
        with replace_together(paths) as tmp:
            _write(tmp)
    assert _contents(tmp_path) == {"x.json": "old b", "x.txt": "old a"}


def test_a_block_that_skips_an_output_is_refused(tmp_path):
    paths = _old_set(tmp_path)
    with pytest.raises(InputError, match="every output written, got no b"):
        with replace_together(paths) as tmp:
            tmp["a"].write_text("new a")
    assert _contents(tmp_path) == {"x.json": "old b", "x.txt": "old a"}


def test_blocked_paths_are_refused_before_anything_is_written(tmp_path):
    (tmp_path / "x.json").mkdir()
    with pytest.raises(InputError, match=r"output: expected a regular file or a new path for the b, got .*x\.json \(a folder\)"):
        check_targets({"a": tmp_path / "x.txt", "b": tmp_path / "x.json"})
    os.mkfifo(tmp_path / "fifo.txt")
    with pytest.raises(InputError, match=r"fifo\.txt \(not a regular file\)"):
        with replace_together({"a": tmp_path / "fifo.txt"}):
            raise AssertionError("the block must not run")
    with pytest.raises(InputError, match="a different path for every output"):
        check_targets({"a": tmp_path / "y", "b": tmp_path / "." / "y"})
    with pytest.raises(InputError, match="existing folder for the a"):
        check_targets({"a": tmp_path / "no" / "y"})


def test_long_names_keep_their_temporary_names_short(tmp_path):
    name = "n" * 250 + ".npz"
    with replace_together({"a": tmp_path / name}) as tmp:
        assert len(tmp["a"].name.encode()) <= _outputs.MAX_NAME_BYTES and tmp["a"].suffix == ".npz"
        tmp["a"].write_text("x")
    assert (tmp_path / name).read_text() == "x"


def test_sigint_during_the_rename_phase_is_delivered_after_it(tmp_path):
    """A real SIGINT at the rename point: every output is new (it was held back), then the process stops."""
    code = textwrap.dedent(f"""
        import os, signal, sys
        from pathlib import Path
        from vision_motion import _outputs
        _outputs._after_rename = lambda target: os.kill(os.getpid(), signal.SIGINT)
        folder = Path({str(tmp_path)!r})
        try:
            with _outputs.replace_together({{"a": folder / "x.txt", "b": folder / "x.json"}}) as tmp:
                for what, t in tmp.items():
                    t.write_text("new " + what)
        except KeyboardInterrupt:
            sys.exit(130)
        sys.exit(0)
    """)
    _old_set(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    rc = subprocess.run([sys.executable, "-c", code], env=env, timeout=120).returncode
    assert rc == 130
    assert _contents(tmp_path) == {"x.json": "new b", "x.txt": "new a"}
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_temporaries_a_killed_run_left_are_cleaned_by_the_next_replace(tmp_path):
    """replace_together names its temporaries as _io does, so a run killed before its renames leaves nothing
    the next write of the same outputs does not remove."""
    from vision_motion import _io

    target = tmp_path / "clip.mp4"
    stale = _io.temp_path(target)
    stale.write_bytes(b"left by kill -9")
    os.utime(stale, (1.0, 1.0))
    with _outputs.replace_together({"video": target}) as tmp:
        assert tmp["video"].name.startswith(_io.TEMP_PREFIX)
        tmp["video"].write_bytes(b"new")
    assert not stale.exists() and target.read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.mp4"]
