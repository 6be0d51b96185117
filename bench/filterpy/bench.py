"""Times filterpy's predict+update of the lab's 3-state filter ([p, v, a], dt = 10 ms,
P0 = 0.01 I, Q = 0.1 I, R = 100), the step fusion-core's `seed 1-D predict+update` bench
times. Prints the median over repeats, in microseconds per step, as JSON."""

import json
import statistics
import time

import numpy as np
from filterpy.kalman import KalmanFilter


def make():
    dt = 0.01
    kf = KalmanFilter(dim_x=3, dim_z=1)
    kf.F = np.array([[1.0, dt, 0.5 * dt**2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    kf.H = np.array([[0.0, 0.0, 1.0]])
    kf.x = np.zeros(3)
    kf.P = np.eye(3) * 0.01
    kf.Q = np.eye(3) * 0.1
    kf.R = np.array([[100.0]])
    return kf


def main():
    kf = make()
    zs = [np.array([(k % 7) * 0.1 - 0.3]) for k in range(20_000)]
    runs = []
    for _ in range(7):
        t0 = time.perf_counter()
        for z in zs:
            kf.predict()
            kf.update(z)
        runs.append((time.perf_counter() - t0) / len(zs) * 1e6)
    print(json.dumps({"filterpy_3state_predict_update_us": statistics.median(runs),
                      "runs_us": runs}))


if __name__ == "__main__":
    main()
