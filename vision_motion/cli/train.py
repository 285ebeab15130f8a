"""``vision-motion train``: build a morphable model from labelled clips, tracks or patterns."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

HELP = "train a morphable model from labelled clips/tracks/patterns (a folder with .json sidecars, or a CSV manifest)"
DESCRIPTION = (
    "Inputs: a folder (searched recursively) of videos, .tracks.npz or .pattern.npz files, each labelled by a JSON "
    "sidecar NAME.json ('label' or 'style', optional direction_deg, azimuth_deg, elevation_deg, march_degree, "
    "prototype) -- the sidecars 'vision-motion render' writes; or a CSV manifest with columns path,label and "
    "optional parameter columns and a 'prototype' column (1/0). Manifest paths are relative to the manifest's folder "
    "and may not leave it unless --allow-absolute. Every input is a prototype unless marked otherwise; all inputs "
    "train the parameter networks."
)

PATTERN_SUFFIX = ".pattern.npz"
TRACKS_SUFFIX = ".tracks.npz"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("inputs", metavar="CLIPS_DIR_OR_MANIFEST", help="folder of labelled inputs, or a CSV manifest")
    p.add_argument("-o", "--output", required=True, metavar="MODEL_DIR", help="model folder to write (model.json + model.npz)")
    p.add_argument("--styles", default="walk,run,limp,march",
                   help="comma-separated allowed labels (default walk,run,limp,march); other labels are an error")
    p.add_argument("--allow-absolute", action="store_true", help="let manifest paths be absolute or leave the manifest's folder")
    p.add_argument("--sigma", type=float, default=None, help="width of the discrimination functions (default: the model's)")
    p.add_argument("--json", action="store_true", help="print a summary of the trained model as JSON")


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (PATTERN_SUFFIX, TRACKS_SUFFIX):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return path.stem


def _is_input(path: Path) -> bool:
    from .._io import VIDEO_EXTENSIONS

    return path.is_file() and (path.suffix.lower() in VIDEO_EXTENSIONS or path.name.endswith((PATTERN_SUFFIX, TRACKS_SUFFIX)))


def _truthy(value: Any, where: str) -> bool:
    from .._validation import fail

    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("1", "true", "yes", "y", ""):
        return True
    if text in ("0", "false", "no", "n"):
        return False
    raise fail(where, "1/0 or true/false", repr(value))


def _params(doc: dict[str, Any], where: str) -> dict[str, float]:
    from .._validation import check_number
    from ..model import ESTIMATED_PARAMS

    out = {}
    for key in ESTIMATED_PARAMS:
        v = doc.get(key)
        if v is not None and str(v).strip() != "":
            out[key] = check_number(float(v) if isinstance(v, str) else v, f"{where}: {key}")
    return out


def scan_folder(folder: Path) -> list[dict[str, Any]]:
    """Entries {path, label, params, prototype} from the inputs of a folder and their sidecars."""
    from .._io import load_json
    from .._validation import fail

    entries = []
    for path in sorted(p for p in folder.rglob("*") if _is_input(p)):
        sidecar = path.with_name(_stem(path) + ".json")
        if not sidecar.is_file():
            if path.name.endswith(PATTERN_SUFFIX):
                entries.append({"path": path, "label": None, "params": None, "prototype": True, "where": str(path)})
                continue
            raise fail(str(path), f"a label sidecar {sidecar.name}", "none", "Add NAME.json with a 'label', or use a CSV manifest.")
        doc = load_json(sidecar, str(sidecar))
        if not isinstance(doc, dict):
            raise fail(str(sidecar), "a JSON object with a 'label'", type(doc).__name__)
        label = doc.get("label", doc.get("style"))
        entries.append({"path": path, "label": label, "params": _params(doc, str(sidecar)),
                        "prototype": _truthy(doc.get("prototype", True), f"{sidecar}: prototype"), "where": str(sidecar)})
    if not entries:
        raise fail("CLIPS_DIR_OR_MANIFEST", "a folder with videos, .tracks.npz or .pattern.npz files", f"{folder} (none found)")
    return entries


def read_manifest(manifest: Path, allow_absolute: bool) -> list[dict[str, Any]]:
    """Entries from a CSV manifest (path,label[,params...][,prototype])."""
    import csv

    from .._validation import fail

    base = manifest.parent.resolve()
    try:
        with open(manifest, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise fail(str(manifest), "a CSV manifest (UTF-8, header path,label,...)", f"unreadable ({exc})") from exc
    if not rows or "path" not in rows[0] or "label" not in rows[0]:
        raise fail(str(manifest), "a CSV with a header row containing 'path' and 'label'", "no such columns" if rows else "no rows",
                   "First line e.g.: path,label,direction_deg")
    entries = []
    for i, row in enumerate(rows, start=2):
        where = f"{manifest}:{i}"
        raw = (row.get("path") or "").strip()
        if not raw:
            raise fail(where, "a path", "an empty path column")
        p = Path(raw)
        full = (p if p.is_absolute() else base / p).resolve()
        if not allow_absolute and (p.is_absolute() or not full.is_relative_to(base)):
            raise fail(where, f"a path inside the manifest's folder {base}", repr(raw),
                       "Move the file below that folder or pass --allow-absolute.")
        if not full.is_file():
            raise fail(where, "an existing input file", str(full), "Check the path (relative to the manifest's folder).")
        entries.append({"path": full, "label": (row.get("label") or "").strip() or None, "params": _params(row, where),
                        "prototype": _truthy(row.get("prototype", "1") if row.get("prototype") is not None else "1", f"{where}: prototype"),
                        "where": where})
    return entries


def load_entries(entries: list[dict[str, Any]], styles: list[str], progress: bool) -> tuple[list[Any], list[bool]]:
    """Patterns (labels and params attached) for the entries; unknown labels are an error (checked first)."""
    from .._log import progress as _progress
    from .._validation import fail
    from .classify import load_input_pattern

    pats = []
    for e in entries:
        if e["label"] is not None and e["label"] not in styles:
            raise fail(e["where"], f"a label among {', '.join(styles)}", repr(e["label"]),
                       "Fix the label or declare it with --styles.")
    for e in _progress(entries, enabled=progress, desc="patterns", unit="input"):
        pat = load_input_pattern(str(e["path"]), None, False)
        label = e["label"] if e["label"] is not None else pat.label
        if label is None or label not in styles:
            raise fail(e["where"], f"a label among {', '.join(styles)}", repr(label), "Add a sidecar or a manifest row with the label.")
        params = e["params"] if e["params"] is not None else dict(pat.params)
        pats.append(pat.replace(label=label, params=params))
    return pats, [bool(e["prototype"]) for e in entries]


def run(args: argparse.Namespace) -> int:
    import json

    from .._io import to_jsonable
    from .._validation import check_output_path, fail
    from ..model import MorphableModel
    from . import progress_enabled

    src = Path(args.inputs)
    styles = [s.strip() for s in args.styles.split(",") if s.strip()]
    if "unknown" in styles or len(styles) < 2:
        raise fail("--styles", "at least two style names other than 'unknown'", repr(args.styles))
    check_output_path(args.output, "--output")
    if src.is_dir():
        entries = scan_folder(src)
    elif src.is_file() and src.suffix.lower() == ".csv":
        entries = read_manifest(src, args.allow_absolute)
    elif src.exists():
        raise fail("CLIPS_DIR_OR_MANIFEST", "a folder or a .csv manifest", str(src))
    else:
        raise fail("CLIPS_DIR_OR_MANIFEST", "an existing folder or .csv manifest", str(src), "Check the path and spelling.")
    pats, proto = load_entries(entries, styles, progress_enabled(args))
    kwargs = {} if args.sigma is None else {"sigma": args.sigma}
    model = MorphableModel(**kwargs).fit(pats, prototypes=proto)
    out = model.save(args.output)
    summary = {"model": str(out), "n_inputs": len(pats), "n_prototypes": len(model.names_), "classes": model.classes_,
               "networks": {k: sorted(v) for k, v in model.networks_.items()}, "prototypes": model.names_}
    if args.json:
        print(json.dumps(to_jsonable(summary), indent=2))
    elif not args.quiet:
        nets = "; ".join(f"{k}: {', '.join(v)}" for k, v in summary["networks"].items()) or "none"
        print(f"trained {out}: {summary['n_prototypes']} prototypes of {', '.join(model.classes_)} from {len(pats)} inputs; "
              f"networks: {nets}")
    return 0
