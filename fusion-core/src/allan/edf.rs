//! Equivalent degrees of freedom of the Allan-family variances, by C. A. Greenhall and
//! W. J. Riley, "Uncertainty of stability variances based on finite differences", 35th PTTI
//! (2003), the algorithm Stable32 uses.
//!
//! The noise is a power law with frequency-PSD exponent `alpha` (+2 white phase, +1 flicker
//! phase, 0 white frequency, −1 flicker frequency, −2 random-walk frequency; for a gyro these
//! are, from 0 down, angle random walk, bias instability and rate random walk). `d` is the
//! order of the phase difference (2 for the Allan variances, 3 for Hadamard), and the
//! estimator is overlapping or not, modified or not. The equation numbers below are the
//! paper's.

use libm::{fabs, floor, log};

/// Longest sum evaluated directly; beyond it the paper's large-sample tables are used.
const J_MAX: f64 = 100.0;

/// EDF of a variance estimate from `n_phase` phase points at factor `m`, or `None` when the
/// combination is not covered (`alpha + 2d ≤ 1`, `alpha` outside −4..=2, `d` outside 1..=3,
/// or too few points).
#[must_use]
pub fn greenhall(
    alpha: i32,
    d: u32,
    m: usize,
    n_phase: usize,
    overlapping: bool,
    modified: bool,
) -> Option<f64> {
    if !(-4..=2).contains(&alpha) || !(1..=3).contains(&d) || alpha + 2 * d as i32 <= 1 || m == 0 {
        return None;
    }
    let mf = m as f64;
    let df = f64::from(d);
    // Filter factor F (1 modified, m unmodified) and stride factor S (m overlapping, 1 not).
    let f = if modified { 1.0 } else { mf };
    let s = if overlapping { mf } else { 1.0 };
    let l = mf / f + mf * df;
    let n = n_phase as f64;
    if n < l {
        return None;
    }
    let big_m = 1.0 + floor(s * (n - l) / mf);
    let j = big_m.min((df + 1.0) * s);
    let r = big_m / s;
    let inv = if modified {
        // Case 1: modified variances, every alpha.
        if j <= J_MAX {
            basic_sum(j, big_m, s, Filter::Finite(1.0), alpha, d)
                / (sq(sz(0.0, Filter::Finite(1.0), alpha, d)) * big_m)
        } else if r > df + 1.0 {
            let (a0, a1) = table1(alpha, d)?;
            (a0 - a1 / r) / r
        } else {
            let m_prime = J_MAX / r;
            basic_sum(J_MAX, J_MAX, m_prime, Filter::Finite(1.0), alpha, d)
                / (sq(sz(0.0, Filter::Finite(1.0), alpha, d)) * J_MAX)
        }
    } else if alpha <= 0 {
        // Case 2: unmodified variances, alpha ≤ 0.
        if j <= J_MAX {
            let filter = if mf * (df + 1.0) <= J_MAX {
                Filter::Finite(mf)
            } else {
                Filter::Infinite
            };
            basic_sum(j, big_m, s, filter, alpha, d) / (sq(sz(0.0, filter, alpha, d)) * big_m)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d)?;
            (a0 - a1 / r) / r
        } else {
            let m_prime = J_MAX / r;
            basic_sum(J_MAX, J_MAX, m_prime, Filter::Infinite, alpha, d)
                / (sq(sz(0.0, Filter::Infinite, alpha, d)) * J_MAX)
        }
    } else if alpha == 1 {
        // Case 3: unmodified variances, flicker phase noise.
        let (b0, b1) = table3(d);
        if j <= J_MAX {
            basic_sum(j, big_m, s, Filter::Finite(mf), 1, d)
                / (sq(sz(0.0, Filter::Finite(mf), 1, d)) * big_m)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d)?;
            (a0 - a1 / r) / (sq(b0 + b1 * log(mf)) * r)
        } else {
            let m_prime = J_MAX / r;
            basic_sum(J_MAX, J_MAX, m_prime, Filter::Finite(m_prime), 1, d)
                / (sq(b0 + b1 * log(mf)) * J_MAX)
        }
    } else {
        // Case 4: unmodified variances, white phase noise.
        if libm::ceil(r) <= df {
            // Too few terms for the closed form: evaluate the sum itself.
            basic_sum(j, big_m, s, Filter::Finite(mf), alpha, d)
                / (sq(sz(0.0, Filter::Finite(mf), alpha, d)) * big_m)
        } else {
            let a0 = binomial(4 * d, 2 * d) / sq(binomial(2 * d, d));
            let a1 = df / 2.0;
            (a0 - a1 / r) / big_m
        }
    };
    (inv > 0.0 && inv.is_finite()).then(|| 1.0 / inv)
}

fn sq(x: f64) -> f64 {
    x * x
}

/// `x^n` for a small exponent.
fn pow(x: f64, n: u32) -> f64 {
    (0..n).fold(1.0, |acc, _| acc * x)
}

/// The filter factor F of eq. (8): finite, or the limit F → ∞.
#[derive(Clone, Copy)]
enum Filter {
    Finite(f64),
    Infinite,
}

/// Eq. (7): the generalised autocovariance kernel of the phase.
fn sw(t: f64, alpha: i32) -> f64 {
    let a = fabs(t);
    let t_log = |p: u32| if t == 0.0 { 0.0 } else { pow(a, p) * log(a) };
    match alpha {
        2 => -a,
        1 => t_log(2),
        0 => pow(a, 3),
        -1 => t_log(4),
        -2 => pow(a, 5),
        -3 => t_log(6),
        _ => pow(a, 7),
    }
}

/// Eq. (8): the kernel after the averaging filter.
fn sx(t: f64, filter: Filter, alpha: i32) -> f64 {
    match filter {
        Filter::Infinite => sw(t, alpha + 2),
        Filter::Finite(f) => {
            f * f * (2.0 * sw(t, alpha) - sw(t - 1.0 / f, alpha) - sw(t + 1.0 / f, alpha))
        }
    }
}

/// Eq. (9): the kernel after the d-th difference (binomial coefficients of order 2d).
fn sz(t: f64, filter: Filter, alpha: i32, d: u32) -> f64 {
    let x = |dt: f64| sx(t + dt, filter, alpha);
    match d {
        1 => 2.0 * x(0.0) - x(-1.0) - x(1.0),
        2 => 6.0 * x(0.0) - 4.0 * (x(-1.0) + x(1.0)) + x(-2.0) + x(2.0),
        _ => {
            20.0 * x(0.0) - 15.0 * (x(-1.0) + x(1.0)) + 6.0 * (x(-2.0) + x(2.0))
                - (x(-3.0) + x(3.0))
        }
    }
}

/// Eq. (10): the basic sum.
fn basic_sum(j: f64, big_m: f64, s: f64, filter: Filter, alpha: i32, d: u32) -> f64 {
    let z = |t: f64| sq(sz(t, filter, alpha, d));
    let mut sum = z(0.0) + (1.0 - j / big_m) * z(j / s);
    let mut i = 1.0;
    while i < j {
        sum += 2.0 * (1.0 - i / big_m) * z(i / s);
        i += 1.0;
    }
    sum
}

/// Table 1 (modified variances): (a0, a1) for alpha = 2..−4 (rows) and d = 1..3 (columns).
fn table1(alpha: i32, d: u32) -> Option<(f64, f64)> {
    const T: [[(f64, f64); 3]; 7] = [
        [
            (2.0 / 3.0, 1.0 / 3.0),
            (7.0 / 9.0, 1.0 / 2.0),
            (22.0 / 25.0, 2.0 / 3.0),
        ],
        [(0.840, 0.345), (0.997, 0.616), (1.141, 0.843)],
        [(1.079, 0.368), (1.033, 0.607), (1.184, 0.848)],
        [(f64::NAN, f64::NAN), (1.048, 0.534), (1.180, 0.816)],
        [(f64::NAN, f64::NAN), (1.302, 0.535), (1.175, 0.777)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.194, 0.703)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.489, 0.702)],
    ];
    lookup(&T, alpha, d)
}

/// Table 2 (unmodified variances): (a0, a1) for alpha = 2..−4 and d = 1..3.
fn table2(alpha: i32, d: u32) -> Option<(f64, f64)> {
    const T: [[(f64, f64); 3]; 7] = [
        [
            (3.0 / 2.0, 1.0 / 2.0),
            (35.0 / 18.0, 1.0),
            (231.0 / 100.0, 3.0 / 2.0),
        ],
        [(78.6, 25.2), (790.0, 410.0), (9950.0, 6520.0)],
        [
            (2.0 / 3.0, 1.0 / 6.0),
            (2.0 / 3.0, 1.0 / 3.0),
            (7.0 / 9.0, 1.0 / 2.0),
        ],
        [(f64::NAN, f64::NAN), (0.852, 0.375), (0.997, 0.617)],
        [(f64::NAN, f64::NAN), (1.079, 0.368), (1.033, 0.607)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.053, 0.553)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.302, 0.535)],
    ];
    lookup(&T, alpha, d)
}

/// Table 3 (unmodified, alpha = 1): (b0, b1) for d = 1..3.
fn table3(d: u32) -> (f64, f64) {
    [(6.0, 4.0), (15.23, 12.0), (47.8, 40.0)][(d - 1) as usize]
}

fn lookup(table: &[[(f64, f64); 3]; 7], alpha: i32, d: u32) -> Option<(f64, f64)> {
    let row = usize::try_from(2 - alpha).ok()?;
    let entry = *table.get(row)?.get((d as usize).checked_sub(1)?)?;
    (!entry.0.is_nan()).then_some(entry)
}

fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_uncovered_cases() {
        assert!(greenhall(-3, 2, 1, 1000, true, false).is_none());
        assert!(greenhall(3, 2, 1, 1000, true, false).is_none());
        assert!(greenhall(0, 4, 1, 1000, true, false).is_none());
        assert!(greenhall(0, 2, 0, 1000, true, false).is_none());
        assert!(greenhall(0, 2, 600, 1000, true, false).is_none());
    }

    #[test]
    fn white_frequency_overlapping() {
        // allantools 2024.6 `edf_greenhall(0, 2, m, 100002, True, False)`.
        let e = greenhall(0, 2, 1, 100_002, true, false).unwrap();
        assert!((e - 78_261.073_724_540_14).abs() < 1e-9 * e, "{e}");
        let e64 = greenhall(0, 2, 64, 100_002, true, false).unwrap();
        assert!((e64 - 2_341.547_115_379_800_3).abs() < 1e-9 * e64, "{e64}");
        assert_eq!(binomial(8, 4), 70.0);
    }
}
