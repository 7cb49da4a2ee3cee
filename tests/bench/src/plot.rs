//! The benchmark reports' charts, drawn with plotters into SVG: its SVG backend leaves the text
//! to the viewer, so no font files are needed. Two kinds: log–log panels of series (each axis
//! named with its unit) and horizontal bars.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One line of a chart.
pub struct Series {
    /// Its name in the legend.
    pub label: String,
    /// (x, y) points; those not positive and finite cannot sit on log axes and are left out.
    pub points: Vec<(f64, f64)>,
}

/// One log–log panel: its title, the axes' names with units, the series.
pub struct Panel {
    /// Above the panel.
    pub title: String,
    /// The x axis, with its unit.
    pub x: String,
    /// The y axis, with its unit.
    pub y: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// Line colours, in series order (colour-blind safe: Okabe and Ito's palette).
const COLOURS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// A number as an axis or bar label: few digits, no trailing zeros.
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A log axis's label: 1, 2 and 5 times a power of ten; the other ticks unlabelled.
fn log_label(v: f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|m| (mantissa - m).abs() < 1e-6)
    {
        number(v)
    } else {
        String::new()
    }
}

/// A measured value as a bar's label: up to three decimals, or three significant digits in
/// exponent form for very large or small values.
pub fn value(v: f64) -> String {
    if v != 0.0 && !(1e-2..1e4).contains(&v.abs()) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

/// The range of positive, finite values, widened by a fifth of a decade each way and down to a
/// power of ten.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi == 0.0 {
        return (0.1, 10.0);
    }
    // The lower end at a power of ten: plotters labels a log axis from the first power of ten
    // in its range (a hair below it, so that rounding keeps it in).
    let pad = 10f64.powf(0.2);
    let (lo, hi) = if lo == hi {
        (lo / 10.0, hi * 10.0)
    } else {
        (lo / pad, hi * pad)
    };
    (10f64.powf(lo.log10().floor()) * 0.999, hi)
}

/// One panel; each series coloured by its name's place in `labels`.
fn panel(area: &DrawingArea<SVGBackend, Shift>, p: &Panel, labels: &[&str]) -> anyhow::Result<()> {
    let points = |s: &Series| -> Vec<(f64, f64)> {
        s.points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
            .collect()
    };
    let (x0, x1) = log_range(p.series.iter().flat_map(&points).map(|q| q.0));
    let (y0, y1) = log_range(p.series.iter().flat_map(&points).map(|q| q.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(p.x.as_str())
        .y_desc(p.y.as_str())
        .x_labels(12)
        .y_labels(12)
        .x_label_formatter(&|v| log_label(*v))
        .y_label_formatter(&|v| log_label(*v))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    for s in &p.series {
        let i = labels.iter().position(|l| *l == s.label).unwrap_or(0);
        let colour = COLOURS[i % COLOURS.len()];
        let pts = points(s);
        chart.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?;
        chart.draw_series(pts.into_iter().map(|q| Circle::new(q, 3, colour.filled())))?;
    }
    Ok(())
}

/// The series' names under the panels, each beside a stroke of its colour.
fn legend(area: &DrawingArea<SVGBackend, Shift>, labels: &[&str]) -> anyhow::Result<()> {
    let mut x = 80;
    for (i, label) in labels.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        area.draw(&PathElement::new(
            vec![(x, 14), (x + 26, 14)],
            colour.stroke_width(3),
        ))?;
        area.draw(&Text::new(
            label.to_string(),
            (x + 32, 7),
            ("sans-serif", 14),
        ))?;
        x += 60 + 8 * label.chars().count() as i32;
    }
    Ok(())
}

/// Log–log panels side by side under `title`, as an SVG file at `path`.
pub fn save_panels(path: &Path, title: &str, panels: &[Panel]) -> anyhow::Result<()> {
    let width = (470 * panels.len() as u32).max(720);
    let root = SVGBackend::new(path, (width, 510)).into_drawing_area();
    root.fill(&WHITE)?;
    let titled = root.titled(title, ("sans-serif", 22))?;
    let (charts, below) = titled.split_vertically(445);
    // A series name has one colour in every panel, and the legend under them names it once.
    let mut labels: Vec<&str> = Vec::new();
    for s in panels.iter().flat_map(|p| &p.series) {
        if !labels.contains(&s.label.as_str()) {
            labels.push(&s.label);
        }
    }
    for (area, p) in charts.split_evenly((1, panels.len())).iter().zip(panels) {
        panel(area, p, &labels)?;
    }
    legend(&below, &labels)?;
    root.present()?;
    Ok(())
}

/// Horizontal bars (label, value in `unit`) under `title`, as an SVG file at `path`; each bar
/// ends in its value.
pub fn save_bars(
    path: &Path,
    title: &str,
    unit: &str,
    items: &[(String, f64)],
) -> anyhow::Result<()> {
    let height = 110 + 34 * items.len() as u32;
    let root = SVGBackend::new(path, (960, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let max = items.iter().map(|i| i.1).fold(0.0f64, f64::max).max(1e-12);
    let n = items.len() as i32;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(300)
        .build_cartesian_2d(0.0..max * 1.18, (0..n - 1).into_segmented())?;
    let labels: Vec<String> = items.iter().map(|i| i.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_desc(unit)
        .x_label_formatter(&|v| number(*v))
        .y_label_formatter(&|v| match v {
            SegmentValue::CenterOf(k) => labels
                .get((n - 1 - *k) as usize)
                .cloned()
                .unwrap_or_default(),
            _ => String::new(),
        })
        .y_labels(items.len().max(1))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    // The first item on top.
    chart.draw_series(items.iter().enumerate().map(|(i, (_, v))| {
        let k = n - 1 - i as i32;
        let mut bar = Rectangle::new(
            [
                (0.0, SegmentValue::Exact(k)),
                (*v, SegmentValue::Exact(k + 1)),
            ],
            COLOURS[0].mix(0.8).filled(),
        );
        bar.set_margin(5, 5, 0, 0);
        bar
    }))?;
    chart.draw_series(items.iter().enumerate().map(|(i, (_, v))| {
        let k = n - 1 - i as i32;
        Text::new(
            format!(" {}", value(*v)),
            (*v, SegmentValue::CenterOf(k)),
            ("sans-serif", 13).into_font().color(&BLACK),
        )
    }))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_written() {
        assert_eq!(number(0.5), "0.5");
        assert_eq!(number(12.0), "12");
        assert_eq!(number(2500.0), "2500");
        assert_eq!(number(1e5), "1e5");
        assert_eq!(number(1e6), "1e6");
        assert_eq!(number(0.0), "0");
        assert_eq!(log_label(0.5), "0.5");
        assert_eq!(log_label(20.0), "20");
        assert_eq!(log_label(0.3), "");
        assert_eq!(value(1.5345e6), "1.53e6");
        assert_eq!(value(63.851), "63.851");
    }

    #[test]
    fn charts_are_svg_with_their_labels() {
        let dir = std::env::temp_dir().join(format!("relexport-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let series = vec![Series {
            label: "sphere".into(),
            points: vec![(1.0, 2.0), (10.0, 20.0), (100.0, 0.0)],
        }];
        let path = dir.join("p.svg");
        save_panels(
            &path,
            "A TITLE",
            &[Panel {
                title: "frame time".into(),
                x: "tolerance (px)".into(),
                y: "time (ms)".into(),
                series,
            }],
        )
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        for text in ["<svg", "A TITLE", "tolerance (px)", "time (ms)", "sphere"] {
            assert!(svg.contains(text), "{text} missing");
        }
        let bars = dir.join("b.svg");
        save_bars(
            &bars,
            "costs",
            "ns per vertex",
            &[("solve".into(), 3.0), ("colour".into(), 9.5)],
        )
        .unwrap();
        let svg = std::fs::read_to_string(&bars).unwrap();
        for text in ["costs", "ns per vertex", "solve", "colour", "9.5"] {
            assert!(svg.contains(text), "{text} missing");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
