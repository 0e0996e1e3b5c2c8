//! Small inline-SVG plot helpers for the review report: deterministic number formatting,
//! HTML/SVG text escaping, and a chart with axes, ticks, lines, markers and shaded bands.
//!
//! Charts are written without an `xmlns` attribute (inline SVG in HTML5 needs none) and
//! without any reference outside the document. Every number goes through [`num`] or
//! [`coord`], so the same data give the same bytes.

use std::fmt::Write as _;

/// Escapes text for HTML and SVG content and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c if c.is_control() && c != '\n' && c != '\t' => o.push('\u{fffd}'),
            c => o.push(c),
        }
    }
    o
}

/// Significant digits of [`num`].
pub const SIGNIFICANT_DIGITS: usize = 4;

/// A number for people: [`SIGNIFICANT_DIGITS`] significant digits, fixed notation for
/// magnitudes in `[1e-3, 1e6)`, scientific otherwise; no `-0`, and `0` for non-finite
/// values.
pub fn num(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if (1e-3..1e6).contains(&a) {
        let mag = a.log10().floor() as i32;
        let decimals = (SIGNIFICANT_DIGITS as i32 - 1 - mag).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.*e}", SIGNIFICANT_DIGITS - 1);
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        }
    };
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

/// A number exactly as it round-trips (Rust's shortest representation), for
/// machine-readable `data-value` attributes; `0` for non-finite values.
pub fn exact(v: f64) -> String {
    if v.is_finite() {
        if v == 0.0 {
            "0".into()
        } else {
            format!("{v}")
        }
    } else {
        "0".into()
    }
}

/// A drawing coordinate: at most 2 decimals, trailing zeros dropped, no `-0`.
pub fn coord(v: f64) -> String {
    if !v.is_finite() {
        return "0".into();
    }
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A "nice" tick step (1, 2 or 5 × 10^k) giving about `count` intervals over `span`.
pub fn nice_step(span: f64, count: usize) -> f64 {
    let raw = (span / count.max(1) as f64).abs();
    if !raw.is_finite() || raw <= 0.0 {
        return 1.0;
    }
    let base = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * base)
        .find(|&s| s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * base)
}

/// A rectangular chart: data ranges mapped onto a plot area with a margin for labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Width of the drawing (CSS pixels).
    pub width: f64,
    /// Height of the drawing.
    pub height: f64,
    /// Data range along x.
    pub x: (f64, f64),
    /// Data range along y.
    pub y: (f64, f64),
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Left, top, right, bottom margins.
    pub margin: [f64; 4],
}

/// Widens a degenerate or non-finite range so it can be drawn.
pub fn usable_range(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo.min(hi), lo.max(hi))
    } else {
        (0.0, 1.0)
    };
    if hi - lo > 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        (lo, hi)
    } else {
        let pad = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - pad, hi + pad)
    }
}

impl Chart {
    /// A chart of the given size over the given data ranges (widened when degenerate).
    pub fn new(width: f64, height: f64, x: (f64, f64), y: (f64, f64)) -> Self {
        Chart {
            width,
            height,
            x: usable_range(x.0, x.1),
            y: usable_range(y.0, y.1),
            x_label: String::new(),
            y_label: String::new(),
            margin: [58.0, 14.0, 14.0, 42.0],
        }
    }

    /// With axis labels.
    pub fn labels(mut self, x: &str, y: &str) -> Self {
        self.x_label = x.to_string();
        self.y_label = y.to_string();
        self
    }

    /// Data x → drawing x.
    pub fn px(&self, x: f64) -> f64 {
        let w = self.width - self.margin[0] - self.margin[2];
        self.margin[0] + (x - self.x.0) / (self.x.1 - self.x.0) * w
    }

    /// Data y → drawing y (up is up).
    pub fn py(&self, y: f64) -> f64 {
        let h = self.height - self.margin[1] - self.margin[3];
        self.margin[1] + (self.y.1 - y) / (self.y.1 - self.y.0) * h
    }

    /// The opening `<svg>` tag with a title, the frame, ticks, grid and axis labels.
    pub fn open(&self, id: &str, title: &str) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "<svg class=\"chart\" id=\"{}\" viewBox=\"0 0 {} {}\" width=\"{}\" height=\"{}\" role=\"img\"><title>{}</title>",
            esc(id),
            coord(self.width),
            coord(self.height),
            coord(self.width),
            coord(self.height),
            esc(title)
        );
        let (x0, x1) = (self.px(self.x.0), self.px(self.x.1));
        let (y0, y1) = (self.py(self.y.0), self.py(self.y.1));
        let _ = write!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#fff\" stroke=\"#444\" stroke-width=\"1\"/>",
            coord(x0),
            coord(y1),
            coord(x1 - x0),
            coord(y0 - y1)
        );
        s.push_str("<g class=\"ticks\" font-size=\"11\" fill=\"#333\" stroke=\"none\">");
        for v in ticks(self.x, 6) {
            let x = self.px(v);
            let _ = write!(
                s,
                "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#ddd\"/><text x=\"{0}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>",
                coord(x),
                coord(y1),
                coord(y0),
                coord(y0 + 14.0),
                esc(&num(v))
            );
        }
        for v in ticks(self.y, 5) {
            let y = self.py(v);
            let _ = write!(
                s,
                "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#ddd\"/><text x=\"{3}\" y=\"{4}\" text-anchor=\"end\">{5}</text>",
                coord(x0),
                coord(y),
                coord(x1),
                coord(x0 - 4.0),
                coord(y + 4.0),
                esc(&num(v))
            );
        }
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            coord(0.5 * (x0 + x1)),
            coord(self.height - 6.0),
            esc(&self.x_label)
        );
        let _ = write!(
            s,
            "<text transform=\"translate(12 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            coord(0.5 * (y0 + y1)),
            esc(&self.y_label)
        );
        s.push_str("</g>");
        s
    }

    /// A polyline through data points.
    pub fn line(&self, pts: &[[f64; 2]], color: &str, width: f64) -> String {
        let p: Vec<String> = pts
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .map(|p| format!("{},{}", coord(self.px(p[0])), coord(self.py(p[1]))))
            .collect();
        format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"/>",
            p.join(" "),
            esc(color),
            coord(width)
        )
    }

    /// A circle marker at a data point, with a tooltip.
    pub fn dot(&self, p: [f64; 2], r: f64, fill: &str, class: &str, tip: &str) -> String {
        format!(
            "<circle class=\"{}\" cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\" stroke=\"#222\" stroke-width=\"0.8\"><title>{}</title></circle>",
            esc(class),
            coord(self.px(p[0])),
            coord(self.py(p[1])),
            coord(r),
            esc(fill),
            esc(tip)
        )
    }

    /// A shaded vertical band between data x values.
    pub fn band(&self, x0: f64, x1: f64, fill: &str, class: &str) -> String {
        let (a, b) = (self.px(x0.min(x1)), self.px(x0.max(x1)));
        let (top, bottom) = (self.py(self.y.1), self.py(self.y.0));
        format!(
            "<rect class=\"{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\" fill-opacity=\"0.35\" stroke=\"none\"/>",
            esc(class),
            coord(a),
            coord(top),
            coord((b - a).max(0.5)),
            coord(bottom - top),
            esc(fill)
        )
    }

    /// A text label at a data point (offset in drawing units).
    pub fn label(&self, p: [f64; 2], dx: f64, dy: f64, text: &str) -> String {
        format!(
            "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#111\">{}</text>",
            coord(self.px(p[0]) + dx),
            coord(self.py(p[1]) + dy),
            esc(text)
        )
    }
}

/// Tick values inside `range`, about `count` intervals.
pub fn ticks(range: (f64, f64), count: usize) -> Vec<f64> {
    let (lo, hi) = range;
    let step = nice_step(hi - lo, count);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    if last < first || last - first > 100 {
        return vec![lo, hi];
    }
    (first..=last).map(|k| k as f64 * step).collect()
}

/// The range of `values` (`(0, 1)` when empty).
pub fn range_of(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_the_same_way() {
        assert_eq!(num(0.12299325200375096), "0.123");
        assert_eq!(num(1234.5678), "1235");
        assert_eq!(num(12.0), "12");
        assert_eq!(num(-0.00001234), "-1.234e-5");
        assert_eq!(num(2.5e7), "2.5e7");
        assert_eq!(num(f64::NAN), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(exact(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(coord(-0.001), "0");
        assert_eq!(coord(1.23456), "1.23");
    }

    #[test]
    fn escaping_covers_markup_and_quotes() {
        assert_eq!(
            esc("<a href='x'>&\"</a>"),
            "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;"
        );
    }

    #[test]
    fn ticks_are_nice_and_inside() {
        assert_eq!(nice_step(10.0, 5), 2.0);
        assert_eq!(nice_step(0.7, 6), 0.2);
        let t = ticks((0.0, 1.0), 5);
        assert_eq!(t.len(), 6);
        assert!(t.iter().all(|v| (0.0..=1.0 + 1e-12).contains(v)));
        let c = Chart::new(400.0, 300.0, (2.0, 2.0), (0.0, 0.0));
        assert!(c.x.1 > c.x.0 && c.y.1 > c.y.0);
        assert!(c.py(c.y.1) < c.py(c.y.0), "up is up");
    }
}
