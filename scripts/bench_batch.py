"""Batch throughput: clips per second for 1 and 2 local workers and a 2-worker Dask LocalCluster.

The same N clips (default 40: the committed synthetic_videos/ copied round-robin,
or rendered when that folder is missing) are analysed three times into fresh
CSVs; the table gives clips/s and the speed-up over one worker.

    .venv/bin/python scripts/bench_batch.py [--clips 40] [--out reports/bench_batch]
"""
from __future__ import annotations

import argparse
import json
import shutil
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


def run(label: str, clips: Path, csv: Path, **kw) -> dict:
    t0 = time.perf_counter()
    s = run_batch(clips, csv, **kw)
    dt = time.perf_counter() - t0
    return {"setup": label, "clips": s.succeeded + s.failed, "failed": s.failed, "seconds": dt, "clips_per_s": (s.succeeded + s.failed) / dt}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clips", type=int, default=40)
    ap.add_argument("--out", default="reports/bench_batch")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        clips = tmp / "clips"
        clips.mkdir()
        prepare_clips(clips, args.clips)
        from vision_motion.model import default_model

        default_model()  # build/cache the model once, outside the timings
        rows.append(run("1 local worker", clips, tmp / "w1.csv", workers=1))
        rows.append(run("2 local workers", clips, tmp / "w2.csv", workers=2))
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            print("dask.distributed not installed: skipping the LocalCluster row")
        else:
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, Client(cluster) as client:
                client.run(lambda: __import__("vision_motion.batch").batch._model(None))  # warm the workers' model cache
                rows.append(run("Dask LocalCluster, 2 workers", clips, tmp / "dask.csv", scheduler=client))
    ref = machine_parallelism()
    base = rows[0]["clips_per_s"]
    print(f"{'setup':32s} {'clips':>5s} {'failed':>6s} {'seconds':>8s} {'clips/s':>8s} {'speed-up':>8s}")
    for r in rows:
        r["speedup"] = r["clips_per_s"] / base
        print(f"{r['setup']:32s} {r['clips']:5d} {r['failed']:6d} {r['seconds']:8.2f} {r['clips_per_s']:8.2f} {r['speedup']:8.2f}")
    print(f"reference: two busy loops on 2 processes run {ref:.2f}x faster than one (2.00 = two free cores)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_batch.json").write_text(json.dumps({"rows": rows, "machine_parallelism": ref}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
