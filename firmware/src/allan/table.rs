//! The noise-parameter table `reckon allan` prints.

use std::fmt::Write as _;

use super::input::Sensor;
use super::json::NoiseJson;
use super::report::{Report, fits_noise, long_name};

/// `x` with three significant digits, in plain notation from 0.01 to 99 999 and in
/// scientific notation beyond.
#[must_use]
pub fn sig3(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".to_owned()
    } else if !(0.01..100_000.0).contains(&a) {
        format!("{x:.2e}")
    } else {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// The three parameters of one axis in the units people quote, then in SI.
fn cells(sensor: Sensor, e: &NoiseJson) -> [String; 3] {
    let h = |k: &str| e.human.get(k).copied();
    let si = |v: f64, u: &str| format!("{} {u}", sig3(v));
    match sensor {
        Sensor::Gyro => [
            format!(
                "{} °/√h ({})",
                sig3(h("white_noise_deg_sqrt_h").unwrap_or(f64::NAN)),
                si(e.white_noise, "rad/s/√Hz")
            ),
            format!(
                "{} °/h ({})",
                sig3(h("bias_instability_deg_h").unwrap_or(f64::NAN)),
                si(e.bias_instability, "rad/s")
            ),
            h("random_walk_deg_h_sqrt_h").map_or_else(
                || format!("— (≤ {})", si(e.random_walk_bound, "rad/s²/√Hz")),
                |v| {
                    format!(
                        "{} °/h/√h ({})",
                        sig3(v),
                        si(e.random_walk_or_bound(), "rad/s²/√Hz")
                    )
                },
            ),
        ],
        Sensor::Accel => [
            format!(
                "{} m/s/√h ({})",
                sig3(h("white_noise_m_s_sqrt_h").unwrap_or(f64::NAN)),
                si(e.white_noise, "m/s²/√Hz")
            ),
            format!(
                "{} µg ({})",
                sig3(h("bias_instability_ug").unwrap_or(f64::NAN)),
                si(e.bias_instability, "m/s²")
            ),
            e.random_walk.map_or_else(
                || format!("— (≤ {})", si(e.random_walk_bound, "m/s³/√Hz")),
                |k| si(k, "m/s³/√Hz"),
            ),
        ],
        Sensor::Mag | Sensor::Value => [
            si(
                e.white_noise,
                &e.units.white_noise.replace("sqrt(Hz)", "√Hz"),
            ),
            si(e.bias_instability, &e.units.bias_instability),
            e.random_walk.map_or_else(
                || "—".to_owned(),
                |k| si(k, &e.units.random_walk.replace("sqrt(Hz)", "√Hz")),
            ),
        ],
    }
}

/// Whether a fit's `quality` flags make its B only an upper bound: the curve was still
/// falling at the last reliable τ (`no_minimum`), or the minimum is where the −1/2 and +1/2
/// lines cross (`no_flat_region`).
fn b_is_upper_bound(quality: &str) -> bool {
    quality
        .split(',')
        .any(|q| q == "no_minimum" || q == "no_flat_region")
}

/// Renders the table of `report`: the noise parameters of an Allan deviation, or the curve
/// of another statistic.
#[must_use]
pub fn render(report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "reckon allan: {}: {} samples at {} Hz{} ({} min), {} at {} taus",
        report.file_name(),
        report.samples,
        sig3(report.rate_hz),
        if report.rate_given {
            ""
        } else {
            " from the timestamps"
        },
        sig3(report.duration_s() / 60.0),
        long_name(report.statistic),
        report.taus
    );
    if !fits_noise(report.statistic) {
        render_curves(report, &mut out);
        return out;
    }
    let json = report.to_json();
    let mut rows = vec![[
        "axis".to_owned(),
        "white noise N (at τ = 1 s)".to_owned(),
        "bias instability B = floor/0.664 (at τ)".to_owned(),
        "random walk K (at τ = 3 s)".to_owned(),
        "quality".to_owned(),
    ]];
    for axis in &report.axes {
        let Some(e) = json.noise.get(&axis.name) else {
            rows.push([
                axis.name.clone(),
                "—".into(),
                "—".into(),
                "—".into(),
                "constant series".into(),
            ]);
            continue;
        };
        let [n, b, k] = cells(axis.sensor, e);
        let bound = if b_is_upper_bound(&e.quality) {
            "≤ "
        } else {
            ""
        };
        rows.push([
            axis.name.clone(),
            n,
            format!("{bound}{b} @ {} s", sig3(e.floor_tau_s)),
            k,
            e.quality.clone(),
        ]);
    }
    let widths: Vec<usize> = (0..5)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for row in &rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            let pad = widths[c] - cell.chars().count();
            line.push_str(cell);
            if c < 4 {
                line.push_str(&" ".repeat(pad + 2));
            }
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
    out
}

/// τ and each axis's deviation, a row per τ (the noise parameters need an Allan deviation).
fn render_curves(report: &Report, out: &mut String) {
    let _ = writeln!(
        out,
        "(noise parameters come from the Allan deviation: run without --statistic for N, B and K)"
    );
    let mut rows = vec![
        std::iter::once("tau s".to_owned())
            .chain(
                report
                    .axes
                    .iter()
                    .map(|a| format!("{} {}", a.name, a.sensor.unit())),
            )
            .collect::<Vec<_>>(),
    ];
    let longest = report
        .axes
        .iter()
        .map(|a| a.curve.points.len())
        .max()
        .unwrap_or(0);
    for i in 0..longest {
        let tau = report
            .axes
            .iter()
            .find_map(|a| a.curve.points.get(i))
            .map_or(f64::NAN, |p| p.point.tau_s);
        let mut row = vec![sig3(tau)];
        for a in &report.axes {
            row.push(
                a.curve
                    .points
                    .get(i)
                    .map_or_else(|| "—".to_owned(), |p| sig3(p.point.dev)),
            );
        }
        rows.push(row);
    }
    let columns = rows[0].len();
    let widths: Vec<usize> = (0..columns)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for row in &rows {
        let line: Vec<String> = row
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell:>w$}"))
            .collect();
        let _ = writeln!(out, "{}", line.join("  "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_significant_digits() {
        assert_eq!(sig3(0.352_41), "0.352");
        assert_eq!(sig3(12.345), "12.3");
        assert_eq!(sig3(1234.5), "1234");
        assert_eq!(sig3(1.0e-4), "1.00e-4");
        assert_eq!(sig3(-0.05), "-0.0500");
        assert_eq!(sig3(0.0), "0");
        assert_eq!(sig3(2.5e6), "2.50e6");
    }

    #[test]
    fn b_is_a_bound_without_a_minimum_or_a_flat_region() {
        assert!(b_is_upper_bound("no_minimum,no_random_walk_region"));
        assert!(b_is_upper_bound("no_flat_region"));
        assert!(!b_is_upper_bound("ok"));
        assert!(!b_is_upper_bound("no_random_walk_region"));
        assert!(!b_is_upper_bound("no_white_noise_region"));
    }
}
