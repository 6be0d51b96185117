//! Confidence intervals of a deviation from its equivalent degrees of freedom (NIST SP 1065
//! eq. 45): with ν degrees of freedom, ν·s²/σ² is χ²(ν), so the interval at confidence `c`
//! is `[s·√(ν/χ²_{1−(1−c)/2}), s·√(ν/χ²_{(1−c)/2})]`.
//!
//! The χ² quantile is computed here (no tables): Newton's method on the regularised
//! incomplete gamma function for ν < 3000, and the Cornish–Fisher expansion (Abramowitz &
//! Stegun 26.4.18, relative error below 1e-12 there) beyond.

use libm::{erfc, exp, fabs, lgamma, log, sqrt};

/// The "1-σ" confidence level, erf(1/√2) ≈ 0.6827, that Stable32 and `allantools` use.
pub const ONE_SIGMA: f64 = 0.682_689_492_137_085_9;

/// The interval `(low, high)` around deviation `dev` with `edf` degrees of freedom at
/// `confidence` (e.g. [`ONE_SIGMA`]).
///
/// ```
/// use fusion_core::allan::ci::{interval, ONE_SIGMA};
/// let (lo, hi) = interval(1.0, 100.0, ONE_SIGMA);
/// assert!(lo < 1.0 && hi > 1.0 && (hi - lo - 0.142).abs() < 0.002);
/// ```
#[must_use]
pub fn interval(dev: f64, edf: f64, confidence: f64) -> (f64, f64) {
    let tail = (1.0 - confidence).abs().min(confidence.abs()) / 2.0;
    let chi2_low = chi2_quantile(tail, edf);
    let chi2_high = chi2_quantile(1.0 - tail, edf);
    (dev * sqrt(edf / chi2_high), dev * sqrt(edf / chi2_low))
}

/// The `p`-quantile of the χ² distribution with `k > 0` (not necessarily integer) degrees of
/// freedom; NaN outside `0 < p < 1`.
#[must_use]
pub fn chi2_quantile(p: f64, k: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && k > 0.0) {
        return f64::NAN;
    }
    let z = normal_quantile(p);
    if k >= 3000.0 {
        return cornish_fisher(z, k);
    }
    // Newton's method on P(k/2, x/2) = p from Wilson–Hilferty, safeguarded by bisection.
    let a = k / 2.0;
    let wh = 1.0 - 2.0 / (9.0 * k) + z * sqrt(2.0 / (9.0 * k));
    let mut x = if wh > 0.0 { k * wh * wh * wh } else { k * 0.5 };
    let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
    let log_norm = lgamma(a) + a * log(2.0);
    for _ in 0..100 {
        let f = gamma_p(a, x / 2.0) - p;
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        // Density of χ²(k) at x.
        let density = exp((a - 1.0) * log(x) - x / 2.0 - log_norm);
        let mut next = x - f / density;
        if !(next > lo && next < hi && next.is_finite()) {
            next = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * x + 1.0
            };
        }
        if fabs(next - x) <= 1e-15 * x {
            return next;
        }
        x = next;
    }
    x
}

/// Abramowitz & Stegun 26.4.18.
fn cornish_fisher(z: f64, k: f64) -> f64 {
    let s = sqrt(2.0 * k);
    let z2 = z * z;
    k + s * z + 2.0 / 3.0 * (z2 - 1.0) + (z2 * z - 7.0 * z) / (9.0 * s)
        - (6.0 * z2 * z2 + 14.0 * z2 - 32.0) / (405.0 * k)
        + (9.0 * z2 * z2 * z + 256.0 * z2 * z - 433.0 * z) / (4860.0 * k * s)
}

// Acklam's coefficients.
const A: [f64; 6] = [
    -3.969_683_028_665_376e1,
    2.209_460_984_245_205e2,
    -2.759_285_104_469_687e2,
    1.383_577_518_672_69e2,
    -3.066_479_806_614_716e1,
    2.506_628_277_459_239,
];
const B: [f64; 5] = [
    -5.447_609_879_822_406e1,
    1.615_858_368_580_409e2,
    -1.556_989_798_598_866e2,
    6.680_131_188_771_972e1,
    -1.328_068_155_288_572e1,
];
const C: [f64; 6] = [
    -7.784_894_002_430_293e-3,
    -3.223_964_580_411_365e-1,
    -2.400_758_277_161_838,
    -2.549_732_539_343_734,
    4.374_664_141_464_968,
    2.938_163_982_698_783,
];
const D: [f64; 4] = [
    7.784_695_709_041_462e-3,
    3.224_671_290_700_398e-1,
    2.445_134_137_142_996,
    3.754_408_661_907_416,
];

/// The `p`-quantile of the standard normal distribution (Acklam's rational approximation
/// polished by Newton steps on `erfc`, to full precision).
#[must_use]
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let tail = |q: f64| {
        let r = sqrt(-2.0 * log(q));
        (((((C[0] * r + C[1]) * r + C[2]) * r + C[3]) * r + C[4]) * r + C[5])
            / ((((D[0] * r + D[1]) * r + D[2]) * r + D[3]) * r + 1.0)
    };
    let mut z = if p < 0.024_25 {
        tail(p)
    } else if p > 1.0 - 0.024_25 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    for _ in 0..3 {
        let cdf = 0.5 * erfc(-z / core::f64::consts::SQRT_2);
        let density = exp(-0.5 * z * z) / sqrt(2.0 * core::f64::consts::PI);
        z -= (cdf - p) / density;
    }
    z
}

/// Regularised lower incomplete gamma function P(a, x): the series for x < a + 1, the
/// continued fraction for Q = 1 − P beyond (Numerical Recipes §6.2).
#[must_use]
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let log_prefix = -x + a * log(x) - lgamma(a);
    if x < a + 1.0 {
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut n = a;
        for _ in 0..100_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if fabs(term) < fabs(sum) * 1e-17 {
                break;
            }
        }
        sum * exp(log_prefix)
    } else {
        // Modified Lentz for the continued fraction of Q.
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -f64::from(i) * (f64::from(i) - a);
            b += 2.0;
            d = an * d + b;
            if fabs(d) < tiny {
                d = tiny;
            }
            c = b + an / c;
            if fabs(c) < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if fabs(delta - 1.0) < 1e-17 {
                break;
            }
        }
        1.0 - exp(log_prefix) * h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantiles() {
        assert!((normal_quantile(0.5)).abs() < 1e-15);
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-13);
        let p = (1.0 - ONE_SIGMA) / 2.0;
        assert!((normal_quantile(p) + 1.0).abs() < 1e-12);
        assert!(normal_quantile(0.0).is_nan());
    }

    #[test]
    fn chi2_small_cases_in_closed_form() {
        // k = 2: P = 1 − e^{−x/2}, so the p-quantile is −2 ln(1 − p).
        for p in [0.01, 0.158_655, 0.5, 0.841_345, 0.99] {
            let want = -2.0 * log(1.0 - p);
            assert!((chi2_quantile(p, 2.0) - want).abs() < 1e-12 * want, "{p}");
        }
        // Newton and Cornish–Fisher agree where they meet.
        for p in [0.158_655, 0.841_345] {
            let a = chi2_quantile(p, 2999.999);
            let z = normal_quantile(p);
            assert!((a - cornish_fisher(z, 2999.999)).abs() < 1e-9 * a);
        }
        assert!(chi2_quantile(0.5, 0.0).is_nan());
    }
}
