//! Line and scatter plots as self-contained SVG text, for `--plots DIR`.
//!
//! Written by hand rather than with a plotting crate: the plots are simple (Bode magnitude and
//! phase, Z-width bands, pole maps) and text in SVG needs no font files, so the binary stays free
//! of system libraries. Axes may be linear or logarithmic; ticks are decades on log axes and
//! 1–2–5 steps on linear ones.

use std::fmt::Write;

/// Plot width and height, px.
const WIDTH: f64 = 720.0;
const HEIGHT: f64 = 440.0;
/// Margins: left, right, top, bottom, px.
const MARGIN: (f64, f64, f64, f64) = (78.0, 150.0, 40.0, 56.0);
/// Line colours, cycled.
const COLOURS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line through the points.
    Line,
    /// A dashed line (references, ideal values).
    Dashed,
    /// Cross markers (poles).
    Cross,
    /// Circle markers (zeros).
    Circle,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points (x, y); non-finite points break a line.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub style: Style,
}

/// A plot: axes, labels and series.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The data.
    pub series: Vec<Series>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Tick positions for [lo, hi]: decades (log) or 1–2–5 steps (linear).
fn ticks(lo: f64, hi: f64, log: bool) -> Vec<f64> {
    if log {
        let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let step = ((b - a) as f64 / 8.0).ceil().max(1.0) as i32;
        (a..=b)
            .step_by(step as usize)
            .map(|e| 10f64.powi(e))
            .filter(|&t| t >= lo * (1.0 - 1e-9) && t <= hi * (1.0 + 1e-9))
            .collect()
    } else {
        let span = hi - lo;
        if span <= 0.0 || !span.is_finite() {
            return vec![lo];
        }
        let raw = span / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * mag)
            .find(|&s| s >= raw)
            .unwrap_or(10.0 * mag);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    }
}

fn label(t: f64) -> String {
    if t == 0.0 {
        return "0".into();
    }
    let e = t.abs().log10();
    if !(-3.0..5.0).contains(&e) {
        format!("{t:.0e}")
    } else {
        let s = format!("{t:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Data range of the finite points along one axis (positive only when `log`), padded.
fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (-1.0, 1.0) };
    }
    if log {
        if hi / lo < 10.0 {
            let mid = (lo * hi).sqrt();
            return (mid / 3.2, mid * 3.2);
        }
        (lo, hi)
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5 * hi.abs().max(1.0)
        };
        (lo - pad, hi + pad)
    }
}

impl Plot {
    /// The SVG document.
    pub fn to_svg(&self) -> String {
        let (ml, mr, mt, mb) = MARGIN;
        let (pw, ph) = (WIDTH - ml - mr, HEIGHT - mt - mb);
        let (x0, x1) = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
            self.log_x,
        );
        let (y0, y1) = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
            self.log_y,
        );
        let map = |v: f64, lo: f64, hi: f64, log: bool| {
            if log {
                (v.log10() - lo.log10()) / (hi.log10() - lo.log10())
            } else {
                (v - lo) / (hi - lo)
            }
        };
        let px = |x: f64| ml + pw * map(x, x0, x1, self.log_x);
        let py = |y: f64| mt + ph * (1.0 - map(y, y0, y1, self.log_y));
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(
            s,
            r#"<rect width="100%" height="100%" fill="white"/><text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
            ml + pw / 2.0,
            esc(&self.title)
        );
        // grid and ticks
        for t in ticks(x0, x1, self.log_x) {
            let x = px(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{mt}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                mt + ph,
                mt + ph + 16.0,
                label(t)
            );
        }
        for t in ticks(y0, y1, self.log_y) {
            let y = py(t);
            let _ = writeln!(
                s,
                r##"<line x1="{ml}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                ml + pw,
                ml - 6.0,
                y + 4.0,
                label(t)
            );
        }
        let _ = writeln!(
            s,
            r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#333"/>"##
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            HEIGHT - 14.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
            mt + ph / 2.0,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        let inside = |x: f64, y: f64| {
            x.is_finite()
                && y.is_finite()
                && (!self.log_x || x > 0.0)
                && (!self.log_y || y > 0.0)
                && x >= x0
                && x <= x1
                && y >= y0
                && y <= y1
        };
        for (k, series) in self.series.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            match series.style {
                Style::Line | Style::Dashed => {
                    let dash = if series.style == Style::Dashed {
                        r#" stroke-dasharray="6 4""#
                    } else {
                        ""
                    };
                    let mut path = String::new();
                    let mut pen_down = false;
                    for &(x, y) in &series.points {
                        if inside(x, y) {
                            let _ = write!(
                                path,
                                "{}{:.2},{:.2} ",
                                if pen_down { "L" } else { "M" },
                                px(x),
                                py(y)
                            );
                            pen_down = true;
                        } else {
                            pen_down = false;
                        }
                    }
                    if !path.is_empty() {
                        let _ = writeln!(
                            s,
                            r#"<path d="{}" fill="none" stroke="{colour}" stroke-width="1.6"{dash}/>"#,
                            path.trim_end()
                        );
                    }
                }
                Style::Cross | Style::Circle => {
                    for &(x, y) in series.points.iter().filter(|p| inside(p.0, p.1)) {
                        let (cx, cy) = (px(x), py(y));
                        if series.style == Style::Cross {
                            let _ = writeln!(
                                s,
                                r#"<path d="M{:.1},{:.1}L{:.1},{:.1}M{:.1},{:.1}L{:.1},{:.1}" stroke="{colour}" stroke-width="1.6"/>"#,
                                cx - 4.0,
                                cy - 4.0,
                                cx + 4.0,
                                cy + 4.0,
                                cx - 4.0,
                                cy + 4.0,
                                cx + 4.0,
                                cy - 4.0
                            );
                        } else {
                            let _ = writeln!(
                                s,
                                r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="4" fill="none" stroke="{colour}" stroke-width="1.6"/>"#
                            );
                        }
                    }
                }
            }
            // legend
            let ly = mt + 14.0 + 18.0 * k as f64;
            let lx = ml + pw + 12.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="2"{}/><text x="{:.1}" y="{ly:.1}">{}</text>"#,
                ly - 4.0,
                lx + 22.0,
                ly - 4.0,
                if series.style == Style::Dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                },
                lx + 28.0,
                esc(&series.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Write `plots` as `DIR/NAME` SVG files (creating `dir`); returns the paths written. A
/// directory that cannot be created is bad input (`--plots`).
pub fn write_plots(
    dir: &std::path::Path,
    plots: Vec<(String, Plot)>,
) -> anyhow::Result<Vec<String>> {
    crate::outdir::create_dir("--plots", dir)?;
    let mut written = Vec::new();
    for (name, plot) in plots {
        let path = dir.join(name);
        crate::outdir::write_file("--plots", &path, plot.to_svg().as_bytes())?;
        written.push(path.display().to_string());
    }
    Ok(written)
}

/// At most `max` points of a series, evenly strided (first and last kept), for long time logs.
pub fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 2 {
        return points.to_vec();
    }
    let step = (points.len() - 1).div_ceil(max - 1);
    let mut v: Vec<(f64, f64)> = points.iter().step_by(step).copied().collect();
    if v.last() != points.last() {
        v.push(*points.last().expect("non-empty"));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decade_ticks_cover_the_range() {
        assert_eq!(
            ticks(0.01, 1000.0, true),
            vec![0.01, 0.1, 1.0, 10.0, 100.0, 1000.0]
        );
        let t = ticks(-1.0, 1.0, false);
        assert!(t.contains(&0.0) && t.len() >= 3, "{t:?}");
    }

    #[test]
    fn a_plot_is_well_formed_svg_with_its_series() {
        let p = Plot {
            title: "|h11| <test>".into(),
            x_label: "w (rad/s)".into(),
            y_label: "magnitude".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series {
                    name: "h11".into(),
                    points: (1..50).map(|k| (k as f64, 1.0 / k as f64)).collect(),
                    style: Style::Line,
                },
                Series {
                    name: "ideal".into(),
                    points: vec![(1.0, f64::NAN), (2.0, 0.5)],
                    style: Style::Dashed,
                },
            ],
        };
        let svg = p.to_svg();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("&lt;test&gt;"));
        assert_eq!(svg.matches("<path").count(), 2, "{svg}");
        assert!(svg.contains(">h11</text>") && svg.contains(">ideal</text>"));
    }
}
