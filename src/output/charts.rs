//! Log–log charts of the studies (`tradeoff.svg`, the stability maps): series of points,
//! optionally joined, each point optionally labelled.
//!
//! Same convention as `plots.rs` (plotters without a font engine): the SVG carries all the
//! text, with each labelled point's `tag` and `label` beside it ("3: DEM dt 4e-5 s"); the PNG
//! has the same axes, grid, lines and points, and draws only each point's `tag` (digits) in a
//! built-in 3 × 5 pixel font, so a PNG point is still identified (the tag is the row index of
//! the study's CSV). Points with a non-positive or non-finite coordinate cannot sit on log axes
//! and are left out (the CSV keeps them). A plotting error only warns.

use super::plots::guarded;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

const SIZE: (u32, u32) = (900, 700);

/// One point of a chart.
#[derive(Clone, Debug, Default)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    /// Digits drawn next to the point in both files (empty: none).
    pub tag: String,
    /// Text next to the point in the SVG only (empty: none).
    pub label: String,
}

/// A series: its points, in order, joined by a line or not.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Legend text (SVG; empty: no legend entry).
    pub name: String,
    pub points: Vec<Point>,
    pub line: bool,
}

/// A log–log chart.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub series: Vec<Series>,
    /// Vertical marker lines at these x (dashed grey), with a label in the SVG.
    pub x_marks: Vec<(f64, String)>,
}

/// Writes `<stem>.svg` and `<stem>.png` into `out_dir` (warns on failure).
pub fn loglog(chart: &Chart, out_dir: &Path, stem: &str) {
    let svg = out_dir.join(format!("{stem}.svg"));
    guarded(&svg, |tmp| {
        let root = SVGBackend::new(tmp, SIZE).into_drawing_area();
        draw(&root, chart, true)?;
        root.present().map_err(|e| e.to_string())
    });
    let png = out_dir.join(format!("{stem}.png"));
    guarded(&png, |tmp| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        draw(&root, chart, false)?;
        root.present().map_err(|e| e.to_string())
    });
}

fn plottable(p: &Point) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.x > 0.0 && p.y > 0.0
}

/// A log range covering `vals` with a factor 1.6 of padding (a decade when there are none).
fn log_range(vals: impl Iterator<Item = f64>) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return 0.1..1.0;
    }
    (lo / 1.6)..(hi * 1.6)
}

/// Colours of the series (distinct, readable on white).
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// 3 × 5 pixel digits, one row per byte (bits 2..0 = left..right).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

/// Draws the digits of `tag` with their top-left corner at `at`, `px` pixels per font pixel.
fn draw_digits<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    tag: &str,
    at: (i32, i32),
    px: i32,
    color: RGBColor,
) -> Result<(), String> {
    let mut x0 = at.0;
    for c in tag.chars() {
        if let Some(d) = c.to_digit(10) {
            for (row, bits) in DIGITS[d as usize].iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        let x = x0 + col * px;
                        let y = at.1 + row as i32 * px;
                        root.draw(&Rectangle::new([(x, y), (x + px, y + px)], color.filled()))
                            .map_err(|e| e.to_string())?;
                    }
                }
            }
        }
        x0 += 4 * px;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart,
    text: bool,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let pts = || {
        c.series
            .iter()
            .flat_map(|s| s.points.iter().filter(|p| plottable(p)))
    };
    let xr = log_range(pts().map(|p| p.x).chain(c.x_marks.iter().map(|m| m.0)));
    let yr = log_range(pts().map(|p| p.y));
    let mut b = ChartBuilder::on(root);
    b.margin(20);
    if text {
        b.caption(&c.title, ("sans-serif", 17))
            .x_label_area_size(45)
            .y_label_area_size(75);
    } else {
        b.x_label_area_size(10).y_label_area_size(10);
    }
    let mut chart = b
        .build_cartesian_2d(xr.clone().log_scale(), yr.clone().log_scale())
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc(c.x_name.as_str())
            .y_desc(c.y_name.as_str())
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"));
    } else {
        mesh.label_style(("sans-serif", 12).into_font().color(&TRANSPARENT));
    }
    mesh.draw().map_err(err)?;
    for (x, label) in &c.x_marks {
        if !(x.is_finite() && *x > 0.0) {
            continue;
        }
        let seg = vec![(*x, yr.start), (*x, yr.end)];
        chart
            .draw_series(DashedLineSeries::new(
                seg,
                8,
                6,
                RGBColor(120, 120, 120).into(),
            ))
            .map_err(err)?;
        if text && !label.is_empty() {
            chart
                .draw_series(std::iter::once(Text::new(
                    label.clone(),
                    (*x, yr.end / 1.25),
                    ("sans-serif", 13).into_font(),
                )))
                .map_err(err)?;
        }
    }
    for (k, s) in c.series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let ps: Vec<&Point> = s.points.iter().filter(|p| plottable(p)).collect();
        if s.line && ps.len() > 1 {
            let line = chart
                .draw_series(LineSeries::new(
                    ps.iter().map(|p| (p.x, p.y)),
                    color.stroke_width(2),
                ))
                .map_err(err)?;
            if text && !s.name.is_empty() {
                line.label(s.name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        } else if text && !s.name.is_empty() {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?
                .label(s.name.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        }
        chart
            .draw_series(
                ps.iter()
                    .map(|p| Circle::new((p.x, p.y), 5, color.filled())),
            )
            .map_err(err)?;
        for p in &ps {
            let (px, py) = chart.backend_coord(&(p.x, p.y));
            if text {
                let t = match (p.tag.is_empty(), p.label.is_empty()) {
                    (true, true) => continue,
                    (false, true) => p.tag.clone(),
                    (true, false) => p.label.clone(),
                    (false, false) => format!("{}: {}", p.tag, p.label),
                };
                // Left of the point when it would run off the right edge (≈ 7 px a char).
                let w = 7 * t.chars().count() as i32;
                let x = if px + 8 + w > SIZE.0 as i32 {
                    px - 8 - w
                } else {
                    px + 8
                };
                root.draw(&Text::new(
                    t,
                    (x.max(0), py - 16),
                    ("sans-serif", 13).into_font(),
                ))
                .map_err(err)?;
            } else if !p.tag.is_empty() {
                draw_digits(root, &p.tag, (px + 8, py - 18), 3, BLACK)?;
            }
        }
    }
    if text && c.series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_svg_text_and_png_digits() {
        let dir = tempfile::tempdir().unwrap();
        let chart = Chart {
            title: "error vs cost".into(),
            x_name: "wall s per sim s".into(),
            y_name: "|rel. error|".into(),
            series: vec![Series {
                name: "rungs".into(),
                points: vec![
                    Point {
                        x: 10.0,
                        y: 0.01,
                        tag: "1".into(),
                        label: "DEM dt 2e-5".into(),
                    },
                    Point {
                        x: 0.0,
                        y: 0.5,
                        tag: "2".into(),
                        label: "not on log axes".into(),
                    },
                ],
                line: false,
            }],
            x_marks: vec![(100.0, "reference".into())],
        };
        loglog(&chart, dir.path(), "c");
        let svg = std::fs::read_to_string(dir.path().join("c.svg")).unwrap();
        assert!(svg.contains("1: DEM dt 2e-5") && svg.contains("reference"));
        // A point at x = 0 has no place on a log axis: it is left out, not drawn at an edge.
        assert!(!svg.contains("not on log axes"));
        let png = std::fs::read(dir.path().join("c.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
