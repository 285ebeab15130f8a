"""Batch throughput: clips per second for 1 and 2 local workers and a 2-worker Dask LocalCluster.

The same N clips (default 40: the committed synthetic_videos/ copied round-robin)
are analysed into fresh CSVs, each local setup in a fresh process (so each
pays the imports, the model load and the kernels' load, as ``vision-motion
batch`` does), ``--repeat`` rounds interleaved; the table gives the medians
of the whole process and of ``run_batch`` alone, clips/s, the speed-up over
one worker, and beside them the decode-only limit: the same files only
decoded (OpenCV, every frame) by 1 and 2 processes.

    .venv/bin/python scripts/bench_batch.py [--clips 40] [--repeat 3] [--no-dask] [--out reports/bench_batch]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from vision_motion.batch import run_batch

ROOT = Path(__file__).resolve().parents[1]


def prepare_clips(dest: Path, n: int) -> list[Path]:
    src = sorted((ROOT / "synthetic_videos").glob("*.mp4"))
    if not src:
        raise SystemExit("synthetic_videos/ is empty: run scripts/make_synthetic_videos.py first")
    out = []
    for i in range(n):
        p = dest / f"clip_{i:03d}{src[i % len(src)].suffix}"
        shutil.copyfile(src[i % len(src)], p)
        out.append(p)
    return out


def _spin(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def machine_parallelism(n: int = 10_000_000) -> float:
    """Speed-up of two pure-Python busy loops on 2 processes over one: the parallelism this machine gives now.

    Other jobs on the machine lower it; read the batch speed-ups against it.
    """
    t0 = time.perf_counter()
    _spin(n)
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as ex:
        list(ex.map(_spin, [n, n]))
    return 2 * one / (time.perf_counter() - t0)


_CHILD = ("import json, sys, time; t0 = time.perf_counter(); from vision_motion.batch import run_batch; "
          "s = run_batch(sys.argv[1], sys.argv[2], workers=int(sys.argv[3])); "
          "print(json.dumps({'clips': s.succeeded + s.failed, 'failed': s.failed, 'run_s': s.seconds}))")


def run_process(label: str, clips: Path, csv: Path, workers: int, tree: str | None = None) -> dict:
    """One local batch as its own process (imports and model load included, as on the command line), of the package in ``tree``.

    ``cpu_s``: user + system time of the process and its workers.
    """
    csv.unlink(missing_ok=True)
    env = dict(os.environ)
    if tree:
        env["PYTHONPATH"] = os.pathsep.join([tree, *filter(None, [env.get("PYTHONPATH")])])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _CHILD, str(clips), str(csv), str(workers)], check=True, capture_output=True,
                         text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    return {"setup": label, "procs": workers, "clips": r["clips"], "failed": r["failed"], "seconds": wall, "run_s": r["run_s"],
            "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}


def _decode(path: str) -> int:
    import cv2

    cap = cv2.VideoCapture(path)
    n = 0
    while cap.grab():
        cap.retrieve()
        n += 1
    cap.release()
    return n


def decode_limit(files: list[Path], workers: int) -> dict:
    """Seconds to only decode every frame of ``files`` on ``workers`` processes (started before the clock)."""
    with ProcessPoolExecutor(workers) as ex:
        list(ex.map(_decode, [str(files[0])] * workers))  # start the processes, import cv2
        t0 = time.perf_counter()
        frames = sum(ex.map(_decode, [str(f) for f in files]))
        dt = time.perf_counter() - t0
    return {"setup": f"decode only, {workers} process{'es' if workers > 1 else ''}", "procs": workers, "clips": len(files), "failed": 0,
            "seconds": dt, "run_s": dt, "frames": frames}


def run(label: str, clips: Path, csv: Path, **kw) -> dict:
    t0 = time.perf_counter()
    s = run_batch(clips, csv, **kw)
    dt = time.perf_counter() - t0
    return {"setup": label, "clips": s.succeeded + s.failed, "failed": s.failed, "seconds": dt, "clips_per_s": (s.succeeded + s.failed) / dt}


def _median(rows: list[dict]) -> dict:
    out = dict(rows[0])
    for k in ("seconds", "run_s", "cpu_s") if "cpu_s" in out else ("seconds", "run_s"):
        out[k] = statistics.median(r[k] for r in rows)
    out["rounds"] = len(rows)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clips", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3, help="interleaved rounds of the local setups (medians)")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster row")
    ap.add_argument("--compare", default=None, metavar="TREE",
                    help="also run the local setups with another checkout of the package first on PYTHONPATH (e.g. the previous version)")
    ap.add_argument("--out", default="reports/bench_batch")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        clips = tmp / "clips"
        clips.mkdir()
        files = prepare_clips(clips, args.clips)
        from vision_motion.model import default_model

        default_model()  # build/cache the model once on disk, outside the timings
        run_process("warm", clips, tmp / "warm.csv", 1)  # the kernels' disk cache and the file cache
        rounds: dict[str, list[dict]] = {}
        for _ in range(args.repeat):
            for tree in (None, args.compare) if args.compare else (None,):
                for label, workers in (("1 local worker", 1), ("2 local workers", 2)):
                    label = label if tree is None else f"{label} [{Path(tree).name}]"
                    rounds.setdefault(label, []).append(run_process(label, clips, tmp / f"w{workers}.csv", workers, tree))
            for w in (1, 2):
                d = decode_limit(files, w)
                rounds.setdefault(d["setup"], []).append(d)
        rows = [_median(v) for v in rounds.values()]
        if not args.no_dask:
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                print("dask.distributed not installed: skipping the LocalCluster row")
            else:
                with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, Client(cluster) as client:
                    client.run(lambda: __import__("vision_motion.batch").batch._model(None))  # warm the workers' model cache
                    r = run("Dask LocalCluster, 2 workers (warm)", clips, tmp / "dask.csv", scheduler=client)
                    r["run_s"], r["procs"] = r["seconds"], 2
                    rows.append(r)
    ref = machine_parallelism()
    base = {None: rows[0]["seconds"]}
    for r in rows:
        if r["setup"].startswith("1 local worker"):
            base[r["setup"][len("1 local worker"):]] = r["seconds"]
    print(f"{args.clips} clips; local setups: whole fresh processes, median of {args.repeat} interleaved rounds; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'setup':36s} {'clips':>5s} {'failed':>6s} {'process s':>9s} {'run s':>7s} {'CPU s':>7s} {'clips/s':>8s} {'speed-up':>8s} {'x decode-only':>13s}")
    for r in rows:
        r["clips_per_s"] = r["clips"] / r["seconds"]
        r["speedup"] = base.get(r["setup"][r["setup"].index(" ["):] if " [" in r["setup"] else "", base[None]) / r["seconds"]
        limit = next(x for x in rows if x["setup"].startswith("decode") and x["procs"] == r["procs"])
        r["share_of_decode_limit"] = r["clips_per_s"] / (limit["clips"] / limit["seconds"])
        print(f"{r['setup']:36s} {r['clips']:5d} {r['failed']:6d} {r['seconds']:9.2f} {r['run_s']:7.2f} {r.get('cpu_s', float('nan')):7.2f} {r['clips_per_s']:8.2f} "
              f"{r['speedup']:8.2f} {r['share_of_decode_limit']:13.2f}")
    print("speed-up: over the 1-worker process of the same package; CPU s: the process and its workers; x decode-only: clips/s over the decode-only clips/s on as many processes")
    print(f"reference: two busy loops on 2 processes run {ref:.2f}x faster than one (2.00 = two free cores)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_batch.json").write_text(json.dumps({"rows": rows, "machine_parallelism": ref}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
