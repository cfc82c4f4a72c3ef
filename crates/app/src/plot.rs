//! Line charts as PNG files, drawn with plotters into a pixel buffer (the font is embedded, so
//! no system font is needed) and encoded with `image`.

use std::path::Path;

use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;

/// The embedded font (DejaVu Sans; its licence is in assets/fonts).
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// One line of a chart.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Draw as a dashed reference line.
    pub dashed: bool,
}

/// One panel: title, axis labels, axis ranges and its lines.
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub series: Vec<Series>,
}

const COLOURS: [RGBColor; 6] = [RGBColor(200, 60, 40), RGBColor(230, 150, 20), RGBColor(30, 110, 200), RGBColor(40, 150, 80), RGBColor(120, 70, 170), RGBColor(90, 90, 90)];

fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draws the panels side by side into a PNG of `width` x `height` pixels.
pub fn write_png(path: &Path, width: u32, height: u32, panels: &[Panel]) -> Result<()> {
    register();
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("drawing: {e}"))?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (area, p) in areas.iter().zip(panels) {
            draw_panel(area, p).map_err(|e| anyhow!("drawing {}: {e}", p.title))?;
        }
        root.present().map_err(|e| anyhow!("drawing: {e}"))?;
    }
    let img = image::RgbImage::from_raw(width, height, buf).ok_or_else(|| anyhow!("bad image buffer"))?;
    img.save(path).with_context(|| format!("{}: cannot write the PNG", path.display()))
}

/// The corner of the panel where the fewest of its points lie (a third of each range from it),
/// for the legend; lower left where they tie, so that the legend covers no line where it can.
fn legend_corner(p: &Panel) -> SeriesLabelPosition {
    let (x0, x1, y0, y1) = (p.x_range.0, p.x_range.1, p.y_range.0, p.y_range.1);
    let (wx, wy) = ((x1 - x0) / 3.0, (y1 - y0) / 3.0);
    let corners = [
        (SeriesLabelPosition::LowerLeft, x0, y0),
        (SeriesLabelPosition::UpperLeft, x0, y1 - wy),
        (SeriesLabelPosition::LowerRight, x1 - wx, y0),
        (SeriesLabelPosition::UpperRight, x1 - wx, y1 - wy),
    ];
    let count = |cx: f64, cy: f64| p.series.iter().flat_map(|s| &s.points).filter(|&&(x, y)| x >= cx && x <= cx + wx && y >= cy && y <= cy + wy).count();
    let mut best = (usize::MAX, SeriesLabelPosition::LowerLeft);
    for (pos, cx, cy) in corners {
        let n = count(cx, cy);
        if n < best.0 {
            best = (n, pos);
        }
    }
    best.1
}

/// Series of at most this many points get a marker at each point.
const MARKED_POINTS: usize = 32;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, plotters::coord::Shift>, p: &Panel) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(58)
        .build_cartesian_2d(p.x_range.0..p.x_range.1, p.y_range.0..p.y_range.1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (k, s) in p.series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let style = ShapeStyle { color: colour.to_rgba(), filled: false, stroke_width: 2 };
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
        } else {
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour));
        }
        // a short series (a sweep of a few settings, or a single point, which a line alone
        // does not draw) marks its points; a dashed reference line does not
        if !s.dashed && s.points.len() <= MARKED_POINTS {
            chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
        }
    }
    chart
        .configure_series_labels()
        .position(legend_corner(p))
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// A grouped bar chart: one group of bars per category, one bar per series; an optional dashed
/// horizontal reference line `(value, label)`.
#[allow(clippy::too_many_arguments)] // a chart: its file, size, labels, data and reference line
pub fn write_bars(path: &Path, width: u32, height: u32, title: &str, y_label: &str, categories: &[String], groups: &[(String, Vec<f64>)], reference: Option<(f64, &str)>) -> Result<()> {
    register();
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("drawing: {e}"))?;
        // headroom above the tallest bar for the legend (upper left), which covered it at 1.15
        let y_max = groups.iter().flat_map(|g| g.1.iter().copied()).chain(reference.map(|r| r.0)).fold(1.0f64, |a, b| if b.is_finite() { a.max(b) } else { a }) * 1.45;
        let y_min = groups.iter().flat_map(|g| g.1.iter().copied()).fold(0.0f64, |a, b| if b.is_finite() { a.min(b) } else { a }) * 1.15;
        let n = categories.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(60)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5f64..n - 0.5, y_min..y_max)
            .map_err(|e| anyhow!("drawing: {e}"))?;
        let cats = categories.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(categories.len())
            .x_label_formatter(&move |x| {
                let k = x.round();
                if (x - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < cats.len() {
                    cats[k as usize].clone()
                } else {
                    String::new()
                }
            })
            .y_desc(y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| anyhow!("drawing: {e}"))?;
        let width_each = 0.8 / groups.len().max(1) as f64;
        for (g, (label, values)) in groups.iter().enumerate() {
            let colour = COLOURS[g % COLOURS.len()];
            let bars: Vec<Rectangle<(f64, f64)>> = values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(c, &v)| {
                    let x0 = c as f64 - 0.4 + g as f64 * width_each;
                    Rectangle::new([(x0, 0.0), (x0 + width_each * 0.9, v)], colour.filled())
                })
                .collect();
            chart
                .draw_series(bars)
                .map_err(|e| anyhow!("drawing: {e}"))?
                .label(label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled()));
        }
        if let Some((v, label)) = reference {
            chart
                .draw_series(DashedLineSeries::new(vec![(-0.5, v), (n - 0.5, v)], 6, 4, ShapeStyle { color: BLACK.to_rgba(), filled: false, stroke_width: 1 }))
                .map_err(|e| anyhow!("drawing: {e}"))?
                .label(label)
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| anyhow!("drawing: {e}"))?;
        root.present().map_err(|e| anyhow!("drawing: {e}"))?;
    }
    let img = image::RgbImage::from_raw(width, height, buf).ok_or_else(|| anyhow!("bad image buffer"))?;
    img.save(path).with_context(|| format!("{}: cannot write the PNG", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel(points: Vec<(f64, f64)>) -> Panel {
        let series = vec![Series { label: "a".into(), points, dashed: false }];
        Panel { title: String::new(), x_label: String::new(), y_label: String::new(), x_range: (0.0, 1.0), y_range: (0.0, 1.0), series }
    }

    #[test]
    fn the_legend_goes_to_the_emptiest_corner() {
        let rising: Vec<_> = (0..=20).map(|k| (k as f64 / 20.0, k as f64 / 20.0)).collect();
        let falling: Vec<_> = (0..=20).map(|k| (k as f64 / 20.0, 1.0 - k as f64 / 20.0)).collect();
        assert!(matches!(legend_corner(&panel(rising)), SeriesLabelPosition::UpperLeft));
        assert!(matches!(legend_corner(&panel(falling)), SeriesLabelPosition::LowerLeft));
        // nothing anywhere: lower left, as before
        assert!(matches!(legend_corner(&panel(Vec::new())), SeriesLabelPosition::LowerLeft));
    }
}
