//! The lab's figures, drawn with plotters as PNG files: position per axis against time, the
//! trajectory in the plane, and the error against the distance travelled.
//!
//! Text needs a TrueType font. Every plot of reckon (`replay`, `demo`, `allan`) uses the one
//! [`register_font`] registers: `DejaVu Sans`, compiled in from `firmware/assets/` so any machine
//! draws the same plots, or the file `$RECKON_FONT` names.

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, bail};
use plotters::prelude::*;

/// One line on a chart.
pub struct Series<'a> {
    /// Legend text.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Drawn dashed (ground truth).
    pub dashed: bool,
}

/// A line chart.
pub struct Chart<'a> {
    /// Title.
    pub title: String,
    /// x-axis label (with unit).
    pub x_label: &'a str,
    /// y-axis label (with unit).
    pub y_label: &'a str,
    /// The lines.
    pub series: Vec<Series<'a>>,
    /// Same scale on both axes (a trajectory).
    pub equal_axes: bool,
}

/// Colours for x, y, z and the rest.
pub const AXIS_COLORS: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];
/// Colour of ground truth.
pub const TRUTH_COLOR: RGBColor = RGBColor(60, 60, 60);

/// The font family every plot names (in the SVG files too).
pub const FONT_FAMILY: &str = "sans-serif";

/// `DejaVu Sans` 2.37, committed unmodified with its licence in `firmware/assets/`.
const EMBEDDED_FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the plots' font with plotters as [`FONT_FAMILY`], once per process, and says
/// which it is: the TrueType file `$RECKON_FONT` names when it is set and loads (otherwise a
/// warning and the embedded font), else the embedded `DejaVu Sans`.
pub fn register_font() -> &'static str {
    static SOURCE: OnceLock<String> = OnceLock::new();
    SOURCE.get_or_init(|| {
        if let Some(path) = std::env::var_os("RECKON_FONT") {
            let path = Path::new(&path);
            match std::fs::read(path) {
                Ok(bytes) => {
                    // plotters keeps fonts for the life of the process.
                    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                    if register_as_family(bytes) {
                        return path.display().to_string();
                    }
                    eprintln!(
                        "reckon: warning: RECKON_FONT={} is not a TrueType font; using the \
                         embedded DejaVu Sans",
                        path.display()
                    );
                }
                Err(e) => eprintln!(
                    "reckon: warning: RECKON_FONT={}: {e}; using the embedded DejaVu Sans",
                    path.display()
                ),
            }
        }
        // The embedded bytes are a valid font (`the_embedded_font_loads` checks it).
        register_as_family(EMBEDDED_FONT);
        "embedded DejaVu Sans".to_owned()
    })
}

/// Registers `font` as the normal and the bold face of [`FONT_FAMILY`]; false when it is not
/// a TrueType font.
fn register_as_family(font: &'static [u8]) -> bool {
    plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, font).is_ok()
        && plotters::style::register_font(FONT_FAMILY, FontStyle::Bold, font).is_ok()
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> Option<(f64, f64, f64, f64)> {
    points.fold(None, |acc, (x, y)| {
        if !x.is_finite() || !y.is_finite() {
            return acc;
        }
        Some(match acc {
            None => (x, x, y, y),
            Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
        })
    })
}

/// Pads a range so a flat line still has a visible axis.
fn pad(lo: f64, hi: f64) -> (f64, f64) {
    let span = (hi - lo).max(1e-3);
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// A tick label for `v` on an axis spanning `span`: two significant digits of the span (the
/// ticks step by 1, 2 or 5 of its first digit's decade or the one below), and `0` for a
/// value that rounds to zero (never `-0.0`).
fn tick_label(v: f64, span: f64) -> String {
    let digits = if span > 0.0 && span.is_finite() {
        (1.0 - span.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        1
    };
    let text = format!("{v:.digits$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".to_owned()
    } else {
        text
    }
}

/// The corner of the plot area whose quarter holds the fewest points, for the legend.
fn emptiest_corner(
    points: impl Iterator<Item = (f64, f64)>,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> SeriesLabelPosition {
    // Counts in the corner boxes, each 40% wide and 35% high: upper left, upper right,
    // lower left, lower right.
    let mut counts = [0usize; 4];
    for (x, y) in points {
        let fx = (x - x0) / (x1 - x0);
        let fy = (y - y0) / (y1 - y0);
        let upper = fy > 0.65;
        let lower = fy < 0.35;
        let left = fx < 0.4;
        let right = fx > 0.6;
        for (i, inside) in [upper && left, upper && right, lower && left, lower && right]
            .into_iter()
            .enumerate()
        {
            counts[i] += usize::from(inside);
        }
    }
    let corners = [
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::LowerLeft,
        SeriesLabelPosition::LowerRight,
    ];
    // Ties go to the first: upper left, as before.
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    corners[best].clone()
}

/// Draws `chart` into the PNG file `path` (1000 × 600 pixels).
///
/// # Errors
/// No finite point, or the file cannot be written.
pub fn draw(chart: &Chart<'_>, path: &Path) -> anyhow::Result<()> {
    register_font();
    let Some((x0, x1, y0, y1)) = bounds(chart.series.iter().flat_map(|s| s.points.iter().copied()))
    else {
        bail!("nothing to plot in {}", path.display());
    };
    let (mut x0, mut x1) = pad(x0, x1);
    let (mut y0, mut y1) = pad(y0, y1);
    let size = (1000u32, 600u32);
    if chart.equal_axes {
        // Same metres per pixel on both axes (plot area about 880 × 500).
        let per_px = ((x1 - x0) / 880.0).max((y1 - y0) / 500.0);
        let (cx, cy) = (f64::midpoint(x0, x1), f64::midpoint(y0, y1));
        (x0, x1) = (cx - 440.0 * per_px, cx + 440.0 * per_px);
        (y0, y1) = (cy - 250.0 * per_px, cy + 250.0 * per_px);
    }
    let root = BitMapBackend::new(path, size).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| anyhow::anyhow!("drawing {}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut c = ChartBuilder::on(&root)
        .caption(&chart.title, (FONT_FAMILY, 24))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let (x_span, y_span) = (x1 - x0, y1 - y0);
    let x_tick = |v: &f64| tick_label(*v, x_span);
    let y_tick = |v: &f64| tick_label(*v, y_span);
    c.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .label_style((FONT_FAMILY, 15))
        .draw()
        .map_err(|e| err(&e))?;
    for s in &chart.series {
        let style = ShapeStyle::from(&s.color).stroke_width(2);
        let drawn = if s.dashed {
            c.draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))
                .map_err(|e| err(&e))?
        } else {
            c.draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(|e| err(&e))?
        };
        let (color, dashed) = (s.color, s.dashed);
        drawn.label(s.label).legend(move |(x, y)| {
            // A dashed series gets a dashed key (two strokes with a gap), so an estimate and
            // its truth drawn in one colour stay apart in the legend.
            let (end, restart) = if dashed { (8, 13) } else { (20, 20) };
            EmptyElement::at((x, y))
                + PathElement::new([(0, 0), (end, 0)], color.stroke_width(2))
                + PathElement::new([(restart, 0), (20, 0)], color.stroke_width(2))
        });
    }
    let corner = emptiest_corner(
        chart.series.iter().flat_map(|s| s.points.iter().copied()),
        (x0, x1, y0, y1),
    );
    c.configure_series_labels()
        .position(corner)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT_FAMILY, 15))
        .draw()
        .map_err(|e| err(&e))?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_loads() {
        assert!(
            plotters::style::register_font("reckon-test", FontStyle::Normal, EMBEDDED_FONT).is_ok()
        );
    }

    #[test]
    fn tick_labels_have_no_negative_zero() {
        assert_eq!(tick_label(-0.000_01, 2.0), "0");
        assert_eq!(tick_label(-0.0, 2.0), "0");
        assert_eq!(tick_label(0.4, 2.0), "0.4");
        assert_eq!(tick_label(-0.5, 2.0), "-0.5");
        assert_eq!(tick_label(0.05, 0.5), "0.05");
        assert_eq!(tick_label(12.0, 150.0), "12");
        // A span of 0.1 mm still shows its ticks apart.
        assert_eq!(tick_label(2e-5, 1e-4), "0.00002");
    }

    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        let area = (0.0, 10.0, 0.0, 1.0);
        // A line rising from lower left to upper right leaves the other two corners.
        let rising = (0..=100).map(|i| (f64::from(i) * 0.1, f64::from(i) * 0.01));
        assert!(matches!(
            emptiest_corner(rising, area),
            SeriesLabelPosition::UpperLeft
        ));
        // A curve along the top: a lower corner.
        let top = (0..=100).map(|i| (f64::from(i) * 0.1, 0.9));
        assert!(matches!(
            emptiest_corner(top, area),
            SeriesLabelPosition::LowerLeft
        ));
        // High on the left and low on the right: upper right is free.
        let falling = (0..=100).map(|i| (f64::from(i) * 0.1, 1.0 - f64::from(i) * 0.01));
        assert!(matches!(
            emptiest_corner(falling, area),
            SeriesLabelPosition::UpperRight
        ));
    }

    #[test]
    fn draws_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let chart = Chart {
            title: "position".into(),
            x_label: "t [s]",
            y_label: "x [m]",
            series: vec![
                Series {
                    label: "estimate",
                    points: (0..100)
                        .map(|i| (f64::from(i) * 0.1, (f64::from(i) * 0.1).sin()))
                        .collect(),
                    color: AXIS_COLORS[0],
                    dashed: false,
                },
                Series {
                    label: "truth",
                    points: vec![(0.0, 0.0), (10.0, 0.0)],
                    color: TRUTH_COLOR,
                    dashed: true,
                },
            ],
            equal_axes: true,
        };
        draw(&chart, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let empty = Chart {
            series: vec![],
            ..chart
        };
        assert!(
            draw(&empty, &path)
                .unwrap_err()
                .to_string()
                .contains("nothing to plot")
        );
    }
}
