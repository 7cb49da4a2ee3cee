//! Small PNG charts for the benchmark reports: log–log line panels with a built-in 3×5 pixel
//! font (digits, upper-case letters and a few signs), so no font files are needed.

use image::{Rgb, RgbImage};

/// 3×5 glyphs, one row per entry, the three low bits left to right.
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [7, 4, 4, 4, 7],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [7, 4, 5, 5, 7],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 7],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [7, 5, 5, 5, 7],
        'P' => [7, 5, 7, 4, 4],
        'Q' => [7, 5, 5, 7, 1],
        'R' => [6, 5, 6, 5, 5],
        'S' => [7, 4, 7, 1, 7],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '/' => [1, 1, 2, 4, 4],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        ':' => [0, 2, 0, 2, 0],
        '%' => [5, 1, 2, 4, 5],
        '_' => [0, 0, 0, 0, 7],
        _ => [0; 5],
    }
}

/// A white canvas to draw charts on.
pub struct Canvas {
    /// The picture.
    pub image: RgbImage,
}

const INK: Rgb<u8> = Rgb([40, 40, 40]);
const GRID: Rgb<u8> = Rgb([220, 220, 220]);

/// Line colours for series.
pub const PALETTE: [Rgb<u8>; 6] = [
    Rgb([31, 119, 180]),
    Rgb([214, 39, 40]),
    Rgb([44, 160, 44]),
    Rgb([148, 103, 189]),
    Rgb([255, 127, 14]),
    Rgb([23, 190, 207]),
];

impl Canvas {
    /// A blank canvas.
    pub fn new(width: u32, height: u32) -> Canvas {
        Canvas {
            image: RgbImage::from_pixel(width, height, Rgb([255, 255, 255])),
        }
    }

    fn put(&mut self, x: i64, y: i64, c: Rgb<u8>) {
        if x >= 0 && y >= 0 && (x as u32) < self.image.width() && (y as u32) < self.image.height() {
            self.image.put_pixel(x as u32, y as u32, c);
        }
    }

    /// A filled rectangle.
    pub fn rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb<u8>) {
        for j in y..y + h {
            for i in x..x + w {
                self.put(i, j, c);
            }
        }
    }

    /// A line (Bresenham), `width` pixels thick.
    pub fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: Rgb<u8>, width: i64) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.rect(x - width / 2, y - width / 2, width, width, c);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Text at (x, y) (top-left), glyphs `scale` pixels per font pixel.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb<u8>) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        self.rect(
                            x + (k as i64 * 4 + col) * scale,
                            y + row as i64 * scale,
                            scale,
                            scale,
                            c,
                        );
                    }
                }
            }
        }
    }

    /// Width in pixels of `s` at `scale`.
    pub fn text_width(s: &str, scale: i64) -> i64 {
        (s.chars().count() as i64 * 4 - 1) * scale
    }
}

/// A decade label: 0.01, 0.1, 1, 10, 100, 1K, 10K, ... 1E9.
fn decade_label(k: i32) -> String {
    match k {
        i32::MIN..=-1 => format!("0.{}1", "0".repeat((-k - 1) as usize)),
        0..=2 => format!("{}", 10i64.pow(k as u32)),
        3..=5 => format!("{}K", 10i64.pow((k - 3) as u32)),
        6..=8 => format!("{}M", 10i64.pow((k - 6) as u32)),
        _ => format!("1E{k}"),
    }
}

/// One series of a panel: a label, and (x, y) points with x, y > 0.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points, drawn in order.
    pub points: Vec<(f64, f64)>,
}

/// Draws a log–log panel into the rectangle (x, y, w, h) of the canvas.
pub fn log_log_panel(
    canvas: &mut Canvas,
    (x, y, w, h): (i64, i64, i64, i64),
    title: &str,
    x_label: &str,
    series: &[Series],
) {
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(a, b)| *a > 0.0 && *b > 0.0 && a.is_finite() && b.is_finite())
        .collect();
    canvas.text(x + 30, y, title, 2, INK);
    let (px, py, pw, ph) = (x + 40, y + 20, w - 50, h - 50);
    if pts.is_empty() {
        return;
    }
    let lx: Vec<f64> = pts.iter().map(|p| p.0.log10()).collect();
    let ly: Vec<f64> = pts.iter().map(|p| p.1.log10()).collect();
    let (x0, x1) = (
        lx.iter().cloned().fold(f64::INFINITY, f64::min).floor(),
        lx.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil(),
    );
    let (y0, y1) = (
        ly.iter().cloned().fold(f64::INFINITY, f64::min).floor(),
        ly.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil(),
    );
    let (x1, y1) = (x1.max(x0 + 1.0), y1.max(y0 + 1.0));
    let to_px = |a: f64, b: f64| {
        (
            px + ((a.log10() - x0) / (x1 - x0) * pw as f64).round() as i64,
            py + ph - ((b.log10() - y0) / (y1 - y0) * ph as f64).round() as i64,
        )
    };
    for k in x0 as i32..=x1 as i32 {
        let gx = px + ((f64::from(k) - x0) / (x1 - x0) * pw as f64).round() as i64;
        canvas.line((gx, py), (gx, py + ph), GRID, 1);
        let l = decade_label(k);
        canvas.text(gx - Canvas::text_width(&l, 1) / 2, py + ph + 4, &l, 1, INK);
    }
    for k in y0 as i32..=y1 as i32 {
        let gy = py + ph - ((f64::from(k) - y0) / (y1 - y0) * ph as f64).round() as i64;
        canvas.line((px, gy), (px + pw, gy), GRID, 1);
        let l = decade_label(k);
        canvas.text(px - Canvas::text_width(&l, 1) - 3, gy - 2, &l, 1, INK);
    }
    canvas.line((px, py + ph), (px + pw, py + ph), INK, 1);
    canvas.line((px, py), (px, py + ph), INK, 1);
    canvas.text(
        px + pw / 2 - Canvas::text_width(x_label, 1) / 2,
        py + ph + 14,
        x_label,
        1,
        INK,
    );
    for (i, s) in series.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        let p: Vec<(i64, i64)> = s
            .points
            .iter()
            .filter(|(a, b)| *a > 0.0 && *b > 0.0)
            .map(|&(a, b)| to_px(a, b))
            .collect();
        for w in p.windows(2) {
            canvas.line(w[0], w[1], c, 2);
        }
        for q in &p {
            canvas.rect(q.0 - 2, q.1 - 2, 5, 5, c);
        }
    }
}

/// A legend row of coloured squares and labels at (x, y).
pub fn legend(canvas: &mut Canvas, x: i64, y: i64, labels: &[String]) {
    let mut cx = x;
    for (i, l) in labels.iter().enumerate() {
        canvas.rect(cx, y, 10, 10, PALETTE[i % PALETTE.len()]);
        canvas.text(cx + 14, y, l, 2, INK);
        cx += 14 + Canvas::text_width(l, 2) + 20;
    }
}

/// A horizontal bar chart in the rectangle (x, y, w, h): one bar per (label, value), value
/// written at the bar's end.
pub fn bars(
    canvas: &mut Canvas,
    (x, y, w, h): (i64, i64, i64, i64),
    title: &str,
    unit: &str,
    items: &[(String, f64)],
) {
    canvas.text(x, y, title, 2, INK);
    let max = items.iter().map(|i| i.1).fold(0.0, f64::max);
    if items.is_empty() || max <= 0.0 {
        return;
    }
    let label_w = items
        .iter()
        .map(|i| Canvas::text_width(&i.0, 2))
        .max()
        .unwrap_or(0)
        + 10;
    let row = ((h - 24) / items.len() as i64).clamp(12, 40);
    for (k, (label, v)) in items.iter().enumerate() {
        let top = y + 24 + k as i64 * row;
        canvas.text(x, top + row / 2 - 5, label, 2, INK);
        let len = ((w - label_w - 110) as f64 * v / max).round() as i64;
        canvas.rect(
            x + label_w,
            top + 2,
            len.max(1),
            row - 6,
            PALETTE[k % PALETTE.len()],
        );
        let value = format!("{} {unit}", number(*v));
        canvas.text(x + label_w + len + 6, top + row / 2 - 5, &value, 2, INK);
    }
}

/// A compact number: 3 significant digits, K/M/G suffixes.
pub fn number(v: f64) -> String {
    let (v, suffix) = match v.abs() {
        a if a >= 1e9 => (v / 1e9, "G"),
        a if a >= 1e6 => (v / 1e6, "M"),
        a if a >= 1e4 => (v / 1e3, "K"),
        _ => (v, ""),
    };
    let digits = if v.abs() >= 100.0 {
        0
    } else if v.abs() >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$}{suffix}")
}
