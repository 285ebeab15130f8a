"""What every figure and benchmark script repeats: its command line and its JSON + PNG report."""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def report_parser(doc: str, name: str, quick_help: str, *, seed: int | None = None) -> argparse.ArgumentParser:
    """The parser of a report script: its description, ``--quick``, ``--out`` (default ``reports/<name>``), ``--seed``.

    Parameters
    ----------
    doc : str
        The script's docstring; its first line is the description.
    name : str
        The report's name (the output folder under ``reports/``).
    quick_help : str
        What ``--quick`` does.
    seed : int, optional
        Default of ``--seed`` (an int); None = no ``--seed`` option.
    """
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help=quick_help)
    ap.add_argument("--out", default=f"reports/{name}")
    if seed is not None:
        ap.add_argument("--seed", type=int, default=seed)
    return ap


def write_report_json(out: str | Path, name: str, doc: Any, *, indent: int = 2) -> Path:
    """Write ``doc`` as ``<out>/<name>.json`` (the folder made if needed); return the path."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    path.write_text(json.dumps(doc, indent=indent))
    return path


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (reports are written to files, never shown)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path, *, dpi: int = 120) -> Path:
    """Lay ``fig`` out tightly, write it to ``path`` and close it; return the path."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return Path(path)
