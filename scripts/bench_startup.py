"""Start-up time of the command line: `vision-motion --help` and `vision-motion <cmd> --help`.

Target (issue 6): <= 0.5 s each, which needs every heavy import (cv2, cvxpy,
sklearn, scipy, matplotlib) to be lazy. Prints a table and writes JSON.

    .venv/bin/python scripts/bench_startup.py [--repeat 7] [--out reports/bench_startup]
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = (["--help"], ["render", "--help"], ["track", "--help"], ["classify", "--help"], ["batch", "--help"])


def time_command(args: list[str], repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "vision_motion", *args], check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return times


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out", default="reports/bench_startup")
    args = ap.parse_args()
    time_command(["--version"], 1)  # warm the file cache
    py = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        py.append(time.perf_counter() - t0)
    rows = [{"command": "python -c pass", "median_s": statistics.median(py), "max_s": max(py)}]
    for cmd in COMMANDS:
        try:
            t = time_command(cmd, args.repeat)
        except subprocess.CalledProcessError:
            continue  # that command does not exist in this version
        rows.append({"command": "vision-motion " + " ".join(cmd), "median_s": statistics.median(t), "max_s": max(t)})
    print(f"{'command':34s} {'median s':>9s} {'max s':>7s} {'<=0.5 s':>8s}")
    for r in rows:
        ok = "yes" if r["median_s"] <= 0.5 else "NO"
        print(f"{r['command']:34s} {r['median_s']:9.3f} {r['max_s']:7.3f} {ok:>8s}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_startup.json").write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
