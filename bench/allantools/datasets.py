"""Deterministic test series, generated bit-identically here and in the Rust tests.

The generator is a 64-bit LCG (Knuth's MMIX constants); `uniform()` is its top 53 bits in
[0, 1), `gauss()` the sum of four uniforms minus 2 (variance 1/3), summed in this order so
IEEE arithmetic gives the same doubles in Python and Rust. Keep this file and
`fusion-core/tests/allan_allantools.rs` (`Lcg`, `dataset`) in step.
"""

MASK = (1 << 64) - 1


class Lcg:
    def __init__(self, seed):
        self.s = seed & MASK

    def uniform(self):
        self.s = (self.s * 6364136223846793005 + 1442695040888963407) & MASK
        return (self.s >> 11) / float(1 << 53)

    def gauss(self):
        total = 0.0
        for _ in range(4):
            total += self.uniform()
        return total - 2.0


def dataset(name):
    """(values, rate_hz, data_type) of a named series."""
    if name == "white_fm":
        g = Lcg(1)
        return [0.05 + 1e-3 * g.gauss() for _ in range(20000)], 100.0, "freq"
    if name == "random_walk_fm":
        g = Lcg(2)
        walk, out = 0.0, []
        for _ in range(20000):
            walk += 1e-5 * g.gauss()
            out.append(walk + 1e-4 * g.gauss())
        return out, 50.0, "freq"
    if name == "imu_like":
        # Gravity on z: white noise, a slow first-order Gauss-Markov bias and a random walk.
        g = Lcg(3)
        markov, walk, out = 0.0, 0.0, []
        for _ in range(50000):
            markov = 0.999 * markov + 2e-5 * g.gauss()
            walk += 2e-6 * g.gauss()
            out.append(9.80665 + 2e-3 * g.gauss() + markov + walk)
        return out, 200.0, "freq"
    if name == "white_pm_phase":
        g = Lcg(4)
        return [1e-9 * g.gauss() for _ in range(10000)], 1.0, "phase"
    if name == "small_all":
        g = Lcg(5)
        walk, out = 0.0, []
        for _ in range(700):
            walk += 0.01 * g.gauss()
            out.append(walk + g.gauss())
        return out, 10.0, "freq"
    raise KeyError(name)


NAMES = ["white_fm", "random_walk_fm", "imu_like", "white_pm_phase", "small_all"]
