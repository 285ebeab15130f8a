"""The package's shape, checked on its source (issue #16): module size, import direction, privacy.

These are the layout rules that keep the pipeline readable; each test names the offending files.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "vision_motion"
MAX_LINES = 800
SIMULATOR = ("walker", "camera", "render")
# the stages that analyse data: they never import the simulator (the built-in recipe is the one place that does)
ANALYSIS = ("containers", "markers", "periodic", "gaps", "symmetry", "preprocess", "normalise", "correspondence",
            "weights", "recognition", "tracking", "pipeline", "estimators", "model._core", "model._cadence",
            "model._persist", "model._result")


def _modules() -> list[Path]:
    return sorted(p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts)


def _dotted(path: Path) -> str:
    rel = path.relative_to(PKG).with_suffix("")
    parts = [p for p in rel.parts if p != "__init__"]
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, tuple[str, ...]]]:
    """(absolute module inside vision_motion or outside, imported names) for every import statement."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    me = _dotted(path).split(".") if _dotted(path) else []
    package = me if path.name == "__init__.py" else me[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((a.name, ()) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                mod = ".".join(["vision_motion", *base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            out.append((mod, tuple(a.name for a in node.names)))
    return out


def test_no_module_over_the_size_limit():
    big = {str(p.relative_to(PKG)): n for p in _modules() if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines: {big}"


def _same_subpackage(importer: Path, module: str, name: str) -> bool:
    """A private module of the importer's own subpackage (``from . import _x``) or a private name of one (``from ._x import _y``)."""
    parent = importer.parent
    if parent == PKG:
        return False
    package = ["vision_motion", *parent.relative_to(PKG).parts]
    target = module.split(".")
    return target[:-1] == package or (target == package and (parent / f"{name}.py").is_file())


def test_no_private_name_imported_across_modules():
    bad = []
    for path in _modules():
        for module, names in _imports(path):
            for name in names:
                if name.startswith("_") and not name.startswith("__") and not _same_subpackage(path, module, name):
                    bad.append(f"{path.relative_to(PKG)}: from {module} import {name}")
    assert not bad, "\n".join(bad)


def _imported_modules(path: Path) -> set[str]:
    mods = set()
    for module, names in _imports(path):
        mods.add(module)
        mods.update(f"{module}.{n}" for n in names)  # from . import walker
    return mods


@pytest.mark.parametrize("heavy, home", [("cv2", "tracking"), ("cvxpy", "weights")])
def test_heavy_libraries_stay_in_their_stage(heavy, home):
    bad = [str(p.relative_to(PKG)) for p in _modules()
           if any(m == heavy or m.startswith(heavy + ".") for m in _imported_modules(p))
           and not _dotted(p).split(".")[0] == home]
    assert not bad, f"{heavy} imported outside vision_motion.{home}: {bad}"


def test_analysis_stages_never_import_the_simulator():
    bad = []
    for path in _modules():
        name = _dotted(path)
        if not any(name == a or name.startswith(a + ".") for a in ANALYSIS):
            continue
        for m in _imported_modules(path):
            parts = m.split(".")
            if parts[0] == "vision_motion" and len(parts) > 1 and parts[1] in SIMULATOR:
                bad.append(f"{name} imports {m}")
    assert not bad, "\n".join(bad)


def test_no_literal_marker_or_step_count_outside_their_module():
    """12 (markers) and 21 (steps per cycle) are named once, in markers.py and containers.py.

    A line whose 12 or 21 means something else (a byte offset, an angle) says so with a ``# literal:`` comment.
    """
    bad = []
    for path in _modules():
        if path.name in ("markers.py", "containers.py"):
            continue
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        for node in ast.walk(ast.parse(text)):
            if (isinstance(node, ast.Constant) and type(node.value) is int and node.value in (12, 21)
                    and "# literal:" not in lines[node.lineno - 1]):
                bad.append(f"{path.relative_to(PKG)}:{node.lineno}: {node.value}")
    assert not bad, "\n".join(bad)
