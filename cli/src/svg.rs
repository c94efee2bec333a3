//! Minimal SVG line charts: axes with ticks and units, linear or log x,
//! a legend, markers, and panels of several charts in one figure. A curve
//! that lies on an earlier one over most of its length is drawn dashed on
//! top of it, so that both stay visible. Notes wrap to the legend's width. Text is left to the
//! viewer's fonts, so the figures need no font files at build or run time.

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
    // a tick that rounding put next to 0 is 0 (not 6.9e-18)
    if v == 0.0 || v.abs() < 1e-9 * step {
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

/// `s` with `&`, `<`, `>` escaped for SVG text.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The opening `<svg>` element of a `w` × `h` figure and its white
/// background, in the fonts every figure uses.
pub fn open_svg(o: &mut String, w: f64, h: f64) {
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif" font-size="13">"#
    );
    let _ = writeln!(o, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
}

/// Whether `b` lies on `a` over most of its length: the same abscissae and
/// at least 80 % of the ordinates within 0.5 % of `a`'s range (where the
/// two are indistinguishable at a figure's resolution).
fn coincide(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    if a.len() != b.len() || a.is_empty() {
        return false;
    }
    let (lo, hi) = a
        .iter()
        .filter(|p| p.1.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.1), h.max(p.1)));
    let tol = 5e-3 * (hi - lo).max(f64::MIN_POSITIVE);
    if a.iter().zip(b).any(|(p, q)| p.0 != q.0) {
        return false;
    }
    let close = a
        .iter()
        .zip(b)
        .filter(|(p, q)| p.1.is_finite() && q.1.is_finite() && (p.1 - q.1).abs() <= tol)
        .count();
    close * 5 >= a.len() * 4
}

/// `text` broken at spaces into lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut out = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split(' ') {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
                out.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        out.push(line);
    }
    out
}

/// Several charts in one figure, `cols` to a row, under one title; each
/// panel keeps its own axes and scale.
pub fn panels(title: &str, charts: &[Chart], cols: usize) -> String {
    let (pw, ph) = (460.0, 360.0);
    let cols = cols.max(1);
    let rows = charts.len().div_ceil(cols);
    let (w, h) = (pw * cols as f64, 40.0 + ph * rows as f64);
    let mut o = String::new();
    open_svg(&mut o, w, h);
    let _ = writeln!(
        o,
        r#"<text x="{}" y="26" text-anchor="middle" font-size="16">{}</text>"#,
        w / 2.0,
        esc(title)
    );
    for (k, c) in charts.iter().enumerate() {
        let (x, y) = (pw * (k % cols) as f64, 40.0 + ph * (k / cols) as f64);
        let _ = writeln!(o, r#"<g transform="translate({x} {y})">"#);
        o.push_str(&c.body(pw, ph, (70.0, 20.0, 34.0, 50.0), &format!("plot{k}"), false));
        o.push_str("</g>\n");
    }
    o.push_str("</svg>\n");
    o
}

/// Charts stacked in one figure, each `(chart, height)` 900 px wide with
/// its legend on the right (a T_P over its coherence, as test engineers
/// read an FRF).
pub fn stack(charts: &[(Chart, f64)]) -> String {
    let w = 900.0;
    let h: f64 = charts.iter().map(|c| c.1).sum();
    let mut o = String::new();
    open_svg(&mut o, w, h);
    let mut y = 0.0;
    for (k, (c, ch)) in charts.iter().enumerate() {
        let _ = writeln!(o, r#"<g transform="translate(0 {y})">"#);
        o.push_str(&c.body(w, *ch, (90.0, 210.0, 50.0, 70.0), &format!("stack{k}"), true));
        o.push_str("</g>\n");
        y += ch;
    }
    o.push_str("</svg>\n");
    o
}

impl Chart {
    /// Renders the chart as an SVG document.
    pub fn render(&self) -> String {
        let (w, h) = (900.0, 560.0);
        let mut o = String::new();
        open_svg(&mut o, w, h);
        o.push_str(&self.body(w, h, (90.0, 210.0, 50.0, 70.0), "plot", true));
        o.push_str("</svg>\n");
        o
    }

    /// The chart's elements in a `w` × `h` box with margins `(left, right,
    /// top, bottom)`; the legend and note go right of the plot if `legend`,
    /// else the series' names go into the title's line.
    fn body(&self, w: f64, h: f64, margins: (f64, f64, f64, f64), clip: &str, legend: bool) -> String {
        let (ml, mr, mt, mb) = margins;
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
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="{}">{}</text>"#,
            ml + pw / 2.0,
            if legend { 28.0 } else { mt - 10.0 },
            if legend { 16 } else { 13 },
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
            // fewer ticks on a panel: its labels must not run together
            let step = nice_step(xmax - xmin, if legend { 8 } else { 4 });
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
            h - if legend { 20.0 } else { 10.0 },
            esc(&self.x_label)
        );
        let _ = writeln!(
            o,
            r#"<text transform="translate({} {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            if legend { 24.0 } else { 14.0 },
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        let _ = writeln!(
            o,
            r#"<clipPath id="{clip}"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath>"#
        );
        let _ = mb;
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            // on an earlier curve: dashed, so that both show
            let dashed = self.series[..k].iter().any(|e| coincide(&e.points, &s.points));
            let dash = if dashed { r#" stroke-dasharray="7 5""# } else { "" };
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
                r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.6"{dash} clip-path="url(#{clip})"/>"#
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
            if !legend {
                continue;
            }
            let ly = mt + 10.0 + 20.0 * k as f64;
            let lx = ml + pw + 16.0;
            let _ = writeln!(
                o,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2.5"{dash}/><text x="{}" y="{}">{}</text>"#,
                lx + 24.0,
                lx + 30.0,
                ly + 4.0,
                esc(&s.name)
            );
        }
        if let Some(note) = self.note.as_ref().filter(|_| legend) {
            let ly = mt + 20.0 + 20.0 * self.series.len() as f64;
            // about 6 px a character at 11 px: the legend column's width
            let width = ((mr - 24.0) / 6.0) as usize;
            for (i, line) in wrap(note, width).iter().enumerate() {
                let _ = writeln!(
                    o,
                    r##"<text x="{}" y="{}" font-size="11" fill="#444">{}</text>"##,
                    ml + pw + 16.0,
                    ly + 14.0 * i as f64,
                    esc(line)
                );
            }
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tick_next_to_zero_is_zero_and_notes_wrap_to_the_legend() {
        assert_eq!(fmt_tick(6.9e-18, 0.01), "0");
        assert_eq!(fmt_tick(0.02, 0.01), "0.02");
        let lines = wrap("excitation 120 Hz: Fx 1 N, Fz 1 N, My 1 N m", 20);
        assert!(
            lines.len() > 1 && lines.iter().all(|l| l.chars().count() <= 20),
            "{lines:?}"
        );
        assert_eq!(lines.join(" "), "excitation 120 Hz: Fx 1 N, Fz 1 N, My 1 N m");
    }

    #[test]
    fn a_curve_on_an_earlier_one_is_dashed_and_others_are_not() {
        let a: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, (k as f64).sin())).collect();
        let near: Vec<(f64, f64)> = a.iter().map(|&(x, y)| (x, y + 1e-4)).collect();
        let far: Vec<(f64, f64)> = a.iter().map(|&(x, y)| (x, y + 0.5)).collect();
        let chart = Chart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            log_x: false,
            equal_axes: false,
            series: [a, near, far]
                .into_iter()
                .enumerate()
                .map(|(k, points)| Series {
                    name: format!("s{k}"),
                    points,
                    marks: vec![],
                })
                .collect(),
            note: None,
        };
        let svg = chart.render();
        // the near curve's path and its legend line are dashed, nothing else
        assert_eq!(svg.matches("stroke-dasharray").count(), 2, "{svg}");
        let panels = panels("p", &[chart], 1);
        assert!(panels.contains(r#"id="plot0""#) && panels.starts_with("<svg"));
    }
}
