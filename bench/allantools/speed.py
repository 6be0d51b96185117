"""Side-by-side speed of allantools and reckon on the same data, in one run.

1. octave-tau OADEV of 1.8 M samples (30 min at 1 kHz), one axis (issue 7: >= 5x faster);
2. every tau ('all') on 2e5 samples (>= 5x faster).

The data (white rate noise around an offset, from numpy's PCG64 with a fixed seed) is
written as little-endian f64 for the reckon harness (`firmware/benches/allan.rs`), which
reads the same file and prints its best times, the curve and its memory; the curves and term
counts are compared too. Times are the best of several runs, in CPU time of the process (fair
on a loaded machine, where wall-clock time also counts the waits for a core) and wall-clock.
Usage (through run.sh): speed.py BENCH_EXECUTABLE OUT_DIR
"""
import json
import subprocess
import sys
import time

import numpy as np
import allantools as at

TARGET = 5.0


def best_of(runs, f):
    wall, cpu, out = float("inf"), float("inf"), None
    for _ in range(runs):
        t, c = time.perf_counter(), time.process_time()
        out = f()
        cpu = min(cpu, time.process_time() - c)
        wall = min(wall, time.perf_counter() - t)
    return wall, cpu, out


def reckon(bench, mode, path, rate):
    r = subprocess.run([bench, mode, path, str(rate)], check=True, capture_output=True, text=True)
    return json.loads(r.stdout)


def max_rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.abs(b)))


def verdict(ratio):
    return "meets" if ratio >= TARGET else "MISSES"


def main(bench, out):
    rng = np.random.default_rng(20241014)
    rate = 1000.0
    results = []

    y = 0.01 + 1e-3 * rng.standard_normal(1_800_000)
    path = f"{out}/octave_1.8M.f64"
    y.astype("<f8").tofile(path)
    wall, cpu, (t, d, _, n) = best_of(
        5, lambda: at.oadev(y, rate=rate, data_type="freq", taus="octave"))
    r = reckon(bench, "octave", path, rate)
    assert list(map(int, n)) == r["n_terms"], "term counts differ"
    assert np.array_equal(t, r["tau_s"]), "taus differ"
    ratio = cpu / r["oadev_cpu_s"]
    print(f"octave OADEV, 1.8e6 samples, {len(t)} taus (best of 5; CPU time, wall-clock):")
    print(f"  allantools {cpu*1e3:8.1f} ms  {wall*1e3:8.1f} ms")
    print(f"  reckon     {r['oadev_cpu_s']*1e3:8.1f} ms  {r['oadev_s']*1e3:8.1f} ms"
          f"  one thread: {ratio:.1f}x faster in CPU time, {wall / r['oadev_s']:.1f}x wall-clock")
    print(f"  reckon with noise type, EDF and interval per tau: "
          f"{r['full_curve_cpu_s']*1e3:.1f} ms CPU, {r['full_curve_s']*1e3:.1f} ms wall-clock"
          f" ({wall / r['full_curve_s']:.1f}x allantools' bare OADEV, wall-clock)")
    print(f"  curves agree to {max_rel(r['adev'], d):.1e} relative; term counts and taus equal")
    print(f"  memory: data {r['data_bytes']/2**20:.1f} MiB; computing added "
          f"{r['extra_rss_bytes']/2**20:.2f} MiB to the peak resident set")
    results.append(("octave OADEV 1.8e6", ratio))

    z = 0.01 + 1e-3 * rng.standard_normal(200_000)
    path = f"{out}/all_2e5.f64"
    z.astype("<f8").tofile(path)
    wall, cpu, (t, d, _, n) = best_of(
        1, lambda: at.oadev(z, rate=rate, data_type="freq", taus="all"))
    r = reckon(bench, "all", path, rate)
    assert list(map(int, n)) == r["n_terms"], "term counts differ"
    ratio = cpu / r["all_taus_one_thread_cpu_s"]
    print(f"all-tau OADEV, 2e5 samples, {len(t)} taus (one run each):")
    print(f"  allantools {cpu:8.2f} s CPU  {wall:8.2f} s wall-clock")
    print(f"  reckon     {r['all_taus_one_thread_cpu_s']:8.2f} s CPU  "
          f"{r['all_taus_one_thread_s']:8.2f} s wall-clock  one thread: {ratio:.1f}x faster in CPU time")
    print(f"  reckon     {r['all_taus_s']:8.2f} s wall-clock on {r['threads']} threads "
          f"({wall / r['all_taus_s']:.1f}x wall-clock)")
    print(f"  curves agree to {max_rel(r['adev'], d):.1e} relative; term counts equal")
    print(f"  memory: data {r['data_bytes']/2**20:.1f} MiB; computing added "
          f"{r['extra_rss_bytes']/2**20:.2f} MiB to the peak resident set")
    results.append(("all-tau OADEV 2e5", ratio))

    print("targets (issue 7, >= 5x, one thread, CPU time):")
    for name, ratio in results:
        print(f"  {name}: {ratio:.1f}x  {verdict(ratio)}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
