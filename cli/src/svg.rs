//! Minimal SVG line charts: axes with ticks and units, linear or log x,
//! a legend, markers. Text is left to the viewer's fonts, so the figures
//! need no font files at build or run time.

use std::fmt::Write as _;

const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
];

/// One curve.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Points to mark with a circle (e.g. the excitation frequency).
    pub marks: Vec<(f64, f64)>,
}

/// A chart.
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    /// Same scale on both axes (complex-plane loci).
    pub equal_axes: bool,
    pub series: Vec<Series>,
    /// Note under the legend (e.g. what the marks mean).
    pub note: Option<String>,
}

fn nice_step(range: f64, target: usize) -> f64 {
    let raw = range / target as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let m = if r < 1.5 {
        1.0
    } else if r < 3.0 {
        2.0
    } else if r < 7.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn fmt_tick(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

impl Chart {
    /// Renders the chart as an SVG document.
    pub fn render(&self) -> String {
        let (w, h) = (900.0, 560.0);
        let (ml, mr, mt, mb) = (90.0, 210.0, 50.0, 70.0);
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let tx = |x: f64| if self.log_x { x.log10() } else { x };
        let mut xmin = f64::INFINITY;
        let mut xmax = f64::NEG_INFINITY;
        let mut ymin = f64::INFINITY;
        let mut ymax = f64::NEG_INFINITY;
        for s in &self.series {
            for &(x, y) in s.points.iter().chain(&s.marks) {
                if x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) {
                    xmin = xmin.min(tx(x));
                    xmax = xmax.max(tx(x));
                    ymin = ymin.min(y);
                    ymax = ymax.max(y);
                }
            }
        }
        if !xmin.is_finite() {
            (xmin, xmax, ymin, ymax) = (0.0, 1.0, 0.0, 1.0);
        }
        if xmax - xmin <= 0.0 {
            xmax = xmin + 1.0;
        }
        if ymax - ymin <= 0.0 {
            let d = if ymax == 0.0 { 1.0 } else { ymax.abs() * 0.1 };
            ymin -= d;
            ymax += d;
        }
        let pad = 0.05 * (ymax - ymin);
        ymin -= pad;
        ymax += pad;
        if self.equal_axes {
            // same units per pixel on both axes
            let sx = (xmax - xmin) / pw;
            let sy = (ymax - ymin) / ph;
            let s = sx.max(sy);
            let (cx, cy) = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax));
            xmin = cx - 0.5 * s * pw;
            xmax = cx + 0.5 * s * pw;
            ymin = cy - 0.5 * s * ph;
            ymax = cy + 0.5 * s * ph;
        }
        let px = |x: f64| ml + (tx(x) - xmin) / (xmax - xmin) * pw;
        let py = |y: f64| mt + (ymax - y) / (ymax - ymin) * ph;
        let mut o = String::new();
        let _ = writeln!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif" font-size="13">"#
        );
        let _ = writeln!(o, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            o,
            r#"<text x="{}" y="28" text-anchor="middle" font-size="16">{}</text>"#,
            ml + pw / 2.0,
            esc(&self.title)
        );
        // grid and ticks
        if self.log_x {
            let (d0, d1) = (xmin.floor() as i32, xmax.ceil() as i32);
            for dec in d0..=d1 {
                for m in 1..10 {
                    let lx = dec as f64 + (m as f64).log10();
                    if lx < xmin - 1e-12 || lx > xmax + 1e-12 {
                        continue;
                    }
                    let x = ml + (lx - xmin) / (xmax - xmin) * pw;
                    let (stroke, width) = if m == 1 { ("#bbb", 1.0) } else { ("#eee", 0.8) };
                    let _ = writeln!(
                        o,
                        r#"<line x1="{x:.2}" y1="{mt}" x2="{x:.2}" y2="{}" stroke="{stroke}" stroke-width="{width}"/>"#,
                        mt + ph
                    );
                    if m == 1 || (xmax - xmin < 1.5 && (m == 2 || m == 5)) {
                        let v = 10f64.powf(lx);
                        let _ = writeln!(
                            o,
                            r#"<text x="{x:.2}" y="{}" text-anchor="middle">{}</text>"#,
                            mt + ph + 18.0,
                            fmt_tick(v, v / 10.0)
                        );
                    }
                }
            }
        } else {
            let step = nice_step(xmax - xmin, 8);
            let mut v = (xmin / step).ceil() * step;
            while v <= xmax + 1e-9 * step {
                let x = ml + (v - xmin) / (xmax - xmin) * pw;
                let _ = writeln!(
                    o,
                    r##"<line x1="{x:.2}" y1="{mt}" x2="{x:.2}" y2="{}" stroke="#ddd"/><text x="{x:.2}" y="{}" text-anchor="middle">{}</text>"##,
                    mt + ph,
                    mt + ph + 18.0,
                    fmt_tick(v, step)
                );
                v += step;
            }
        }
        let step = nice_step(ymax - ymin, 7);
        let mut v = (ymin / step).ceil() * step;
        while v <= ymax + 1e-9 * step {
            let y = py(v);
            let _ = writeln!(
                o,
                r##"<line x1="{ml}" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="#ddd"/><text x="{}" y="{:.2}" text-anchor="end">{}</text>"##,
                ml + pw,
                ml - 6.0,
                y + 4.0,
                fmt_tick(v, step)
            );
            v += step;
        }
        let _ = writeln!(
            o,
            r#"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            h - 20.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            o,
            r#"<text transform="translate(24 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        let _ = writeln!(
            o,
            r#"<clipPath id="plot"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath>"#
        );
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let mut d = String::new();
            let mut pen_up = true;
            for &(x, y) in &s.points {
                if !(x.is_finite() && y.is_finite()) || (self.log_x && x <= 0.0) {
                    pen_up = true;
                    continue;
                }
                let _ = write!(d, "{}{:.2},{:.2} ", if pen_up { "M" } else { "L" }, px(x), py(y));
                pen_up = false;
            }
            let _ = writeln!(
                o,
                r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.6" clip-path="url(#plot)"/>"#
            );
            // a marker-only series has many small dots; marks on a curve are few and big
            let (radius, stroke) = if s.points.is_empty() {
                (2.2, "none")
            } else {
                (4.5, "black")
            };
            for &(x, y) in &s.marks {
                let _ = writeln!(
                    o,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="{radius}" fill="{color}" stroke="{stroke}"/>"#,
                    px(x),
                    py(y)
                );
            }
            let ly = mt + 10.0 + 20.0 * k as f64;
            let lx = ml + pw + 16.0;
            let _ = writeln!(
                o,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2.5"/><text x="{}" y="{}">{}</text>"#,
                lx + 24.0,
                lx + 30.0,
                ly + 4.0,
                esc(&s.name)
            );
        }
        if let Some(note) = &self.note {
            let ly = mt + 20.0 + 20.0 * self.series.len() as f64;
            for (i, line) in note.lines().enumerate() {
                let _ = writeln!(
                    o,
                    r##"<text x="{}" y="{}" font-size="11" fill="#444">{}</text>"##,
                    ml + pw + 16.0,
                    ly + 14.0 * i as f64,
                    esc(line)
                );
            }
        }
        o.push_str("</svg>\n");
        o
    }
}
