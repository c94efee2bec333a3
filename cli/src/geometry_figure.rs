//! The isolator's geometry as a figure: a top view and a side view of the
//! plate, the source, the top joints B1–B3, the bottom joints A1–A6 and the
//! numbered limbs, with the project's axes (z down).

use isolator_model::Model;
use isolator_model::system::Foundation;
use nalgebra::Vector3;
use std::fmt::Write as _;

use crate::svg::{esc, open_svg};

/// One view: how a point maps to the page.
struct View {
    /// Page position of the model's origin.
    ox: f64,
    oy: f64,
    /// Pixels per metre.
    scale: f64,
    /// Which model axes run right and down on the page (0 x, 1 y, 2 z).
    right: usize,
    down: usize,
}

impl View {
    fn at(&self, p: &Vector3<f64>) -> (f64, f64) {
        (
            self.ox + self.scale * p[self.right],
            self.oy + self.scale * p[self.down],
        )
    }
}

const TOP: &str = "#1f77b4";
const BOTTOM: &str = "#d62728";
const LIMB: &str = "#555";

/// The figure (SVG).
pub fn geometry_svg(model: &Model) -> String {
    let g = &model.geometry;
    let s = &model.config.source;
    let c = model.source.centre;
    let plate_radius = match &model.foundation {
        Foundation::Plate(p) => Some(p.config.radius),
        _ => None,
    };
    // the extent to show: the plate, or the joints
    let reach = g
        .bottom
        .iter()
        .chain(&g.top)
        .map(|p| (p.x * p.x + p.y * p.y).sqrt())
        .fold(s.radius, f64::max)
        .max(plate_radius.unwrap_or(0.0))
        * 1.1;
    let depth = g.top.iter().map(|p| -p.z).fold(0.0, f64::max) + s.height;
    let (w, h) = (1000.0, 560.0);
    let panel = 400.0;
    let scale = panel / (2.0 * reach).max(depth * 1.25);
    let top_view = View {
        ox: 40.0 + panel / 2.0,
        oy: 80.0 + panel / 2.0,
        scale,
        right: 0,
        down: 1,
    };
    // side view: x right, z down; the plate's mid-plane z = 0 low on the panel
    let side_view = View {
        ox: 540.0 + panel / 2.0,
        oy: 80.0 + panel * 0.8,
        scale,
        right: 0,
        down: 2,
    };
    let mut o = String::new();
    open_svg(&mut o, w, h);
    let _ = writeln!(
        o,
        r#"<text x="{}" y="30" text-anchor="middle" font-size="16">Geometry of "{}": top view (looking down +z) and side view (x–z), SI units, z down</text>"#,
        w / 2.0,
        esc(&model.config.name)
    );
    for (view, label) in [(&top_view, "top view"), (&side_view, "side view")] {
        let _ = writeln!(
            o,
            r##"<text x="{}" y="62" text-anchor="middle" fill="#444">{label}</text>"##,
            view.ox
        );
    }
    // the plate and the source
    if let Some(a) = plate_radius {
        let _ = writeln!(
            o,
            r##"<circle cx="{}" cy="{}" r="{:.1}" fill="#f2f2f2" stroke="#999"/>"##,
            top_view.ox,
            top_view.oy,
            a * scale
        );
        let (x0, y0) = side_view.at(&Vector3::new(-a, 0.0, 0.0));
        let _ = writeln!(
            o,
            r##"<rect x="{x0:.1}" y="{:.1}" width="{:.1}" height="6" fill="#d9d9d9" stroke="#999"/>"##,
            y0 - 3.0,
            2.0 * a * scale
        );
    } else {
        let (x0, y0) = side_view.at(&Vector3::new(-reach, 0.0, 0.0));
        let _ = writeln!(
            o,
            r##"<line x1="{x0:.1}" y1="{y0:.1}" x2="{:.1}" y2="{y0:.1}" stroke="#999" stroke-width="3"/>"##,
            x0 + 2.0 * reach * scale
        );
    }
    let base = g.top[0].z;
    let _ = writeln!(
        o,
        r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#fff4d6" stroke="#b8860b" stroke-dasharray="5 4"/>"##,
        top_view.at(&c).0,
        top_view.at(&c).1,
        s.radius * scale
    );
    let (sx, sy) = side_view.at(&Vector3::new(c.x - s.radius, 0.0, base - s.height));
    let _ = writeln!(
        o,
        r##"<rect x="{sx:.1}" y="{sy:.1}" width="{:.1}" height="{:.1}" fill="#fff4d6" stroke="#b8860b"/>"##,
        2.0 * s.radius * scale,
        s.height * scale
    );
    // limbs, numbered at their middles
    for view in [&top_view, &side_view] {
        for i in 0..6 {
            let (a, b) = (view.at(&g.bottom[i]), view.at(&g.top[g.top_joint[i]]));
            let _ = writeln!(
                o,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{LIMB}" stroke-width="2"/>"#,
                a.0, a.1, b.0, b.1
            );
            // labels at different heights along the limbs, so that
            // neighbours in a view do not cover each other
            let t = 0.3 + 0.05 * i as f64;
            let (mx, my) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            let _ = writeln!(
                o,
                r#"<circle cx="{mx:.1}" cy="{my:.1}" r="8" fill="white" stroke="{LIMB}"/><text x="{mx:.1}" y="{:.1}" text-anchor="middle" font-size="11">{}</text>"#,
                my + 4.0,
                i + 1
            );
        }
        // the joints: bottom ones labelled below, top ones above
        let joints = [(&g.bottom[..], BOTTOM, "A", 14.0), (&g.top[..], TOP, "B", -6.0)];
        for (points, color, prefix, dy) in joints {
            for (i, p) in points.iter().enumerate() {
                let (x, y) = view.at(p);
                let _ = writeln!(
                    o,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="4.5" fill="{color}"/><text x="{:.1}" y="{:.1}" fill="{color}" font-size="12">{prefix}{}</text>"#,
                    x + 6.0,
                    y + dy,
                    i + 1
                );
            }
        }
        let (x, y) = view.at(&c);
        let _ = writeln!(
            o,
            r#"<path d="M{:.1},{y:.1} L{:.1},{y:.1} M{x:.1},{:.1} L{x:.1},{:.1}" stroke="black" stroke-width="1.5"/><text x="{:.1}" y="{:.1}" font-size="12">c</text>"#,
            x - 6.0,
            x + 6.0,
            y - 6.0,
            y + 6.0,
            x + 7.0,
            y + 13.0
        );
    }
    // axes at each view's origin
    for (view, names) in [(&top_view, ["x", "y"]), (&side_view, ["x", "z"])] {
        let (x, y) = (view.ox, view.oy);
        let len = 40.0;
        let _ = writeln!(
            o,
            r#"<path d="M{x:.1},{y:.1} L{:.1},{y:.1} M{x:.1},{y:.1} L{x:.1},{:.1}" stroke="black" stroke-width="1.2"/><path d="M{:.1},{:.1} L{:.1},{y:.1} L{:.1},{:.1} Z M{:.1},{:.1} L{x:.1},{:.1} L{:.1},{:.1} Z" fill="black"/><text x="{:.1}" y="{:.1}">{}</text><text x="{:.1}" y="{:.1}">{}</text>"#,
            x + len,
            y + len,
            x + len - 6.0,
            y - 3.0,
            x + len,
            x + len - 6.0,
            y + 3.0,
            x - 3.0,
            y + len - 6.0,
            y + len,
            x + 3.0,
            y + len - 6.0,
            x + len + 4.0,
            y + 4.0,
            names[0],
            x - 4.0,
            y + len + 14.0,
            names[1]
        );
    }
    let legend = [
        (TOP, "B1–B3 top joints (on the source)"),
        (BOTTOM, "A1–A6 bottom joints (on the plate)"),
        (LIMB, "limbs 1–6: 3-2-1, limb 1 to B1, 2–3 to B2, 4–6 to B3"),
    ];
    for (k, (color, text)) in legend.iter().enumerate() {
        let y = h - 52.0 + 16.0 * k as f64;
        let _ = writeln!(
            o,
            r##"<circle cx="50" cy="{:.1}" r="4.5" fill="{color}"/><text x="62" y="{y:.1}" fill="#333">{}</text>"##,
            y - 4.0,
            esc(text)
        );
    }
    let facts = [
        format!("c: the source's centre of mass ({:.3}, {:.3}, {:.3}) m", c.x, c.y, c.z),
        format!(
            "source: cylinder r = {} m, h = {} m{}",
            s.radius,
            s.height,
            plate_radius
                .map(|a| format!("; plate radius {a} m"))
                .unwrap_or_default()
        ),
    ];
    for (k, text) in facts.iter().enumerate() {
        let _ = writeln!(
            o,
            r##"<text x="560" y="{:.1}" fill="#333">{}</text>"##,
            h - 52.0 + 16.0 * k as f64,
            esc(text)
        );
    }
    o.push_str("</svg>\n");
    o
}
