"""Labelled inputs for training a model: a folder of clips with JSON sidecars, or a CSV manifest.

Two ways to say what each input shows:

- a folder (searched recursively) of videos, ``.tracks.npz`` or ``.pattern.npz``
  files, each labelled by a sidecar ``NAME.json`` with ``label`` (or ``style``),
  optional parameters (:data:`vision_motion.model.ESTIMATED_PARAMS`) and
  ``prototype`` -- the sidecars :func:`vision_motion.render.render_clip` writes;
  a ``.pattern.npz`` without a sidecar keeps the label and parameters it stores;
- a CSV manifest with a header ``path,label[,parameter columns][,prototype]``
  whose paths are relative to the manifest's folder (and may not leave it
  unless ``allow_absolute``).

Reading a set (:func:`read_labelled`) only looks at the listing and the
sidecars; :func:`load_patterns` then turns every input into a labelled
:class:`~vision_motion.containers.Pattern`.
"""
from __future__ import annotations

import csv
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._io import VIDEO_EXTENSIONS, load_json
from ._log import progress as _progress
from ._validation import check_number, check_path, fail

PATTERN_SUFFIX = ".pattern.npz"
"""File name ending of a saved :class:`~vision_motion.containers.Pattern`."""

TRACKS_SUFFIX = ".tracks.npz"
"""File name ending of saved :class:`~vision_motion.containers.Trajectories`."""


@dataclass(frozen=True)
class LabelledInput:
    """One input file and what it is labelled as.

    Attributes
    ----------
    path : Path
        The video, ``.tracks.npz`` or ``.pattern.npz`` file.
    label : str or None
        Its style; ``None`` takes the label stored in the pattern.
    params : dict of str to float, or None
        Its continuous parameters (keys among ``ESTIMATED_PARAMS``); ``None``
        takes the parameters stored in the pattern.
    prototype : bool
        Whether it becomes a prototype of the model (every input trains the
        parameter networks).
    where : str
        The sidecar or manifest line that labels it, for error messages.
    """

    path: Path
    label: str | None
    params: Mapping[str, float] | None
    prototype: bool
    where: str


@dataclass(frozen=True)
class LabelledSet:
    """The labelled inputs of a folder or manifest, in a fixed order.

    Attributes
    ----------
    inputs : tuple of LabelledInput
        One per input file (folder: sorted by path; manifest: row order).
    source : Path
        The folder or manifest they were read from.
    """

    inputs: tuple[LabelledInput, ...]
    source: Path

    def __len__(self) -> int:
        return len(self.inputs)

    def __iter__(self) -> Iterator[LabelledInput]:
        return iter(self.inputs)

    @property
    def prototypes(self) -> list[bool]:
        """Whether each input is a prototype, shape (n_inputs,)."""
        return [bool(e.prototype) for e in self.inputs]


def input_stem(path: str | os.PathLike) -> str:
    """The name of an input without its ending (``a.tracks.npz`` -> ``a``, ``a.mp4`` -> ``a``)."""
    p = Path(os.fspath(path))
    for suffix in (PATTERN_SUFFIX, TRACKS_SUFFIX):
        if p.name.endswith(suffix):
            return p.name[: -len(suffix)]
    return p.stem


def is_input(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a file a model can be trained on (a video, tracks or a pattern)."""
    p = Path(os.fspath(path))
    return p.is_file() and (p.suffix.lower() in VIDEO_EXTENSIONS or p.name.endswith((PATTERN_SUFFIX, TRACKS_SUFFIX)))


def _truthy(value: Any, where: str) -> bool:
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("1", "true", "yes", "y", ""):
        return True
    if text in ("0", "false", "no", "n"):
        return False
    raise fail(where, "1/0 or true/false", repr(value))


def _number(value: Any) -> Any:
    """A manifest cell or sidecar value as a float when it is numeric text; anything else unchanged (checked later)."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _params(doc: Mapping[str, Any], where: str) -> dict[str, float]:
    from .model import ESTIMATED_PARAMS

    out = {}
    for key in ESTIMATED_PARAMS:
        v = doc.get(key)
        if v is not None and str(v).strip() != "":
            out[key] = check_number(_number(v), f"{where}: {key}")
    return out


def scan_folder(folder: str | os.PathLike, param: str = "source") -> LabelledSet:
    """The inputs below ``folder`` (recursively), labelled by their JSON sidecars.

    Parameters
    ----------
    folder : path-like
        Folder of videos, ``.tracks.npz`` or ``.pattern.npz`` files; each has a
        sidecar ``NAME.json`` (``label`` or ``style``, optional parameters and
        ``prototype``), except patterns, which may carry their own label.
    param : str
        Name of the folder argument in error messages.

    Returns
    -------
    LabelledSet
    """
    root = Path(os.fspath(folder))
    entries = []
    for path in sorted(p for p in root.rglob("*") if is_input(p)):
        sidecar = path.with_name(input_stem(path) + ".json")
        if not sidecar.is_file():
            if path.name.endswith(PATTERN_SUFFIX):
                entries.append(LabelledInput(path=path, label=None, params=None, prototype=True, where=str(path)))
                continue
            raise fail(str(path), f"a label sidecar {sidecar.name}", "none", "Add NAME.json with a 'label', or use a CSV manifest.")
        doc = load_json(sidecar, str(sidecar))
        if not isinstance(doc, dict):
            raise fail(str(sidecar), "a JSON object with a 'label'", type(doc).__name__)
        label = doc.get("label", doc.get("style"))
        entries.append(LabelledInput(path=path, label=label, params=_params(doc, str(sidecar)),
                                     prototype=_truthy(doc.get("prototype", True), f"{sidecar}: prototype"), where=str(sidecar)))
    if not entries:
        raise fail(param, "a folder with videos, .tracks.npz or .pattern.npz files", f"{root} (none found)")
    return LabelledSet(inputs=tuple(entries), source=root)


def read_manifest(manifest: str | os.PathLike, *, allow_absolute: bool = False) -> LabelledSet:
    """The inputs listed in a CSV manifest (``path,label[,parameters...][,prototype]``).

    Parameters
    ----------
    manifest : path-like
        UTF-8 CSV file with a header row containing ``path`` and ``label``;
        optional columns are the parameters and ``prototype`` (1/0, default 1).
    allow_absolute : bool
        Let paths be absolute or leave the manifest's folder.

    Returns
    -------
    LabelledSet
    """
    manifest = Path(os.fspath(manifest))
    base = manifest.parent.resolve()
    try:
        with open(manifest, newline="", encoding="utf-8-sig") as fh:  # -sig: a spreadsheet's byte-order mark
            reader = csv.DictReader(fh)
            rows = list(reader)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise fail(str(manifest), "a CSV manifest (UTF-8, header path,label,...)", f"unreadable ({exc})") from exc
    columns = [c for c in (reader.fieldnames or []) if c is not None]
    if not rows or "path" not in columns or "label" not in columns:
        raise fail(str(manifest), "a CSV with a header row containing 'path' and 'label'",
                   f"the columns {', '.join(repr(c) for c in columns)}" if rows else "no rows",
                   "First line e.g.: path,label,direction_deg")
    entries = []
    for i, row in enumerate(rows, start=2):
        where = f"{manifest}:{i}"
        raw = (row.get("path") or "").strip()
        if not raw:
            raise fail(where, "a path", "an empty path column")
        p = check_path(raw, where)
        full = (p if p.is_absolute() else base / p).resolve()
        if not allow_absolute and (p.is_absolute() or not full.is_relative_to(base)):
            raise fail(where, f"a path inside the manifest's folder {base}", repr(raw),
                       "Move the file below that folder or pass --allow-absolute.")
        if not full.is_file():
            raise fail(where, "an existing input file", str(full), "Check the path (relative to the manifest's folder).")
        entries.append(LabelledInput(
            path=full, label=(row.get("label") or "").strip() or None, params=_params(row, where),
            prototype=_truthy(row.get("prototype", "1") if row.get("prototype") is not None else "1", f"{where}: prototype"),
            where=where))
    return LabelledSet(inputs=tuple(entries), source=manifest)


def read_labelled(source: str | os.PathLike, *, allow_absolute: bool = False) -> LabelledSet:
    """The labelled inputs of a folder (:func:`scan_folder`) or a ``.csv`` manifest (:func:`read_manifest`)."""
    src = check_path(source, "source")
    if src.is_dir():
        return scan_folder(src, "source")
    if src.is_file() and src.suffix.lower() == ".csv":
        return read_manifest(src, allow_absolute=allow_absolute)
    if src.exists():
        raise fail("source", "a folder or a .csv manifest", str(src))
    raise fail("source", "an existing folder or .csv manifest", str(src), "Check the path and spelling.")


def load_patterns(dataset: LabelledSet, styles: Sequence[str], *, progress: bool = False) -> list[Any]:
    """The normalised :class:`~vision_motion.containers.Pattern` of every input, label and parameters attached.

    Labels outside ``styles`` are an error (checked for every input before any
    is loaded). Inputs are tracked and normalised by
    :func:`vision_motion.pipeline.load_pattern`, without phase alignment to a model.

    Parameters
    ----------
    dataset : LabelledSet
        The inputs.
    styles : sequence of str
        The allowed labels.
    progress : bool
        Show a progress bar.

    Returns
    -------
    list of Pattern
        One per input, in the order of ``dataset``.
    """
    from ._checks_pattern import check_moving_cycle
    from .pipeline import load_pattern

    styles = list(styles)
    for e in dataset:
        if e.label is not None and e.label not in styles:
            raise fail(e.where, f"a label among {', '.join(styles)}", repr(e.label),
                       "Fix the label or declare it with --styles.")
    pats = []
    for e in _progress(dataset.inputs, enabled=progress, desc="patterns", unit="input"):
        pat = load_pattern(str(e.path), reference=None, progress=False)
        check_moving_cycle(pat, e.where, source=None if e.where == str(e.path) else e.path)
        label = e.label if e.label is not None else pat.label
        if label is None or label not in styles:
            raise fail(e.where, f"a label among {', '.join(styles)}", repr(label), "Add a sidecar or a manifest row with the label.")
        params = dict(e.params) if e.params is not None else dict(pat.params)
        pats.append(pat.replace(label=label, params=params))
    return pats


__all__ = ["PATTERN_SUFFIX", "TRACKS_SUFFIX", "LabelledInput", "LabelledSet", "input_stem", "is_input",
           "scan_folder", "read_manifest", "read_labelled", "load_patterns"]
