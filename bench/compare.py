"""The Python side of bench/compare.sh: the inputs, and the tools the lab relies on.

    python compare.py gen DIR            # write the shared inputs into DIR
    python compare.py time TASK DIR [R]  # time a tool, best of R runs; prints result lines
    python compare.py count TASK DIR N   # run N steps of TASK (for callgrind differences)
    python compare.py report RESULTS LOAD CORES   # the tables, from the collected results

Tasks: kf3, kf9 (filterpy KalmanFilter predict + update, the lab's [p, v, a] model),
ahrs (imufusion Ahrs: update_no_magnetometer and update). Allan deviation against
allantools is timed by bench/allantools/run.sh speed, which compare.sh calls and whose
figures the report includes. Every input is generated here from a seeded numpy
generator and written as little-endian f64 (or CSV for the AHRS), and reckon's harness
(fusion-core/benches/compare.rs) reads the very same files.
"""

import sys
import time
from pathlib import Path

import numpy as np

KF_STEPS = 10_000
KF_DT_S = 0.01
AHRS_N = 20_000
G = 9.80665


def gen(out: Path):
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20240612)

    # Kalman: a measured acceleration (m/s^2): slow pushes plus the accelerometer's noise.
    t = np.arange(KF_STEPS) * KF_DT_S
    a = 0.3 * np.sin(2 * np.pi * t / 4.0)
    (a + rng.normal(0.0, 0.02, KF_STEPS)).astype("<f8").tofile(out / "kf_z.f64")
    a3 = np.stack([a, 0.5 * a, 0.1 * a], axis=1) + rng.normal(0.0, 0.02, (KF_STEPS, 3))
    a3.astype("<f8").tofile(out / "kf9_z.f64")

    # AHRS, 100 Hz: a slow tumble with hand-held accelerations and sensor noise. Columns
    # gx gy gz [rad/s], ax ay az [m/s^2], mx my mz [uT], dt [s].
    dt = 0.01
    field = np.array([0.0, 21.0, -40.0])
    q = np.array([1.0, 0.0, 0.0, 0.0])
    rows = []
    for i in range(AHRS_N):
        tt = i * dt
        w = np.array([0.4 * np.sin(0.7 * tt), 0.3 * np.cos(0.5 * tt), 0.2])
        q = quat_mul(q, quat_exp(w * dt))
        q /= np.linalg.norm(q)
        lin = np.array([0.5 * np.sin(1.3 * tt), 0.0, 0.3 * np.cos(0.9 * tt)])
        acc = rotate(quat_conj(q), np.array([0.0, 0.0, G]) + lin)
        mag = rotate(quat_conj(q), field)
        rows.append(
            np.concatenate(
                [
                    w + rng.normal(0.0, 0.004, 3),
                    acc + rng.normal(0.0, 0.04, 3),
                    mag + rng.normal(0.0, 0.5, 3),
                    [dt],
                ]
            )
        )
    np.savetxt(out / "ahrs.csv", np.array(rows), delimiter=",", fmt="%.9e")


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quat_exp(v):
    angle = np.linalg.norm(v)
    if angle == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = v / angle
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def quat_conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def rotate(q, v):
    return quat_mul(quat_mul(q, np.concatenate([[0.0], v])), quat_conj(q))[1:]


def lab_filter(axes):
    """The lab's filterpy filter: x = [p, v, a] per axis, H picks the accelerations."""
    from filterpy.kalman import KalmanFilter

    n = 3 * axes
    kf = KalmanFilter(dim_x=n, dim_z=axes)
    f = np.eye(n)
    h = np.zeros((axes, n))
    for k in range(axes):
        i = 3 * k
        f[i, i + 1] = KF_DT_S
        f[i, i + 2] = KF_DT_S**2 / 2
        f[i + 1, i + 2] = KF_DT_S
        h[k, i + 2] = 1.0
    kf.F = f
    kf.H = h
    kf.P = np.eye(n) * 0.01
    kf.Q = np.eye(n) * 0.1
    kf.R = np.eye(axes) * 100.0
    kf.x = np.zeros((n, 1))
    return kf


def kalman_inputs(task, d):
    if task == "kf3":
        return np.fromfile(d / "kf_z.f64", dtype="<f8").reshape(-1, 1, 1), 1
    return np.fromfile(d / "kf9_z.f64", dtype="<f8").reshape(-1, 3, 1), 3


def run_kalman(task, d, steps=None):
    z, axes = kalman_inputs(task, d)
    kf = lab_filter(axes)
    for zk in z[:steps]:
        kf.predict()
        kf.update(zk)
    return kf


def ahrs_inputs(d):
    v = np.loadtxt(d / "ahrs.csv", delimiter=",")
    gyro_dps = np.degrees(v[:, 0:3])
    accel_g = v[:, 3:6] / G
    mag = v[:, 6:9]
    return gyro_dps, accel_g, mag, float(v[0, 9])


def new_ahrs(dt):
    import imufusion

    # reckon's AhrsSettings::default(), as bench/fusion-c/harness.c sets them (imufusion
    # 1.3: the sample rate is a setting, updates take no dt).
    settings = imufusion.AhrsSettings()
    settings.convention = imufusion.CONVENTION_ENU
    settings.gain = 0.5
    settings.gyroscope_range = 0.0
    settings.acceleration_rejection = 10.0
    settings.magnetic_rejection = 10.0
    settings.rejection_timeout = 5.0
    settings.sample_rate = 1.0 / dt
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(settings)
    return ahrs


def run_ahrs(mode, inputs, steps=None):
    gyro, accel, mag, dt = inputs
    ahrs = new_ahrs(dt)
    n = len(gyro) if steps is None else steps
    if mode == "ahrs6":
        for i in range(n):
            ahrs.update_no_magnetometer(gyro[i], accel[i])
    else:
        for i in range(n):
            ahrs.update(gyro[i], accel[i], mag[i])
    return ahrs


def best(repeats, f):
    """The fastest of `repeats` runs of `f`, in CPU seconds of this thread (on a loaded
    machine wall-clock time also counts the time spent waiting for a core)."""
    times = []
    for _ in range(repeats):
        t = time.thread_time()
        f()
        times.append(time.thread_time() - t)
    return min(times)


def result(name, value, unit):
    print(f"result python.{name} {value:.6e} {unit}", flush=True)


def time_task(task, d, repeats):
    if task in ("kf3", "kf9"):
        n = len(kalman_inputs(task, d)[0])
        s = best(repeats, lambda: run_kalman(task, d))
        result(task, s / n * 1e9, "ns")
    elif task == "ahrs":
        inputs = ahrs_inputs(d)
        n = len(inputs[0])
        for mode in ("ahrs6", "ahrs9"):
            s = best(repeats, lambda: run_ahrs(mode, inputs))
            result(mode, s / n * 1e9, "ns")
    else:
        raise SystemExit(f"unknown task {task}")


def count_task(task, d, steps):
    """Runs `steps` steps after the same set-up; callgrind's difference between two step
    counts is the cost of the steps alone."""
    if task in ("kf3", "kf9"):
        run_kalman(task, d, steps)
    elif task in ("ahrs6", "ahrs9"):
        run_ahrs(task, ahrs_inputs(d), steps)
    else:
        raise SystemExit(f"unknown count task {task}")


def fmt_time(v, unit):
    if unit == "s":
        return f"{v:.3f} s" if v >= 0.1 else f"{v * 1e3:.2f} ms"
    return f"{v / 1e3:.2f} µs" if v >= 1e3 else f"{v:.0f} ns"


def report(path, load, cores):
    """Prints the comparison tables from the result lines of a run."""
    r = {}
    for line in Path(path).read_text().splitlines():
        _, name, value, unit = line.split()
        r[name] = (float(value), unit)

    def get(name):
        return r.get(name, (None, None))

    print(f"Same machine ({cores} cores, load average {load}), same inputs; times are the best")
    print("of several runs in CPU time of the running thread.\n")
    print(f"{'operation':<44} {'Python tool':<32} {'reckon':<24} {'ratio':>6}")
    rows = [
        ("3-state KF predict+update (lab's 1-D)", "python.kf3", "filterpy", "reckon.kf3_f64", "f64"),
        ("", "python.kf3", "filterpy", "reckon.kf3_f32", "f32"),
        ("  1-D seed preset, whole step per sample", "python.kf3", "filterpy", "reckon.seed1d", "f32"),
        ("9-state KF predict+update (lab's 3-D)", "python.kf9", "filterpy", "reckon.kf9_f64", "f64"),
        ("", "python.kf9", "filterpy", "reckon.kf9_f32", "f32"),
        ("  3-D seed preset, whole step per sample", "python.kf9", "filterpy", "reckon.seed3d", "f32"),
        ("AHRS update, 6-axis", "python.ahrs6", "imufusion (from Python)", "reckon.ahrs6", "f32"),
        ("AHRS update, 9-axis", "python.ahrs9", "imufusion (from Python)", "reckon.ahrs9", "f32"),
        ("OADEV octave taus, 1.8 M samples ¹", "python.allan_octave", "allantools", "reckon.allan_octave", "1 thread"),
        ("OADEV all taus, 2e5 samples ¹", "python.allan_all", "allantools", "reckon.allan_all", "1 thread"),
        ("default estimator per sample (AHRS+ZUPT+KF)", None, "", "reckon.estimator", "f32"),
        ("ZUPT detector per sample", None, "", "reckon.zupt", "f32"),
    ]
    for label, pk, tool, rk, note in rows:
        pv, pu = get(pk) if pk else (None, None)
        rv, ru = get(rk)
        if not rv:
            continue
        ptext = f"{tool} {fmt_time(pv, pu)}" if pv is not None else ""
        ratio = f"{pv / rv:.0f}x" if pv is not None and pv / rv >= 10 else (
            f"{pv / rv:.1f}x" if pv is not None else "")
        print(f"{label:<44} {ptext:<32} {fmt_time(rv, ru) + ' (' + note + ')':<24} {ratio:>6}")

    if get("python.allan_octave")[0] is not None:
        print("¹ bash bench/allantools/run.sh speed (the Allan owner's comparison, curves checked equal; "
              "best of 5 / one run)")
    print(f"\n{'instructions per update (callgrind)':<44} {'reckon':>10} {'other':>12}  (other)")
    crows = [
        ("3-state KF predict+update, f64", "kf3_f64", "count.python.kf3", "filterpy on CPython"),
        ("3-state KF predict+update, f32", "kf3_f32", None, ""),
        ("1-D seed preset step", "seed1d", None, ""),
        ("9-state KF predict+update, f64", "kf9_f64", "count.python.kf9", "filterpy on CPython"),
        ("9-state KF predict+update, f32", "kf9_f32", None, ""),
        ("3-D seed preset step", "seed3d", None, ""),
        ("AHRS 6-axis", "ahrs6", "count.fusion_c.ahrs6", "x-io Fusion C, gcc -O2"),
        ("", None, "count.python.ahrs6", "imufusion from CPython"),
        ("AHRS 9-axis", "ahrs9", "count.fusion_c.ahrs9", "x-io Fusion C, gcc -O2"),
        ("", None, "count.python.ahrs9", "imufusion from CPython"),
        ("ZUPT detector", "zupt", None, ""),
        ("default estimator (AHRS+ZUPT+3 KF)", "estimator", None, ""),
    ]
    for label, rk, ok, other in crows:
        rv = get(f"count.reckon.{rk}")[0] if rk else None
        ov = get(ok)[0] if ok else None
        if rv is None and ov is None:
            continue
        rtext = f"{rv:.0f}" if rv is not None else ""
        otext = f"{ov:.0f}" if ov is not None else ""
        print(f"{label:<44} {rtext:>10} {otext:>12}  {other}")
    fr6, fr9 = get("count.fusion_c_run.reckon_ahrs6")[0], get("count.fusion_c_run.reckon_ahrs9")[0]
    if fr6 is not None:
        print(f"(bench/fusion-c/run.sh on its own inputs: reckon {fr6:.0f} / {fr9:.0f}, "
              f"Fusion {get('count.fusion_c.ahrs6')[0]:.0f} / {get('count.fusion_c.ahrs9')[0]:.0f})")

    print("\ntargets (issue 9):")

    def target(text, ok):
        state = "n/a (not measured)" if ok is None else ("met" if ok else "MISSED")
        print(f"  {text:<62} {state}")

    def ratio(a, b):
        va, vb = get(a)[0], get(b)[0]
        return None if va is None or vb is None else va / vb

    c6, f6 = get("count.reckon.ahrs6")[0], get("count.fusion_c.ahrs6")[0]
    c9, f9 = get("count.reckon.ahrs9")[0], get("count.fusion_c.ahrs9")[0]
    ok = None if None in (c6, f6, c9, f9) else (c6 <= f6 and c9 <= f9)
    target("AHRS <= Fusion's instructions per update (6- and 9-axis)", ok)
    k = ratio("python.kf3", "reckon.kf3_f64")
    target(f"3-state KF step >= 200x faster than filterpy (f64: {k or 0:.0f}x)", None if k is None else k >= 200)
    e = get("reckon.estimator")[0]
    target(f"default estimator < 1 µs per sample ({fmt_time(e, 'ns') if e else '?'})", None if e is None else e < 1000)
    a = ratio("python.allan_octave", "reckon.allan_octave")
    target(f"Allan octave >= 5x faster than allantools ({a or 0:.1f}x)", None if a is None else a >= 5)
    a = ratio("python.allan_all", "reckon.allan_all")
    target(f"Allan all >= 5x faster than allantools ({a or 0:.1f}x)", None if a is None else a >= 5)


def main(argv):
    if len(argv) < 2:
        raise SystemExit(__doc__)
    if argv[0] == "gen":
        gen(Path(argv[1]))
    elif argv[0] == "time":
        time_task(argv[1], Path(argv[2]), int(argv[3]) if len(argv) > 3 else 5)
    elif argv[0] == "count":
        count_task(argv[1], Path(argv[2]), int(argv[3]))
    elif argv[0] == "report":
        report(argv[1], argv[2], argv[3])
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
