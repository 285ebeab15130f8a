"""Start-up of the command line: whole processes side by side with a bare ``python -c "import numpy, cv2"``.

Every command is run as its own process, the commands interleaved round by
round (so all of them see the same machine load), ``--repeat`` rounds; the
table gives the median and best wall clock and the median CPU time of each
(user + system of the child, from ``resource.getrusage``; the better guide
when other jobs share the machine), and the ratio to the bare import.

- ``vision-motion classify CLIP --json`` and ``vision-motion analyse CLIP --json``
  on a 3-cycle 640x480 clip rendered by the package (cached in ``--cache``),
  with a warm disk cache (the built-in model and the compiled kernels are
  loaded, not built, the package's bytecode written: one untimed run first);
  target <= 3x the bare import;
- ``vision-motion classify TRACKS --json`` and ``classify PATTERN --json`` on the
  clip's tracks and pattern (made once by ``track`` / ``pattern``): the same
  classification without decoding and tracking (PATTERN: nor gap filling and
  period estimation), to show what each stage's imports cost;
- ``vision-motion --help`` and ``<command> --help``; target <= 0.5 s.

With ``--breakdown`` bare imports of what the classify path needs run too
(``numba`` for the kernels, ``scipy.interpolate`` for gap filling,
``scipy.optimize`` for the period, ``scipy.special`` for the probability, and
all of them): the floor of a whole process that imports them.

With ``--compare TREE`` the clip commands also run with another checkout of
the package first on ``PYTHONPATH`` (e.g. the previous version), in the same
rounds. Every ``vision-motion`` child runs as ``python -P -m vision_motion``
with its checkout (this script's, or TREE) first on ``PYTHONPATH``: without
``-P``, ``-m`` would put the working directory first and run whichever
checkout the script is started in; the table's header names the package
file each one imports and how many of its kernel groups load from the
ahead-of-time build (``python -m vision_motion._aot build``; the others run
on numba's JIT).

    .venv/bin/python scripts/bench_startup.py [--repeat 7] [--compare TREE] [--breakdown] [--cache reports/bench_clips] [--out reports/bench_startup]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HELP_COMMANDS = (["--help"], ["render", "--help"], ["track", "--help"], ["classify", "--help"], ["batch", "--help"])
BARE = [sys.executable, "-c", "import numpy, cv2"]
ROOT = Path(__file__).resolve().parents[1]
BREAKDOWN = ("numba", "scipy.interpolate", "scipy.optimize", "scipy.special", "numba, scipy.interpolate, scipy.optimize, scipy.special")
CLIP_COMMANDS = ("classify CLIP --json", "analyse CLIP --json", "classify TRACKS --json", "classify PATTERN --json")
TARGET_COMMANDS = ("classify CLIP --json", "analyse CLIP --json")
HELP_TARGET_S = 0.5
RATIO_TARGET = 3.0


def clip(cache: Path) -> Path:
    """The 3-cycle 640x480 walk of the benchmarks (rendered once into ``cache``)."""
    path = cache / "walk_3cyc_640x480.mp4"
    if not path.is_file():
        import vision_motion as vm

        cache.mkdir(parents=True, exist_ok=True)
        vm.render_clip(path, "walk", cycles=3.0, size=(640, 480), elevation=10.0, noise=2.0, seed=1)
    return path


def derived(cache: Path, video: str, vm: list[str]) -> tuple[str, str]:
    """The clip's tracks and pattern, made once (into ``cache``) by this checkout's ``track`` and ``pattern`` commands."""
    out = []
    for command, suffix in (("track", ".tracks.npz"), ("pattern", ".pattern.npz")):
        path = cache / (Path(video).stem + suffix)
        if not path.is_file():
            subprocess.run([*vm, command, video, "-o", str(path), "-q"], check=True, capture_output=True, env=_env(str(ROOT)))
        out.append(str(path))
    return out[0], out[1]


def package_file(tree: str) -> str:
    """The ``vision_motion/__init__.py`` a child with ``tree`` first on PYTHONPATH imports (to show which code ran)."""
    argv = [sys.executable, "-P", "-c", "import vision_motion; print(vision_motion.__file__)"]
    return subprocess.run(argv, check=True, capture_output=True, text=True, env=_env(tree)).stdout.strip()


def aot_status(tree: str) -> str:
    """How many kernel groups a child with ``tree`` first on PYTHONPATH loads ahead-of-time built (``python -m vision_motion._aot status``)."""
    code = ("from vision_motion._aot import status; rows = status(); "
            "print(f\"{sum(r['build'] is not None for r in rows)}/{len(rows)} kernel groups ahead-of-time built\")")
    run = subprocess.run([sys.executable, "-P", "-c", code], capture_output=True, text=True, env=_env(tree))
    return run.stdout.strip() if run.returncode == 0 else "no ahead-of-time build (numba's JIT)"


def _child_env() -> dict[str, str]:
    """The environment of every child: this one without ``PYTHONDONTWRITEBYTECODE``.

    A user's Python writes the package's bytecode on the first run and reads
    it afterwards; with that variable set (some sandboxes and CI images set
    it) every child would compile the package's sources again, which is not
    the start-up a user waits for.
    """
    return {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _env(tree: str) -> dict[str, str]:
    return {**_child_env(), "PYTHONPATH": os.pathsep.join([tree, *filter(None, [os.environ.get("PYTHONPATH")])])}


def run_once(argv: list[str] | tuple[list[str], str]) -> tuple[float, float]:
    """(wall s, CPU s) of one child process; ``(argv, tree)``: with ``tree`` first on PYTHONPATH."""
    env = _child_env()
    if isinstance(argv, tuple):
        argv, tree = argv
        env = _env(tree)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--cache", default="reports/bench_clips", help="folder of the rendered clip")
    ap.add_argument("--out", default="reports/bench_startup")
    ap.add_argument("--compare", default=None, metavar="TREE", help="also run the clip commands of another checkout")
    ap.add_argument("--breakdown", action="store_true", help="also time bare imports of the classify path's dependencies")
    args = ap.parse_args()
    video = str(clip(Path(args.cache)))
    vm = [sys.executable, "-P", "-m", "vision_motion"]
    tracks, pattern = derived(Path(args.cache), video, vm)
    own = str(ROOT)
    clip_argv = {"classify CLIP --json": [*vm, "classify", video, "--json", "-q"],
                 "analyse CLIP --json": [*vm, "analyse", video, "--json", "-q"],
                 "classify TRACKS --json": [*vm, "classify", tracks, "--json", "-q"],
                 "classify PATTERN --json": [*vm, "classify", pattern, "--json", "-q"]}
    commands: dict[str, Any] = {"python -c 'import numpy, cv2'": BARE, **{k: (v, own) for k, v in clip_argv.items()}}
    packages = {"": package_file(own)}
    kernels = {"": aot_status(own)}
    if args.compare:
        tag = Path(args.compare).name
        packages[tag] = package_file(args.compare)
        kernels[tag] = aot_status(args.compare)
        commands.update({f"{name} [{tag}]": (clip_argv[name], args.compare) for name in CLIP_COMMANDS})
    if args.breakdown:
        commands.update({f"python -c 'import numpy, cv2, {mods}'": [sys.executable, "-c", f"import numpy, cv2, {mods}"]
                         for mods in BREAKDOWN})
    commands.update({"vision-motion " + " ".join(c): ([*vm, *c], own) for c in HELP_COMMANDS})
    for name, argv in commands.items():  # warm: file cache, the model's disk cache, the compiled kernels
        try:
            run_once(argv)
        except subprocess.CalledProcessError:
            commands[name] = None  # a command this version lacks
    commands = {k: v for k, v in commands.items() if v is not None}
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in commands}
    for _ in range(args.repeat):
        for name, argv in commands.items():
            times[name].append(run_once(argv))
    bare_wall = statistics.median(w for w, _ in times[next(iter(commands))])
    bare_cpu = statistics.median(c for _, c in times[next(iter(commands))])
    load = os.getloadavg()
    print(f"whole processes, {args.repeat} interleaved rounds; load average {load[0]:.2f} on {os.cpu_count()} cores")
    for tag, path in packages.items():
        print(f"  {'[' + tag + '] ' if tag else ''}vision_motion from {path}; {kernels[tag]}")
    print(f"{'command':62s} {'median s':>9s} {'best s':>7s} {'CPU s':>7s} {'x bare':>7s} {'x bare CPU':>10s} {'target':>12s}")
    rows = []
    for name, ts in times.items():
        wall = statistics.median(w for w, _ in ts)
        cpu = statistics.median(c for _, c in ts)
        row = {"command": name, "median_s": wall, "best_s": min(w for w, _ in ts), "cpu_s": cpu,
               "ratio_wall": wall / bare_wall, "ratio_cpu": cpu / bare_cpu}
        if "--help" in name:
            row["target"] = f"<= {HELP_TARGET_S:g} s"
            row["pass"] = wall <= HELP_TARGET_S
        elif name.split(" [")[0] in TARGET_COMMANDS:
            row["target"] = f"<= {RATIO_TARGET:g}x bare"
            row["pass"] = row["ratio_wall"] <= RATIO_TARGET
        rows.append(row)
        verdict = "" if "target" not in row else f"{row['target']} {'PASS' if row['pass'] else 'MISS'}"
        print(f"{name:62s} {wall:9.3f} {row['best_s']:7.3f} {cpu:7.3f} {row['ratio_wall']:7.2f} {row['ratio_cpu']:10.2f} {verdict:>12s}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_startup.json").write_text(json.dumps({"load_average": load, "repeat": args.repeat, "clip": video,
                                                       "tracks": tracks, "pattern": pattern, "packages": packages, "kernels": kernels, "rows": rows},
                                                      indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
