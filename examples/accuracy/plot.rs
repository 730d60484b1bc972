//! A log-log line plot written as a PNG: axes with decade ticks, one line
//! and labelled points per series, a legend.

#[path = "../common/canvas.rs"]
mod canvas;
use canvas::Canvas;

pub struct Series {
    pub name: String,
    /// (x, y, label) per point, in the order to join them.
    pub points: Vec<(f64, f64, String)>,
}

const COLOURS: [[u8; 3]; 4] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [148, 103, 189],
];

/// Decades (and the 2 and 5 between them) spanning [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut d = 10f64.powf(lo.log10().floor());
    while d <= hi * 1.0001 {
        for m in [1.0, 2.0, 5.0] {
            let t = d * m;
            if t >= lo * 0.9999 && t <= hi * 1.0001 {
                out.push(t);
            }
        }
        d *= 10.0;
    }
    out
}

fn tick_label(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        let digits = (-v.log10().floor()) as usize;
        format!("{v:.digits$}")
    }
}

/// The plot as PNG bytes.
pub fn loglog(series: &[Series], x_name: &str, y_name: &str, w: usize, h: usize) -> Vec<u8> {
    let mut c = Canvas::new(w, h);
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| (p.0, p.1)))
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    if all.is_empty() {
        c.text(20, 20, "no data", [0, 0, 0], false);
        return c.png();
    }
    let span = |v: Vec<f64>| {
        let lo = v.iter().cloned().fold(f64::MAX, f64::min);
        let hi = v.iter().cloned().fold(f64::MIN, f64::max);
        let lo = 10f64.powf((lo.log10() * 4.0).floor() / 4.0);
        let hi = 10f64.powf((hi.log10() * 4.0).ceil() / 4.0);
        (lo, hi.max(lo * 1.5))
    };
    let (x0, x1) = span(all.iter().map(|p| p.0).collect());
    let (y0, y1) = span(all.iter().map(|p| p.1).collect());
    let (left, right, top, bottom) = (80.0, w as f64 - 20.0, 20.0, h as f64 - 50.0);
    let px = |x: f64| left + (x.ln() - x0.ln()) / (x1.ln() - x0.ln()) * (right - left);
    let py = |y: f64| bottom - (y.ln() - y0.ln()) / (y1.ln() - y0.ln()) * (bottom - top);
    let grey = [220, 220, 220];
    let black = [0, 0, 0];
    for t in ticks(x0, x1) {
        c.line((px(t), top), (px(t), bottom), grey, 1);
        let s = tick_label(t);
        c.text(
            px(t) as i64 - 4 * s.len() as i64,
            bottom as i64 + 6,
            &s,
            black,
            false,
        );
    }
    for t in ticks(y0, y1) {
        c.line((left, py(t)), (right, py(t)), grey, 1);
        let s = tick_label(t);
        c.text(
            left as i64 - 6 - 8 * s.len() as i64,
            py(t) as i64 - 4,
            &s,
            black,
            false,
        );
    }
    c.line((left, bottom), (right, bottom), black, 1);
    c.line((left, top), (left, bottom), black, 1);
    c.text(
        ((left + right) / 2.0) as i64 - 4 * x_name.len() as i64,
        h as i64 - 20,
        x_name,
        black,
        false,
    );
    c.text(
        12,
        ((top + bottom) / 2.0) as i64 + 4 * y_name.len() as i64,
        y_name,
        black,
        true,
    );
    for (k, s) in series.iter().enumerate() {
        let col = COLOURS[k % COLOURS.len()];
        let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (px(p.0), py(p.1))).collect();
        for pair in pts.windows(2) {
            c.line(pair[0], pair[1], col, 2);
        }
        for (p, q) in pts.iter().zip(&s.points) {
            c.square(*p, 3, col);
            c.text(p.0 as i64 + 6, p.1 as i64 - 12, &q.2, col, false);
        }
        let ly = top as i64 + 10 + 14 * k as i64;
        c.line(
            (right - 150.0, ly as f64 + 4.0),
            (right - 125.0, ly as f64 + 4.0),
            col,
            2,
        );
        c.text(right as i64 - 118, ly, &s.name, col, false);
    }
    c.png()
}
