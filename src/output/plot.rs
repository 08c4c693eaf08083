//! SVG and PNG plots with plotters (the font is shipped: assets/fonts/DejaVuSans.ttf, free
//! licence). Line and scatter plots are PNG when their path ends in `.png`, else SVG.

use super::OutputError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the shipped font for plotters (once per process); every plot calls it first.
pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// A plotting error of the file `path`.
pub(crate) fn err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Plot {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// A line plot of several series against a common x axis.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), OutputError> {
    xy_plot(path, title, (x_label, y_label), series, &[])
}

/// A scatter plot: each series of `points` drawn as markers in its own colour (a legend entry
/// each), over optional `lines` (limits, fronts) drawn as lines after them in the palette.
pub fn scatter_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[Series],
    lines: &[Series],
) -> Result<(), OutputError> {
    xy_plot(path, title, (x_label, y_label), lines, points)
}

fn xy_plot(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    lines: &[Series],
    markers: &[Series],
) -> Result<(), OutputError> {
    register_font();
    let size = (900, 540);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        xy_draw(root, title, labels, lines, markers).map_err(|e| err(path, e))
    } else {
        let root = SVGBackend::new(path, size).into_drawing_area();
        xy_draw(root, title, labels, lines, markers).map_err(|e| err(path, e))
    }
}

/// Draws [`xy_plot`] on any plotters backend; errors as text.
fn xy_draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    (x_label, y_label): (&str, &str),
    lines: &[Series],
    markers: &[Series],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let all = || markers.iter().chain(lines).flat_map(|s| s.points.iter());
    let (x0, x1) = range(all().map(|p| p.0));
    let (y0, y1) = range(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(e)?;
    for (i, s) in markers.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(
                s.points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .map(|&p| Circle::new(p, 4, color.filled())),
            )
            .map_err(e)?
            .label(s.label.clone())
            .legend(move |(x, y)| Circle::new((x + 9, y), 4, color.filled()));
    }
    for (i, s) in lines.iter().enumerate() {
        let color = Palette99::pick(markers.len() + i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    if lines.len() + markers.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)
}

/// A journal orbit (µm) inside the clearance circle.
pub fn orbit_plot(
    path: &Path,
    title: &str,
    orbit_um: &[(f64, f64)],
    clearance_um: f64,
) -> Result<(), OutputError> {
    register_font();
    let root = SVGBackend::new(path, (640, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let r = 1.1 * clearance_um;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("e_x (µm)")
        .y_desc("e_y (µm)")
        .draw()
        .map_err(|e| err(path, e))?;
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|i| {
            let a = (i as f64).to_radians();
            (clearance_um * a.cos(), clearance_um * a.sin())
        })
        .collect();
    chart
        .draw_series(LineSeries::new(circle, BLACK.mix(0.5)))
        .map_err(|e| err(path, e))?
        .label("clearance circle")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.5)));
    let mut closed = orbit_um.to_vec();
    if let Some(&f) = orbit_um.first() {
        closed.push(f);
    }
    chart
        .draw_series(LineSeries::new(closed, BLUE.stroke_width(2)))
        .map_err(|e| err(path, e))?
        .label("journal centre")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_and_svg_of_the_same_plot() {
        // A .png path gives a PNG file (its signature), any other an SVG with the labels as
        // text; both are non-trivial images.
        let d = std::env::temp_dir().join(format!("lubeopt-plot-png-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let s = [Series {
            label: "a".into(),
            points: (0..20).map(|i| (i as f64, (i as f64).sin())).collect(),
        }];
        for f in ["p.png", "p.svg"] {
            line_plot(&d.join(f), "title", "x (m)", "y (N)", &s).unwrap();
        }
        let png = std::fs::read(d.join("p.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert!(png.len() > 2000, "{} bytes", png.len());
        let svg = std::fs::read_to_string(d.join("p.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("x (m)"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
