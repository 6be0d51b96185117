//! The log-log Allan plots: one per sensor, its axes overlaid, with error bars, the fitted
//! −1/2, flat and +1/2 lines, the noise regions shaded and labelled, and the breakpoints
//! marked. PNG and SVG, drawn with plotters.
//!
//! Gyro curves are drawn in °/h and accelerometer curves in µg (the units these plots are
//! usually read in), magnetometer curves in nT; the JSON keeps SI units (µT). Every value in
//! the legend carries its unit.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::input::Sensor;
use super::json::NoiseJson;
use super::report::{Axis, Report};
use super::table::sig3;
use crate::plots::{FONT_FAMILY as FAMILY, register_font};

/// Plot size, pixels.
const SIZE: (u32, u32) = (1280, 820);

const AXIS_COLORS: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];

/// How a sensor's curves are shown: scale from the JSON unit and the label.
fn display(sensor: Sensor, phase: bool) -> (f64, &'static str, &'static str) {
    match sensor {
        Sensor::Gyro => (180.0 / std::f64::consts::PI * 3600.0, "°/h", "gyroscope"),
        Sensor::Accel => (1e6 / host_sim::trace::G_MPS2, "µg", "accelerometer"),
        Sensor::Mag => (1e3, "nT", "magnetometer"),
        Sensor::Value if phase => (1.0, "value/s", "series"),
        Sensor::Value => (1.0, "value", "series"),
    }
}

/// `s` with its first letter in upper case.
fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

/// Whether a value can be drawn on a log axis.
fn loggable(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// Whether `axis` has a point a log-log plot can show (a constant series has none: its
/// deviation is 0 at every τ).
#[must_use]
pub fn plotted(axis: &Axis) -> bool {
    axis.curve.points.iter().any(|p| loggable(p.point.dev))
}

/// Writes `<sensor>.png` and `<sensor>.svg` for every sensor of `report` with a
/// [`plotted`] axis into `dir`; the legend names the axes left out.
///
/// # Errors
/// A file cannot be written, or the curves have no positive finite range.
pub fn write_plots(report: &Report, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    register_font();
    let mut written = Vec::new();
    for sensor in [Sensor::Gyro, Sensor::Accel, Sensor::Mag, Sensor::Value] {
        let (axes, left_out): (Vec<&Axis>, Vec<&Axis>) = report
            .axes
            .iter()
            .filter(|a| a.sensor == sensor)
            .partition(|a| plotted(a));
        if axes.is_empty() {
            continue;
        }
        let left_out: Vec<&str> = left_out.iter().map(|a| a.name.as_str()).collect();
        let axes = (axes.as_slice(), left_out.as_slice());
        let png = dir.join(format!("{}.png", sensor.file_stem()));
        let svg = dir.join(format!("{}.svg", sensor.file_stem()));
        {
            let root = BitMapBackend::new(&png, SIZE).into_drawing_area();
            draw(&root, report, sensor, axes)
                .with_context(|| format!("{}: cannot draw", png.display()))?;
            root.present()
                .map_err(|e| anyhow!("{}: cannot write: {e}", png.display()))?;
        }
        {
            let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
            draw(&root, report, sensor, axes)
                .with_context(|| format!("{}: cannot draw", svg.display()))?;
            root.present()
                .map_err(|e| anyhow!("{}: cannot write: {e}", svg.display()))?;
        }
        written.push(png);
        written.push(svg);
    }
    Ok(written)
}

/// A tick label: three significant digits without trailing zeros (`10`, `0.5`, `2e-5`).
fn tick(v: f64) -> String {
    let s = sig3(v);
    match s.split_once('e') {
        Some((mantissa, exp)) => {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{exp}")
        }
        None if s.contains('.') => s.trim_end_matches('0').trim_end_matches('.').to_owned(),
        None => s,
    }
}

/// Geometric mean (the middle on a log axis) of the values present.
fn log_middle(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0.0);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        s += v.ln();
        n += 1.0;
    }
    (n > 0.0).then(|| (s / n).exp())
}

/// The τ and deviation ranges over every point and bound a log axis can show, with room
/// for the labels.
///
/// # Errors
/// A range has a bound ≤ 0 or not finite (plotters' log axes never finish placing ticks on
/// one).
fn ranges(axes: &[&Axis], scale: f64) -> anyhow::Result<(Range<f64>, Range<f64>)> {
    // Ranges over every point and bound a log axis can show.
    let (mut t_lo, mut t_hi, mut y_lo, mut y_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for a in axes {
        for p in a.curve.points.iter().filter(|p| loggable(p.point.dev)) {
            t_lo = t_lo.min(p.point.tau_s);
            t_hi = t_hi.max(p.point.tau_s);
            let (lo, hi) = p
                .interval
                .filter(|&(lo, hi)| loggable(lo) && loggable(hi))
                .unwrap_or((p.point.dev, p.point.dev));
            y_lo = y_lo.min(lo.max(p.point.dev * 0.05) * scale);
            y_hi = y_hi.max(hi.min(p.point.dev * 20.0) * scale);
        }
    }
    let x_range = (t_lo / 1.6)..(t_hi * 1.6);
    // Room at the top for the region labels, at the bottom for the legend.
    let y_range = (y_lo / 4.0)..(y_hi * 6.0);
    for r in [&x_range, &y_range] {
        if !(loggable(r.start) && loggable(r.end) && r.start < r.end) {
            return Err(anyhow!(
                "no positive finite range to plot: {} to {}",
                r.start,
                r.end
            ));
        }
    }

    Ok((x_range, y_range))
}

type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    report: &Report,
    sensor: Sensor,
    (axes, left_out): (&[&Axis], &[&str]),
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    let (scale, unit, what) = display(sensor, report.is_phase);
    let json = report.to_json();
    root.fill(&WHITE).map_err(err)?;

    let (x_range, y_range) = ranges(axes, scale)?;

    let name = super::report::long_name(report.statistic);
    let title = format!(
        "{}, {what}: {} ({} samples at {} Hz, {} min)",
        capitalised(name),
        report.file_name(),
        report.samples,
        sig3(report.rate_hz),
        sig3(report.duration_s() / 60.0)
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 26))
        .margin(18)
        .x_label_area_size(58)
        .y_label_area_size(96)
        .build_cartesian_2d(x_range.clone().log_scale(), y_range.clone().log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("averaging time τ [s]")
        .y_desc(format!("{name} [{unit}]"))
        .label_style((FAMILY, 17))
        .axis_desc_style((FAMILY, 20))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(200, 200, 200))
        .draw()
        .map_err(err)?;

    let entries: Vec<Option<&NoiseJson>> = axes.iter().map(|a| json.noise.get(&a.name)).collect();
    draw_regions(&mut chart, &entries, &x_range, &y_range).map_err(err)?;

    // Fitted lines first, so the data are drawn over them.
    for (i, entry) in entries.iter().enumerate() {
        if let Some(e) = entry {
            draw_fits(&mut chart, e, scale, AXIS_COLORS[i % 3], &x_range).map_err(err)?;
        }
    }
    for (i, (a, entry)) in axes.iter().zip(&entries).enumerate() {
        let color = AXIS_COLORS[i % 3];
        let pts: Vec<(f64, f64)> = a
            .curve
            .points
            .iter()
            .filter(|p| loggable(p.point.dev))
            .map(|p| (p.point.tau_s, p.point.dev * scale))
            .collect();
        let label = if super::report::fits_noise(report.statistic) {
            legend_label(&a.name, sensor, *entry)
        } else {
            a.name.clone()
        };
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y)| Circle::new((x, y), 3, color.filled())),
            )
            .map_err(err)?;
        // Error bars: the confidence interval, with caps (equal widths on the log axis).
        let bar = color.mix(0.7).stroke_width(1);
        chart
            .draw_series(a.curve.points.iter().filter_map(|p| {
                let (lo, hi) = p
                    .interval
                    .filter(|&(lo, hi)| loggable(lo) && loggable(hi))?;
                let (t, lo, hi) = (p.point.tau_s, lo * scale, hi * scale);
                let (l, r) = (t / 1.05, t * 1.05);
                Some(PathElement::new(
                    vec![(l, lo), (r, lo), (t, lo), (t, hi), (l, hi), (r, hi)],
                    bar,
                ))
            }))
            .map_err(err)?;
    }

    if !left_out.is_empty() {
        // A legend entry without a line: which axes are not drawn, and why.
        let label = format!("{}: constant series, not plotted", left_out.join(", "));
        let empty = std::iter::empty::<Circle<(f64, f64), i32>>();
        let series = chart.draw_series(empty).map_err(err)?;
        series
            .label(label)
            .legend(|(x, y)| EmptyElement::at((x, y)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .label_font((FAMILY, 17))
        .draw()
        .map_err(err)?;
    Ok(())
}

fn legend_label(name: &str, sensor: Sensor, e: Option<&NoiseJson>) -> String {
    let Some(e) = e else {
        return format!("{name}: constant");
    };
    let h = |key: &str, unit: &str| {
        e.human
            .get(key)
            .map_or_else(|| "—".to_owned(), |v| format!("{} {unit}", sig3(*v)))
    };
    let body = match sensor {
        Sensor::Gyro => format!(
            "N {}   B {}   K {}",
            h("white_noise_deg_sqrt_h", "°/√h"),
            h("bias_instability_deg_h", "°/h"),
            h("random_walk_deg_h_sqrt_h", "°/h/√h")
        ),
        Sensor::Accel => format!(
            "N {}   B {}   K {}",
            h("white_noise_m_s_sqrt_h", "m/s/√h"),
            h("bias_instability_ug", "µg"),
            h("random_walk_m_s_h_sqrt_h", "m/s/h/√h")
        ),
        // In the plot's unit (nT, as its axis; the JSON and the table are in µT).
        Sensor::Mag => format!(
            "N {} nT/√Hz   B {} nT   K {}",
            sig3(e.white_noise * 1e3),
            sig3(e.bias_instability * 1e3),
            e.random_walk
                .map_or_else(|| "—".to_owned(), |k| format!("{} nT/s/√Hz", sig3(k * 1e3)))
        ),
        Sensor::Value => {
            let u = |unit: &str| unit.replace("sqrt(Hz)", "√Hz");
            format!(
                "N {} {}   B {} {}   K {}",
                sig3(e.white_noise),
                u(&e.units.white_noise),
                sig3(e.bias_instability),
                u(&e.units.bias_instability),
                e.random_walk.map_or_else(
                    || "—".to_owned(),
                    |k| format!("{} {}", sig3(k), u(&e.units.random_walk))
                )
            )
        }
    };
    let breaks = e.breakpoints_tau_s.as_ref().map_or_else(String::new, |b| {
        let taus: Vec<String> = std::iter::once(b.white_to_flat)
            .chain(b.flat_to_random_walk)
            .map(|t| format!("{} s", sig3(t)))
            .collect();
        format!("   ◆ {}", taus.join(", "))
    });
    let flag = if e.quality == "ok" {
        String::new()
    } else {
        format!("   ({})", e.quality.replace('_', " ").replace(',', ", "))
    };
    format!("{name}:  {body}{breaks}{flag}")
}

/// The −1/2 line (solid over its fitted range, dashed beyond), the floor, the +1/2 line,
/// and the breakpoints where they cross.
fn draw_fits<DB, X, Y>(
    chart: &mut Chart<'_, DB, X, Y>,
    e: &NoiseJson,
    scale: f64,
    color: RGBColor,
    x_range: &Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let floor = e.floor * scale;
    let white = |t: f64| e.white_noise * scale / t.sqrt();
    let walk = |k: f64, t: f64| k * scale * (t / 3.0).sqrt();
    let dashed = color.mix(0.6).stroke_width(1);
    // The fitted range: a broad translucent band under the data, like a highlighter.
    let solid = color.mix(0.25).stroke_width(10);
    let line = |f: &dyn Fn(f64) -> f64, a: f64, b: f64| {
        let n = 24;
        (0..=n)
            .map(|i| {
                let t = a * (b / a).powf(f64::from(i) / f64::from(n));
                (t, f(t))
            })
            .collect::<Vec<_>>()
    };
    let w_break = e.breakpoints_tau_s.as_ref().map(|b| b.white_to_flat);
    let r_break = e
        .breakpoints_tau_s
        .as_ref()
        .and_then(|b| b.flat_to_random_walk);
    // White noise: dashed from the left edge to the breakpoint, solid over the fit.
    let w_end = w_break.unwrap_or(x_range.end).min(x_range.end);
    chart.draw_series(DashedLineSeries::new(
        line(&white, x_range.start, w_end),
        6,
        4,
        dashed,
    ))?;
    if let Some([a, b]) = e.white_noise_fit_tau_s {
        chart.draw_series(LineSeries::new(line(&white, a, b), solid))?;
    }
    // Floor: dashed between the breakpoints, solid over the flat range.
    let f_start = w_break.unwrap_or(x_range.start).max(x_range.start);
    let f_end = r_break.unwrap_or(x_range.end).min(x_range.end);
    if f_start < f_end {
        chart.draw_series(DashedLineSeries::new(
            [(f_start, floor), (f_end, floor)],
            6,
            4,
            dashed,
        ))?;
    }
    if let Some([a, b]) = e.flat_tau_s {
        chart.draw_series(LineSeries::new([(a, floor), (b, floor)], solid))?;
    }
    chart.draw_series(std::iter::once(
        EmptyElement::at((e.floor_tau_s, floor))
            + Rectangle::new([(-6, -6), (6, 6)], color.stroke_width(2)),
    ))?;
    // Random walk.
    if let Some(k) = e.random_walk {
        let start = r_break.unwrap_or(x_range.start).max(x_range.start);
        let f = |t: f64| walk(k, t);
        chart.draw_series(DashedLineSeries::new(
            line(&f, start, x_range.end),
            6,
            4,
            dashed,
        ))?;
        if let Some([a, b]) = e.random_walk_fit_tau_s {
            chart.draw_series(LineSeries::new(line(&f, a, b), solid))?;
        }
    }
    // Breakpoints: a diamond where the lines cross (their τ are in the legend, where labels
    // of different axes cannot collide).
    for t in [w_break, r_break].into_iter().flatten() {
        if (x_range.start..x_range.end).contains(&t) {
            chart.draw_series(std::iter::once(
                EmptyElement::at((t, floor)) + diamond(color),
            ))?;
        }
    }
    Ok(())
}

fn diamond(color: RGBColor) -> Polygon<(i32, i32)> {
    Polygon::new(vec![(0, -7), (7, 0), (0, 7), (-7, 0)], color.filled())
}

/// Shaded bands for the white-noise, flat and random-walk regions (from the median of the
/// axes' breakpoints), labelled at the top.
fn draw_regions<DB, X, Y>(
    chart: &mut Chart<'_, DB, X, Y>,
    entries: &[Option<&NoiseJson>],
    x_range: &Range<f64>,
    y_range: &Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let present: Vec<&NoiseJson> = entries.iter().flatten().copied().collect();
    if present.is_empty() {
        return Ok(());
    }
    let clamp = |t: f64| t.clamp(x_range.start, x_range.end);
    let w_break = log_middle(
        present
            .iter()
            .filter(|e| e.white_noise_fit_tau_s.is_some())
            .filter_map(|e| e.breakpoints_tau_s.as_ref().map(|b| b.white_to_flat)),
    );
    let rw: Vec<f64> = present
        .iter()
        .filter_map(|e| {
            e.breakpoints_tau_s
                .as_ref()
                .and_then(|b| b.flat_to_random_walk)
        })
        .collect();
    let r_break = if rw.len() * 2 >= present.len() {
        log_middle(rw.into_iter())
    } else {
        None
    };
    let start = x_range.start;
    let w_end = clamp(w_break.unwrap_or(start));
    let r_start = clamp(r_break.unwrap_or(x_range.end).max(w_end));
    let top = y_range.end;
    let bottom = y_range.start;
    let label_y = top / 1.7;
    let bands = [
        (
            start,
            w_end,
            RGBColor(225, 236, 250),
            "white noise (slope −½)",
        ),
        (
            w_end,
            r_start,
            RGBColor(238, 238, 238),
            "bias instability (flat)",
        ),
        (
            r_start,
            x_range.end,
            RGBColor(252, 236, 222),
            "random walk (slope +½)",
        ),
    ];
    for (a, b, fill, text) in bands {
        if b / a < 1.05 {
            continue;
        }
        chart.draw_series(std::iter::once(Rectangle::new(
            [(a, bottom), (b, top)],
            fill.mix(0.6).filled(),
        )))?;
        let style = (FAMILY, 18)
            .into_font()
            .color(&RGBColor(70, 70, 70))
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart.draw_series(std::iter::once(Text::new(
            text,
            ((a * b).sqrt(), label_y),
            style,
        )))?;
    }
    Ok(())
}
