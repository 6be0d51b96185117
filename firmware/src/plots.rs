//! The lab's figures, drawn with plotters as PNG files: position per axis against time, the
//! trajectory in the plane, and the error against the distance travelled.
//!
//! Text needs a TrueType font: the first of `$RECKON_FONT` and the usual `DejaVu`, `Liberation`
//! and `Noto` paths that exists is used (`sudo apt-get install fonts-dejavu-core` if none).

use std::path::{Path, PathBuf};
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

const FONT_PATHS: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/usr/share/fonts/noto/NotoSans-Regular.ttf",
];

/// Registers a system font for plotters once; the path used, or an error saying what to
/// install.
///
/// # Errors
/// No font was found.
pub fn ensure_font() -> anyhow::Result<PathBuf> {
    static FONT: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let candidates = std::env::var_os("RECKON_FONT")
            .map(PathBuf::from)
            .into_iter()
            .chain(FONT_PATHS.iter().map(PathBuf::from));
        for p in candidates {
            if let Ok(bytes) = std::fs::read(&p) {
                // plotters keeps fonts for the life of the process.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(p);
                }
            }
        }
        Err(
            "no TrueType font found for the plots (install fonts-dejavu-core, or set \
             RECKON_FONT to a .ttf file)"
                .to_owned(),
        )
    })
    .clone()
    .map_err(|e| anyhow::anyhow!(e))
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
/// No font, no finite point, or the file cannot be written.
pub fn draw(chart: &Chart<'_>, path: &Path) -> anyhow::Result<()> {
    ensure_font()?;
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
        .caption(&chart.title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    c.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .label_style(("sans-serif", 15))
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
        let color = s.color;
        drawn
            .label(s.label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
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
    fn draws_a_png() {
        if ensure_font().is_err() {
            eprintln!("no font on this machine: skipping the drawing itself");
            return;
        }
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
