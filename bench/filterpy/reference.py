"""Reference data for fusion-core's Kalman filter, computed with filterpy and scipy.

Run through `bash bench/filterpy/run reference`; writes CSVs into the directory given as
the first argument (fusion-core/tests/data). The inputs are synthetic and generated here
from a 64-bit LCG whose uniform draws are exact doubles, so the Rust tests rebuild the very
same inputs bit for bit (fusion-core/tests/kalman_filterpy.rs) and compare the outputs.

Scenarios, 10 000 steps each, every 10th step (and the last) written out:
- filterpy_seed1d.csv: the lab's 1-D model (x = [p, v, a], F with dt, H = [0, 0, 1],
  P0 = 0.01 I, Q = 0.1 I, R = 100) run exactly as the lab ran it in filterpy: bias removed
  with the mean of a 1 s calibration window, |a| < 0.1 m/s^2 clamped to 0, predict, update,
  and the damping |v| < 0.05 m/s -> v <- 0.9 v.
- filterpy_pvb.csv: the [p, v, b] model driven by a measured acceleration (F, B u), with
  jittered dt, Q from Van Loan's integral (scipy.linalg.expm), zero-velocity updates
  (1 measurement) and position+velocity updates (2 measurements), and the NIS.
- filterpy_rts.csv: [p, v, a] with Q_continuous_white_noise, jittered dt, acceleration
  updates every step and position updates every 50 steps, smoothed with filterpy's
  rts_smoother.
- process_noise.csv: filterpy's Q_discrete_white_noise / Q_continuous_white_noise and Van
  Loan integrals for several dt.
"""

import csv
import os
import sys

import numpy as np
import scipy.linalg
from filterpy.common import Q_continuous_white_noise, Q_discrete_white_noise
from filterpy.kalman import KalmanFilter

MASK = (1 << 64) - 1
STEPS = 10_000


class Lcg:
    """Knuth's MMIX LCG; uniform() returns an exact double in [0, 1)."""

    def __init__(self, seed):
        self.s = seed & MASK

    def uniform(self):
        self.s = (self.s * 6364136223846793005 + 1442695040888963407) & MASK
        return (self.s >> 11) * (1.0 / 9007199254740992.0)

    def sym(self):
        """Uniform in [-1, 1), exact."""
        return 2.0 * self.uniform() - 1.0


def van_loan(a, gqg, dt):
    """Discrete process noise of dx = A x dt + G dw with G Qc G^T = gqg, over dt."""
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = gqg
    m[n:, n:] = a.T
    e = scipy.linalg.expm(m * dt)
    phi = e[n:, n:].T
    return phi @ e[:n, n:]


def pvb_q(dt, accel_density, bias_rw):
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.0]])
    return van_loan(a, np.diag([0.0, accel_density**2, bias_rw**2]), dt)


def f_pva(dt):
    return np.array([[1.0, dt, 0.5 * dt**2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


def f_pvb(dt):
    return np.array([[1.0, dt, -0.5 * dt**2], [0.0, 1.0, -dt], [0.0, 0.0, 1.0]])


def g(v):
    return repr(float(v))


def seed1d(path):
    """The lab's 1-D filter, step for step as their script runs it."""
    rng = Lcg(1)
    dt = 10_000_000 / 1e9
    calibration = 100  # 1 s at 100 Hz
    kf = KalmanFilter(dim_x=3, dim_z=1)
    kf.F = f_pva(dt)
    kf.H = np.array([[0.0, 0.0, 1.0]])
    kf.x = np.zeros(3)
    kf.P = np.eye(3) * 1e-2
    kf.Q = np.eye(3) * 0.1
    kf.R = np.array([[100.0]])
    bias_sum = 0.0
    rows = []
    for k in range(STEPS):
        phase = k % 2000
        if 500 <= phase < 600 or 1600 <= phase < 1700:
            signal = 0.5
        elif 600 <= phase < 700 or 1500 <= phase < 1600:
            signal = -0.5
        else:
            signal = 0.0
        raw = 0.05 + signal + 0.02 * rng.sym()
        if k < calibration:
            bias_sum += raw
            continue
        bias = bias_sum / calibration
        z = raw - bias
        z = 0.0 if abs(z) < 0.1 else z
        kf.predict()
        kf.update(z)
        if abs(kf.x[1]) < 0.05:
            kf.x[1] = kf.x[1] * 0.9
        if k % 10 == 0 or k == STEPS - 1:
            rows.append([k, *kf.x, kf.P[0, 0], kf.P[1, 1], kf.P[2, 2]])
    write(path, ["k", "p", "v", "a", "p00", "p11", "p22"], rows)


def pvb(path):
    rng = Lcg(2)
    accel_density, bias_rw = 2.2555e-3, 1.0e-4
    kf = KalmanFilter(dim_x=3, dim_z=1)
    kf.x = np.zeros(3)
    kf.P = np.diag([1e-6, 1e-6, 1e-2])
    rows = []
    for k in range(STEPS):
        dt_ns = 4_000_000 + int(rng.uniform() * 2_000_000)
        dt = dt_ns / 1e9
        phase = k % 1000
        signal = 0.4 if 300 <= phase < 400 else (-0.4 if 400 <= phase < 500 else 0.0)
        u = 0.02 + signal + 0.3 * rng.sym()
        b = np.array([[0.5 * dt**2], [dt], [0.0]])
        kf.predict(u=np.array([u]), B=b, F=f_pvb(dt), Q=pvb_q(dt, accel_density, bias_rw))
        nis = float("nan")
        if k % 250 == 249:
            z = np.array([0.1 * rng.sym(), 0.0])
            h = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
            kf.dim_z = 2  # filterpy checks z against dim_z; this update has two rows
            kf.update(z, R=np.diag([1e-4, 1e-4]), H=h)
            kf.dim_z = 1
            nis = float(kf.y @ kf.SI @ kf.y)
        elif phase < 200:
            kf.update(np.array([0.0]), R=np.array([[1e-4]]), H=np.array([[0.0, 1.0, 0.0]]))
            nis = float(kf.y @ kf.SI @ kf.y)
        if k % 10 == 0 or k == STEPS - 1:
            rows.append([k, *kf.x, kf.P[0, 0], kf.P[1, 1], kf.P[2, 2], nis])
    write(path, ["k", "p", "v", "b", "p00", "p11", "p22", "nis"], rows)


def rts(path):
    rng = Lcg(3)
    kf = KalmanFilter(dim_x=3, dim_z=1)
    kf.x = np.zeros(3)
    kf.P = np.eye(3)
    xs, ps, fs, qs = [], [], [], []
    for k in range(STEPS):
        dt_ns = 8_000_000 + int(rng.uniform() * 4_000_000)
        dt = dt_ns / 1e9
        f = f_pva(dt)
        q = Q_continuous_white_noise(dim=3, dt=dt, spectral_density=0.5)
        kf.predict(F=f, Q=q)
        phase = k % 400
        accel = 0.3 if phase < 50 else (-0.3 if phase < 100 else 0.0)
        kf.update(np.array([accel + 0.2 * rng.sym()]), R=np.array([[0.04]]),
                  H=np.array([[0.0, 0.0, 1.0]]))
        if k % 50 == 49:
            kf.update(np.array([0.05 * rng.sym()]), R=np.array([[1e-4]]),
                      H=np.array([[1.0, 0.0, 0.0]]))
        xs.append(kf.x.copy())
        ps.append(kf.P.copy())
        fs.append(f)
        qs.append(q)
    xs, ps = np.array(xs), np.array(ps)
    sx, sp, _, _ = kf.rts_smoother(xs, ps, np.array(fs), np.array(qs))
    rows = []
    for k in range(STEPS):
        if k % 10 == 0 or k == STEPS - 1:
            rows.append([k, *xs[k], *sx[k], sp[k][0, 0], sp[k][1, 1], sp[k][2, 2]])
    write(path, ["k", "p", "v", "a", "sp", "sv", "sa", "sp00", "sp11", "sp22"], rows)


def process_noise(path):
    rows = []
    n_a, k_b = 2.2555e-3, 1.0e-4
    for dt in [0.001, 0.0044, 0.01, 0.1, 1.0]:
        forms = {
            "discrete_white_noise_2": Q_discrete_white_noise(dim=2, dt=dt, var=0.7),
            "discrete_white_noise_3": Q_discrete_white_noise(dim=3, dt=dt, var=0.7),
            "white_noise_jerk": Q_continuous_white_noise(dim=3, dt=dt, spectral_density=0.7),
            "white_noise_acceleration": van_loan(
                np.array([[0.0, 1.0], [0.0, 0.0]]), np.diag([0.0, n_a**2]), dt),
            "position_velocity_bias": pvb_q(dt, n_a, k_b),
        }
        for name, q in forms.items():
            flat = list(np.asarray(q).ravel()) + [0.0] * (9 - q.size)
            rows.append([name, dt, *flat])
    write(path, ["form", "dt"] + [f"q{i}" for i in range(9)], rows)


def write(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([r[0] if isinstance(r[0], str) else int(r[0])] + [g(v) for v in r[1:]])
    print(f"wrote {path} ({len(rows)} rows)")


if __name__ == "__main__":
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    seed1d(os.path.join(out, "filterpy_seed1d.csv"))
    pvb(os.path.join(out, "filterpy_pvb.csv"))
    rts(os.path.join(out, "filterpy_rts.csv"))
    process_noise(os.path.join(out, "process_noise.csv"))
