"""Benchmark: ``adcs filter``'s whole chain (world + gyro + SVD + MEKF), and its memory.

Run by hand: ``.venv/bin/python tests/benchmarks/bench_filter_chain.py [N_LOOP]``.

The ISS (bundled TLE, nadir pointing, the ADIS16405 gyro): per vector epoch the world's orbit,
Sun, shadow and full IGRF, the sun sensors and magnetometer, the satellite's references, its
eclipse decision and SVD solution; per gyro sample the truth's rate and the gyro; the MEKF
over both (``core.filtering.run``, chunks of ``CHUNK_STEPS`` gyro samples, each chunk's output
folded into the summary and dropped, as the CLI does). Timed:

* one orbit at 10 Hz gyro and 1 Hz vectors;
* one day at 1 Hz (86,400 propagations, ~141,000 vector updates): target 10 s or less;
* the same day through the command line (``adcs filter ... --json``, a process of its own, start
  included), and with ``--csv`` (86,401 rows written);
* a plain loop: the same run with one gyro sample per chunk, so that every step calls the same
  functions on one epoch (what a loop over epochs costs without vectorising the world and the
  chain); timed on the first ``N_LOOP`` gyro samples and extrapolated (its cost per step is
  constant), its results checked equal to the vectorised run's there.

Memory: the peak of Python's allocations (``tracemalloc``, numpy's arrays included) while one
day and while three days at 1 Hz run: bounded by the chunk, it must not grow with the span.

Timings are the best of a few repeats (the machine is shared); CPU times are printed beside the
wall times, with the load average before and after.
"""

import os
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from adcs_cli.cli.tle import load_one
from adcs_cli.core import filtering
from adcs_cli.core.propagate import Propagator

TARGET_DAY_S = 10.0
REPEATS = 2
ADCS = str(Path(sys.executable).with_name("adcs"))


def iss():
    element_set = load_one(None, "ISS")
    return Propagator(element_set.line1, element_set.line2, name=element_set.name)


def run(propagator, duration_s, gyro_hz, *, chunk_steps=filtering.CHUNK_STEPS, keep=False,
        start_s=0.0):  # fmt: skip
    """One run, the chunks folded into a Totals and dropped; returns the summary (and chunks)."""
    config = filtering.Config(gyro_hz=gyro_hz, vector_hz=1.0)
    run_span = filtering.span(propagator.epoch.plus_seconds(start_s), duration_s, config)
    totals, kept = filtering.Totals(), []
    for epochs in filtering.run(propagator, run_span, config, chunk_steps=chunk_steps):
        totals.add(epochs)
        if keep:
            kept.append(epochs)
    return totals.summary(), kept


def timed(fn, repeats=REPEATS):
    best_wall, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        out = fn()
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, time.process_time() - cpu)
    return best_wall, best_cpu, out


def peak_mib(fn):
    tracemalloc.start()
    tracemalloc.reset_peak()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 2**20


def cli_seconds(*extra):
    args = [ADCS, "filter", "--sat", "ISS", "--gyro-hz", "1", "--to", "2008-09-21T12:25:40"]
    best = np.inf
    for _ in range(REPEATS):
        started = time.perf_counter()
        done = subprocess.run([*args, *extra], capture_output=True, text=True, timeout=600)
        best = min(best, time.perf_counter() - started)
        assert done.returncode == 0, done.stderr
    return best


def main():
    n_loop = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    propagator = iss()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    run(propagator, 600.0, 10.0)  # warm up: the IGRF model, the caches

    orbit_s = propagator.period_min * 60.0
    wall, cpu, (orbit, _) = timed(lambda: run(propagator, orbit_s, 10.0))
    print(f"one orbit ({orbit_s:.0f} s) at 10 Hz gyro, 1 Hz vectors: {wall:.2f} s wall, "
          f"{cpu:.2f} s CPU ({orbit.epochs:,} vector epochs, "
          f"{int(orbit_s * 10):,} propagations)")  # fmt: skip
    wall_day, cpu_day, (day, _) = timed(lambda: run(propagator, 86400.0, 1.0))
    verdict = "met" if wall_day <= TARGET_DAY_S else "MISSED"
    print(f"one day at 1 Hz: {wall_day:.2f} s wall, {cpu_day:.2f} s CPU (target "
          f"{TARGET_DAY_S:g} s: {verdict}); {day.nis_updates:,} accepted updates")  # fmt: skip

    # The plain loop on n_loop gyro samples, against the vectorised run there; from the end of
    # the first eclipse (the ISS epoch is in the shadow), so that the filter runs.
    sunlit = {"start_s": 1400.0, "keep": True}
    wall_loop, _, (_, loop_chunks) = timed(
        lambda: run(propagator, float(n_loop), 1.0, chunk_steps=1, **sunlit), repeats=1
    )
    wall_vec, _, (_, vec_chunks) = timed(lambda: run(propagator, float(n_loop), 1.0, **sunlit))
    loop, vec = filtering.concatenate(loop_chunks), filtering.concatenate(vec_chunks)
    agree = float(np.nanmax(np.abs(loop.error_deg - vec.error_deg)))
    per_day = wall_loop / n_loop * 86400.0
    print(f"plain loop (one gyro sample per chunk), {n_loop:,} samples: {wall_loop:.2f} s "
          f"against {wall_vec:.3f} s vectorised ({wall_loop / wall_vec:.0f}x); a day would take "
          f"~{per_day:.0f} s ({per_day / wall_day:.0f}x ours); the two agree to {agree:.1e} deg "
          "(the frames are interpolated for long batches only)")  # fmt: skip

    print(f"adcs filter --sat ISS --gyro-hz 1 for a day --json: {cli_seconds('--json'):.2f} s "
          "(the whole process)")  # fmt: skip
    csv_path = Path("/tmp/bench_filter_chain.csv")
    print(f"... and with --csv (86,401 rows): {cli_seconds('--json', '--csv', csv_path):.2f} s")
    csv_path.unlink(missing_ok=True)

    one = peak_mib(lambda: run(propagator, 86400.0, 1.0))
    three = peak_mib(lambda: run(propagator, 3 * 86400.0, 1.0))
    print(
        f"peak memory (tracemalloc): one day {one:.1f} MiB, three days {three:.1f} MiB "
        f"(ratio {three / one:.2f}: bounded by the chunk of {filtering.CHUNK_STEPS:,} samples)"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
