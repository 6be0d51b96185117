"""Reference numbers from allantools (and scipy) for reckon's agreement tests.

Writes golden.json: for each dataset of datasets.py, the taus, deviations and term counts of
allantools' adev, oadev, mdev and tdev at several tau sets; EDF (Greenhall) and 1-sigma
confidence intervals for the overlapping ADEV; lag-1 noise identification; chi-squared
quantiles. Run through ./run.sh golden (which makes the pinned venv).
"""
import json
import sys

import numpy as np
import scipy.stats
import allantools as at
import allantools.ci as atci
from allantools.allantools import input_to_phase

from datasets import NAMES, dataset

STATS = {"adev": at.adev, "oadev": at.oadev, "mdev": at.mdev, "tdev": at.tdev}
TAU_LIST = [0.5, 1.0, 3.0, 7.7, 12.3, 40.0]


def curves(values, rate, data_type, taus):
    out = {}
    for name, fn in STATS.items():
        t, d, _, n = fn(np.array(values), rate=rate, data_type=data_type, taus=taus)
        out[name] = {"tau_s": list(map(float, t)), "dev": list(map(float, d)),
                     "n": list(map(int, n))}
    return out


def main(path):
    golden = {"about": "allantools %s, numpy %s, scipy %s; see bench/allantools/golden.py"
              % (getattr(at, "__version__", "2024.6"), np.__version__, scipy.__version__),
              "datasets": {}}
    for name in NAMES:
        values, rate, data_type = dataset(name)
        entry = {"rate_hz": rate, "data_type": data_type, "count": len(values), "taus": {}}
        sets = ["octave", "decade", TAU_LIST] + (["all"] if name == "small_all" else [])
        for taus in sets:
            key = taus if isinstance(taus, str) else "list"
            entry["taus"][key] = curves(values, rate, data_type, taus)
        # EDF and CI of the octave OADEV, white FM assumed and with noise identification.
        phase = input_to_phase(np.array(values), rate, data_type)
        t, d, _, n = at.oadev(phase, rate=rate, taus="octave")
        ci = {"m": [], "edf_white_fm": [], "lo_white_fm": [], "hi_white_fm": [],
              "alpha_id": [], "edf_id": [], "lo_id": [], "hi_id": []}
        for tau, dev in zip(t, d):
            m = int(round(tau * rate))
            edf = atci.edf_greenhall(alpha=0, d=2, m=m, N=len(phase),
                                     overlapping=True, modified=False)
            lo, hi = atci.confidence_interval(dev, edf)
            ci["m"].append(m)
            ci["edf_white_fm"].append(float(edf))
            ci["lo_white_fm"].append(float(lo))
            ci["hi_white_fm"].append(float(hi))
            if len(phase[::m]) >= 30:
                alpha = int(atci.autocorr_noise_id(phase, m, data_type="phase")[0])
                a = max(-2, min(2, alpha))
                edf = atci.edf_greenhall(alpha=a, d=2, m=m, N=len(phase),
                                         overlapping=True, modified=False)
                lo, hi = atci.confidence_interval(dev, edf)
                ci["alpha_id"].append(alpha)
                ci["edf_id"].append(float(edf))
                ci["lo_id"].append(float(lo))
                ci["hi_id"].append(float(hi))
        entry["oadev_octave_ci"] = ci
        golden["datasets"][name] = entry
    ps = [float(scipy.stats.norm.cdf(-1.0)), float(scipy.stats.norm.cdf(1.0)), 0.025, 0.975]
    ks = [0.7, 1.0, 2.5, 7.0, 30.0, 150.3, 999.0, 2999.0, 3001.0, 12345.6, 1e6]
    golden["chi2_ppf"] = [[p, k, float(scipy.stats.chi2.ppf(p, k))] for p in ps for k in ks]
    with open(path, "w") as f:
        json.dump(golden, f, indent=None, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "golden.json")
