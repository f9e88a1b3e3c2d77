//! PNG charts of the xtask reports (plotters, bitmap backend; text in the DejaVu Sans font of
//! `assets/fonts`, registered at run time so that no system font library is needed).

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// The series colours (matplotlib's "tab10" order).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// The charts' coordinate system: f64 on both axes.
type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the legend (white box, black border) at `position` in `font_size` points and writes
/// the file.
fn legend_and_write<'a, 'b: 'a>(
    mut chart: Chart<'a, 'b>,
    root: &DrawingArea<BitMapBackend<'b>, Shift>,
    position: SeriesLabelPosition,
    font_size: u32,
    path: &Path,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE)
        .border_style(BLACK)
        .label_font(("sans-serif", font_size))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Registers the bundled font as plotters' "sans-serif".
fn register_font() -> Result<(), String> {
    let bytes = std::fs::read(crate::root().join("assets/fonts/DejaVuSans.ttf")).map_err(|e| format!("font: {e}"))?;
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).map_err(|_| "font: not a usable TrueType font".to_string())
}

/// A grouped bar chart: one group per label, one bar per series in each group.
pub fn grouped_bars(path: &Path, title: &str, y_label: &str, groups: &[String], series: &[(&str, Vec<f64>)]) -> Result<(), String> {
    register_font()?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let top = series.iter().flat_map(|(_, v)| v.iter().copied()).fold(0.0, f64::max) * 1.15;
    let n = groups.len();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(70)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n as f64, 0.0..top.max(1e-9))
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .light_line_style(WHITE)
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    let colours = &PALETTE[..];
    let width = 0.8 / series.len() as f64;
    for (s, (name, values)) in series.iter().enumerate() {
        let colour = colours[s % colours.len()];
        chart
            .draw_series(values.iter().enumerate().map(|(g, v)| {
                let x0 = g as f64 + 0.1 + s as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width * 0.95, *v)], colour.filled())
            }))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
    }
    // Group labels under the axis, one line of text per line of the label, centred.
    for (g, label) in groups.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(g as f64 + 0.5, 0.0));
        for (k, line) in label.lines().enumerate() {
            let style = TextStyle::from(("sans-serif", 15).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
            root.draw(&Text::new(line.to_string(), (px, py + 8 + 20 * k as i32), style)).map_err(err)?;
        }
    }
    legend_and_write(chart, &root, SeriesLabelPosition::UpperLeft, 16, path)
}

/// A scatter chart with one labelled marker per point: `(label, x, y)`.
pub fn labelled_scatter(path: &Path, title: &str, x_label: &str, y_label: &str, points: &[(String, f64, f64)]) -> Result<(), String> {
    register_font()?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (1000, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let x_max = points.iter().map(|p| p.1).fold(0.0, f64::max) * 1.25;
    let y_max = points.iter().map(|p| p.2).fold(0.0, f64::max) * 1.2;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max.max(1e-9), 0.0..y_max.max(1e-9))
        .map_err(err)?;
    chart.configure_mesh().light_line_style(WHITE).x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 16)).draw().map_err(err)?;
    let colours = &PALETTE;
    for (k, (label, x, y)) in points.iter().enumerate() {
        let c = colours[k % colours.len()];
        chart
            .draw_series(std::iter::once(Circle::new((*x, *y), 7, c.filled())))
            .map_err(err)?
            .label(label.clone())
            .legend(move |(a, b)| Circle::new((a + 7, b), 6, c.filled()));
        chart.draw_series(std::iter::once(Text::new(label.clone(), (*x, *y), ("sans-serif", 14).into_font()))).map_err(err)?;
    }
    legend_and_write(chart, &root, SeriesLabelPosition::LowerRight, 15, path)
}

/// Lines `(label, points)` and marker-only data sets `(label, points)` on one chart.
pub fn lines_and_markers(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[(String, Vec<(f64, f64)>)],
    markers: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    register_font()?;
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (1000, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let all = lines.iter().chain(markers).flat_map(|(_, v)| v.iter().copied());
    let (x_max, y_max) = all.fold((0.0f64, 0.0f64), |m, p| (m.0.max(p.0), m.1.max(p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max * 1.05, 0.0..y_max * 1.1)
        .map_err(err)?;
    chart.configure_mesh().light_line_style(WHITE).x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 16)).draw().map_err(err)?;
    let colours = &PALETTE[..5];
    for (k, (label, pts)) in lines.iter().enumerate() {
        let c = colours[k % colours.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(err)?
            .label(label.clone())
            .legend(move |(a, b)| PathElement::new([(a, b), (a + 18, b)], c.stroke_width(2)));
    }
    for (k, (label, pts)) in markers.iter().enumerate() {
        let c = if k == 0 { BLACK } else { RGBColor(120, 120, 120) };
        if k == 0 {
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 5, c.filled())))
                .map_err(err)?
                .label(label.clone())
                .legend(move |(a, b)| Circle::new((a + 8, b), 5, c.filled()));
        } else {
            chart
                .draw_series(pts.iter().map(|p| TriangleMarker::new(*p, 6, c.filled())))
                .map_err(err)?
                .label(label.clone())
                .legend(move |(a, b)| TriangleMarker::new((a + 8, b), 6, c.filled()));
        }
    }
    legend_and_write(chart, &root, SeriesLabelPosition::UpperLeft, 15, path)
}
