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
    c.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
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
    c.configure_series_labels()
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
