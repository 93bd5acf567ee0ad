//! A mesh drawn for the reader: its front view (the x-y plane, seen from +z) as SVG.

use std::fmt::Write as _;

use gdamp_scene::catalogue::mm;
use gdamp_scene::shapes::{self, Triangle};

/// The meshes seen from +z (the x–y plane, x to the right): the triangles facing the viewer,
/// nearest on top, each mesh in its own colour, with the overall size in mm.
pub fn front_view_svg(title: &str, meshes: &[&[Triangle]]) -> String {
    const PX_PER_MM: f64 = 4.0;
    const MARGIN: f64 = 40.0;
    let all: Vec<Triangle> = meshes.iter().flat_map(|m| m.iter().copied()).collect();
    let (lo, hi) = shapes::bounding_box(&all);
    let k = PX_PER_MM * 1e3;
    let (w, h) = ((hi[0] - lo[0]) * k, (hi[1] - lo[1]) * k);
    let px = |p: [f64; 3]| (MARGIN + (p[0] - lo[0]) * k, MARGIN + (hi[1] - p[1]) * k);
    let colours = [("#cfe3f5", "#4a78a8"), ("#8c8c8c", "#3c3c3c")];
    let mut facing: Vec<(f64, usize, &Triangle)> = meshes
        .iter()
        .enumerate()
        .flat_map(|(m, tris)| {
            tris.iter()
                .filter(|t| shapes::normal(t)[2] > 1e-9)
                .map(move |t| ((t[0][2] + t[1][2] + t[2][2]) / 3.0, m, t))
        })
        .collect();
    facing.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" font-family="sans-serif" font-size="12">"#,
        (w + 2.0 * MARGIN).max(380.0),
        h + 2.0 * MARGIN + 24.0
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="20">{title}: front view (x–y), {} x {} mm</text>"#,
        mm(hi[0] - lo[0]),
        mm(hi[1] - lo[1])
    );
    for (_, m, t) in facing {
        let (fill, stroke) = colours[m.min(colours.len() - 1)];
        let points: Vec<String> = t
            .iter()
            .map(|&p| {
                let (x, y) = px(p);
                format!("{x:.2},{y:.2}")
            })
            .collect();
        let _ = writeln!(
            s,
            r#"<polygon points="{}" fill="{fill}" stroke="{stroke}" stroke-width="0.5" stroke-linejoin="round"/>"#,
            points.join(" ")
        );
    }
    // the drive axis
    let y = (MARGIN + h + 20.0).round();
    let _ = writeln!(
        s,
        r#"<line x1="{MARGIN}" y1="{y}" x2="{:.2}" y2="{y}" stroke="black" stroke-width="1"/><polygon points="{:.2},{:.2} {:.2},{y} {:.2},{:.2}" fill="black"/><text x="{:.2}" y="{:.2}">drive x</text>"#,
        MARGIN + w,
        MARGIN + w - 6.0,
        y - 4.0,
        MARGIN + w + 2.0,
        MARGIN + w - 6.0,
        y + 4.0,
        MARGIN + w / 2.0 - 20.0,
        y + 16.0
    );
    s.push_str("</svg>\n");
    s
}
