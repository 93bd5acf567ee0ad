//! Tables and charts of many runs (`gdamp sweep`, `gdamp converge`): a results table of typed
//! columns written as CSV and Parquet, and a chart of curves with optional error bars.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;

use crate::error::{Error, Result};
use crate::output::{both, e2s, write_table, DrawResult, Format, FAMILY};

/// One column of a results table; `None` is a missing value (null in Parquet, empty in CSV).
#[derive(Clone, Debug, PartialEq)]
pub enum ResultColumn {
    F64(String, Vec<Option<f64>>),
    U64(String, Vec<Option<u64>>),
    Str(String, Vec<Option<String>>),
}

impl ResultColumn {
    fn len(&self) -> usize {
        match self {
            ResultColumn::F64(_, v) => v.len(),
            ResultColumn::U64(_, v) => v.len(),
            ResultColumn::Str(_, v) => v.len(),
        }
    }

    fn to_polars(&self) -> Column {
        match self {
            ResultColumn::F64(n, v) => Column::new(n.as_str().into(), v.as_slice()),
            ResultColumn::U64(n, v) => Column::new(n.as_str().into(), v.as_slice()),
            ResultColumn::Str(n, v) => Column::new(n.as_str().into(), v.as_slice()),
        }
    }
}

/// Writes `columns` as `dir/name.csv` and `dir/name.parquet`; returns the files written.
pub fn write_results(dir: &Path, name: &str, columns: &[ResultColumn]) -> Result<Vec<PathBuf>> {
    let height = columns.first().map(|c| c.len()).unwrap_or(0);
    let mut df = DataFrame::new(height, columns.iter().map(|c| c.to_polars()).collect())
        .map_err(|e| Error::Scene(format!("cannot build the results table: {e}")))?;
    [Format::Csv, Format::Parquet]
        .into_iter()
        .map(|f| write_table(&mut df, dir, name, f))
        .collect()
}

/// One curve of a [`Chart`]: points (x, y, optional error half-width), drawn as a line with
/// markers, or dashed without markers (`model`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curve {
    /// Its legend entry; empty: none (a curve whose colour and line the legend already names).
    pub label: String,
    pub points: Vec<(f64, f64, Option<f64>)>,
    pub model: bool,
    /// Curves of one group share a colour (a simulated curve and the models drawn beside it);
    /// None: a colour of its own.
    pub group: Option<usize>,
    /// A model drawn dotted rather than dashed (a second model beside the first).
    pub dotted: bool,
}

/// Points drawn as large markers on top of the curves: crosses (e.g. where a method breaks
/// down) or, with `ring`, hollow circles (e.g. the point chosen).
#[derive(Clone, Debug, PartialEq)]
pub struct Marks {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub ring: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub curves: Vec<Curve>,
    pub marks: Vec<Marks>,
    /// Legend in the upper right corner (default: lower right).
    pub legend_top: bool,
}

/// How a chart's axis names a scene key: the quantity and unit a reader expects, and the
/// factor from the scene's SI value to the axis's unit (amplitudes in mm, not m).
#[derive(Clone, Debug, PartialEq)]
pub struct KeyAxis {
    pub label: String,
    pub scale: f64,
}

/// The axis of a scene key; a key without a known quantity is named as it is written. A field
/// of one of a list of tables (`species[1].radius`) is named with its place.
pub fn key_axis(key: &str) -> KeyAxis {
    if let Some((list, field)) = key.split_once("].") {
        let (label, scale) = match field {
            "mass_fraction" => ("share of the grains' mass", 1.0),
            "fraction" => ("share of the grains by number", 1.0),
            "count" => ("grains", 1.0),
            "radius" => ("grain radius [mm]", 1e3),
            "density" => ("grain density [kg/m^3]", 1.0),
            "youngs_modulus" => ("Young's modulus [GPa]", 1e-9),
            "restitution" => ("restitution", 1.0),
            "friction" => ("friction coefficient", 1.0),
            "size" => ("size [m]", 1.0),
            _ => (field, 1.0),
        };
        return KeyAxis {
            label: format!("{list}] {label}"),
            scale,
        };
    }
    let (label, scale) = match key {
        "drive.amplitude" => ("amplitude A [mm]", 1e3),
        "drive.frequency" => ("drive frequency f [Hz]", 1.0),
        "drive.mass" => ("container mass M [kg]", 1.0),
        "drive.damping_ratio" => ("container damping ratio", 1.0),
        "drive.force" => ("forcing amplitude [N]", 1.0),
        "drive.forcing_frequency" => ("forcing frequency [Hz]", 1.0),
        "particles.count" => ("grains N", 1.0),
        "particles.solid_fraction" => ("solid fraction of the box", 1.0),
        "particles.radius" => ("grain radius R [mm]", 1e3),
        "particles.density" => ("grain density [kg/m^3]", 1.0),
        "material.youngs_modulus" => ("Young's modulus E [GPa]", 1e-9),
        "material.poisson_ratio" => ("Poisson's ratio", 1.0),
        "material.restitution" => ("coefficient of restitution e", 1.0),
        "material.friction" => ("friction coefficient mu", 1.0),
        "contact.reference_velocity" => ("reference velocity [m/s]", 1.0),
        "contact.skin" => ("neighbour skin [mm]", 1e3),
        "container.wall_thickness" => ("wall thickness [mm]", 1e3),
        "container.scale" => ("mesh scale", 1.0),
        "time.dt" => ("time step dt [s]", 1.0),
        "time.dt_fraction" => ("time step dt / tau_H", 1.0),
        _ => {
            return KeyAxis {
                label: key.to_string(),
                scale: 1.0,
            }
        }
    };
    KeyAxis {
        label: label.to_string(),
        scale,
    }
}

/// One key's value as a legend writes it, in the axis's unit: `amplitude A = 18.5 mm`,
/// `species[1] grain radius = 2 mm`; a value that is not a number stays `KEY=VALUE`.
pub fn key_value_text(key: &str, value: &str) -> String {
    if key == "container.cavities" {
        if let Some(text) = cavities_text(value) {
            return text;
        }
    }
    if key == "container.mesh" || key.ends_with("].mesh") {
        return format!("cavity {}", mesh_name(value));
    }
    if key == "container.obstacles" {
        if let Some(text) = obstacles_text(value) {
            return text;
        }
    }
    let Ok(x) = value.trim().parse::<f64>() else {
        return format!("{key}={value}");
    };
    let axis = key_axis(key);
    let (name, unit) = match axis.label.rsplit_once(" [") {
        Some((name, unit)) => (name, format!(" {}", unit.trim_end_matches(']'))),
        None => (axis.label.as_str(), String::new()),
    };
    let digits = format!("{:.4}", x * axis.scale);
    let digits = digits.trim_end_matches('0').trim_end_matches('.');
    format!("{name} = {digits}{unit}")
}

/// A list of cavities as a reader names it: `2 cavities, 60 + 120 mm along x` where they differ
/// along one side only, their whole sizes otherwise, and their grains where the list gives them.
/// None for what is not a list of `{size = [x, y, z], ...}` tables.
fn cavities_text(value: &str) -> Option<String> {
    let table: toml::Table = toml::from_str(&format!("v = {value}")).ok()?;
    let list = table.get("v")?.as_array().filter(|l| !l.is_empty())?;
    let mut sizes = Vec::new();
    let mut counts = Vec::new();
    for cavity in list {
        let cavity = cavity.as_table()?;
        let size = cavity.get("size")?.as_array()?;
        let mm: Option<Vec<f64>> = size.iter().map(|v| Some(number(v)? * 1e3)).collect();
        let mm = mm.filter(|m| m.len() == 3)?;
        sizes.push([mm[0], mm[1], mm[2]]);
        if let Some(c) = cavity.get("count") {
            counts.push(number(c)?);
        }
    }
    let mm = |x: f64| {
        let t = format!("{x:.2}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    let n = sizes.len();
    let mut text = format!("{n} {}", if n == 1 { "cavity" } else { "cavities" });
    let differ: Vec<usize> = (0..3)
        .filter(|&i| sizes.iter().any(|s| s[i] != sizes[0][i]))
        .collect();
    let whole = |s: &[f64; 3]| format!("{} x {} x {}", mm(s[0]), mm(s[1]), mm(s[2]));
    match differ.as_slice() {
        [] => text += &format!(" of {} mm", whole(&sizes[0])),
        [i] => {
            let sides: Vec<String> = sizes.iter().map(|s| mm(s[*i])).collect();
            text += &format!(", {} mm along {}", sides.join(" + "), ["x", "y", "z"][*i]);
        }
        _ => {
            let all: Vec<String> = sizes.iter().map(whole).collect();
            text += &format!(", {} mm", all.join(" + "));
        }
    }
    if counts.len() == n {
        let grains: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
        text += &format!(" ({} grains)", grains.join(" + "));
    }
    Some(text)
}

/// A mesh file as a reader names it: its file name without folder, quotes or `.stl`.
fn mesh_name(path: &str) -> &str {
    let path = path.trim().trim_matches(|c| c == '"' || c == '\'');
    let name = path.rsplit(['/', '\\']).next().unwrap_or(path);
    name.strip_suffix(".stl").unwrap_or(name)
}

/// A list of obstacles by their meshes' names (`with obstacle-post`), nothing for none (the
/// legend leaves it out). None for what is not a list of `{mesh = "..."}` tables.
fn obstacles_text(value: &str) -> Option<String> {
    let table: toml::Table = toml::from_str(&format!("v = {value}")).ok()?;
    let list = table.get("v")?.as_array()?;
    let names: Option<Vec<&str>> = list
        .iter()
        .map(|o| Some(mesh_name(o.as_table()?.get("mesh")?.as_str()?)))
        .collect();
    let names = names?;
    Some(if names.is_empty() {
        String::new()
    } else {
        format!("with {}", names.join(" + "))
    })
}

/// A TOML number, integer or float.
fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

fn range(v: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && (!log || *x > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = ((h - l) * 0.08).max(0.05);
        (10f64.powf(l - pad), 10f64.powf(h + pad))
    } else {
        let span = (hi - lo).abs().max(1e-12 * hi.abs().max(1.0));
        (lo - 0.08 * span, hi + 0.08 * span)
    }
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, c: &Chart) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    let xs = c
        .curves
        .iter()
        .flat_map(|k| k.points.iter().map(|p| p.0))
        .chain(c.marks.iter().flat_map(|m| m.points.iter().map(|p| p.0)));
    let ys = c
        .curves
        .iter()
        .flat_map(|k| {
            k.points.iter().flat_map(|p| {
                let e = p.2.unwrap_or(0.0);
                [p.1 - e, p.1 + e, p.1]
            })
        })
        .chain(c.marks.iter().flat_map(|m| m.points.iter().map(|p| p.1)));
    let (x0, x1) = range(xs, c.log_x);
    let (y0, y1) = range(ys, c.log_y);
    // plotters types the chart by its axes: one body for the four combinations
    macro_rules! body {
        ($xr:expr, $yr:expr) => {{
            let mut chart = ChartBuilder::on(&root)
                .caption(&c.title, (FAMILY, 20))
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(72)
                .build_cartesian_2d($xr, $yr)
                .map_err(e2s)?;
            chart
                .configure_mesh()
                .x_desc(c.x_label.as_str())
                .y_desc(c.y_label.as_str())
                .label_style((FAMILY, 15))
                .draw()
                .map_err(e2s)?;
            for (i, k) in c.curves.iter().enumerate() {
                let colour = palette(k.group.unwrap_or(i));
                let pts: Vec<(f64, f64)> = k
                    .points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .map(|p| (p.0, p.1))
                    .collect();
                if k.model {
                    let (dash, gap) = if k.dotted { (2, 4) } else { (6, 4) };
                    let drawn = chart
                        .draw_series(DashedLineSeries::new(
                            pts,
                            dash,
                            gap,
                            colour.stroke_width(2),
                        ))
                        .map_err(e2s)?;
                    if !k.label.is_empty() {
                        // the legend's line dashed as the curve's: four pieces along 20 px
                        let pieces: [(i32, i32); 4] = if k.dotted {
                            [(0, 2), (6, 8), (12, 14), (18, 20)]
                        } else {
                            [(0, 6), (10, 16), (20, 20), (20, 20)]
                        };
                        drawn.label(k.label.clone()).legend(move |(x, y)| {
                            let piece = |k: usize| {
                                PathElement::new(
                                    vec![(pieces[k].0, 0), (pieces[k].1, 0)],
                                    colour.stroke_width(2),
                                )
                            };
                            EmptyElement::at((x, y)) + piece(0) + piece(1) + piece(2) + piece(3)
                        });
                    }
                    continue;
                }
                let drawn = chart
                    .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                    .map_err(e2s)?;
                if !k.label.is_empty() {
                    drawn.label(k.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                    .map_err(e2s)?;
                let bars: Vec<_> = k
                    .points
                    .iter()
                    .filter_map(|p| {
                        let e = p.2?;
                        (p.0.is_finite() && p.1.is_finite() && e > 0.0)
                            .then(|| PathElement::new(vec![(p.0, p.1 - e), (p.0, p.1 + e)], colour))
                    })
                    .collect();
                chart.draw_series(bars).map_err(e2s)?;
            }
            for m in &c.marks {
                let shown = m
                    .points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite());
                if m.ring {
                    chart
                        .draw_series(shown.map(|&p| Circle::new(p, 10, BLACK.stroke_width(2))))
                        .map_err(e2s)?
                        .label(m.label.clone())
                        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.stroke_width(2)));
                    continue;
                }
                chart
                    .draw_series(shown.map(|&p| Cross::new(p, 8, BLACK.stroke_width(2))))
                    .map_err(e2s)?
                    .label(m.label.clone())
                    .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .label_font((FAMILY, 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(if c.legend_top {
                    SeriesLabelPosition::UpperRight
                } else {
                    SeriesLabelPosition::LowerRight
                })
                .draw()
                .map_err(e2s)?;
        }};
    }
    match (c.log_x, c.log_y) {
        (false, false) => body!(x0..x1, y0..y1),
        (true, false) => body!((x0..x1).log_scale(), y0..y1),
        (false, true) => body!(x0..x1, (y0..y1).log_scale()),
        (true, true) => body!((x0..x1).log_scale(), (y0..y1).log_scale()),
    }
    root.present().map_err(e2s)
}

/// Where a chart given as one path goes: its directory (`.` when the path has none) and its
/// file stem, `default` when it has none.
pub fn chart_place<'a>(path: &'a Path, default: &str) -> (&'a Path, String) {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| default.into());
    (dir, stem)
}

/// Draws `chart` into `dir/name.svg` and `dir/name.png` (text in the embedded font).
pub fn write_chart(dir: &Path, name: &str, chart: &Chart) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    both(dir, name, &mut out, |a| draw(a, chart), |a| draw(a, chart))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn keys_become_quantities_with_units() {
        let a = super::key_axis("drive.amplitude");
        assert_eq!(a.label, "amplitude A [mm]");
        assert_eq!(0.0128 * a.scale, 12.8);
        assert_eq!(super::key_axis("material.youngs_modulus").scale, 1e-9);
        assert_eq!(
            super::key_value_text("drive.amplitude", "0.0185"),
            "amplitude A = 18.5 mm"
        );
        assert_eq!(
            super::key_value_text("species[1].radius", "0.0026667"),
            "species[1] grain radius = 2.6667 mm"
        );
        assert_eq!(
            super::key_value_text("material.friction", "0.1"),
            "friction coefficient mu = 0.1"
        );
        // a list of cavities by what differs between them (the parts study's legend)
        assert_eq!(
            super::key_value_text(
                "container.cavities",
                "[{size=[0.06,0.05,0.05]},{size=[0.12,0.05,0.05]}]"
            ),
            "2 cavities, 60 + 120 mm along x"
        );
        assert_eq!(
            super::key_value_text("container.cavities", "[{size=[0.05,0.05,0.05]}]"),
            "1 cavity of 50 x 50 x 50 mm"
        );
        assert_eq!(
            super::key_value_text(
                "container.cavities",
                "[{size=[0.05,0.05,0.05],count=300},{size=[0.05,0.03,0.03],count=100}]"
            ),
            "2 cavities, 50 x 50 x 50 + 50 x 30 x 30 mm (300 + 100 grains)"
        );
        // meshes and obstacles by their files' names (the shapes study's legend)
        assert_eq!(
            super::key_value_text("container.mesh", "../meshes/hourglass-1.stl"),
            "cavity hourglass-1"
        );
        assert_eq!(
            super::key_value_text(
                "container.obstacles",
                "[{mesh=\"../meshes/obstacle-post.stl\"}]"
            ),
            "with obstacle-post"
        );
        assert_eq!(super::key_value_text("container.obstacles", "[]"), "");
        assert_eq!(
            super::key_value_text("container.obstacles", "[{size=1}]"),
            "container.obstacles=[{size=1}]"
        );
        // what is not a list of sized cavities is shown as written
        assert_eq!(
            super::key_value_text("container.cavities", "[]"),
            "container.cavities=[]"
        );
        assert_eq!(
            super::key_value_text("container.cavities", "[]x"),
            "container.cavities=[]x"
        );
        // an unknown key is shown as written, unscaled
        let other = super::key_axis("container.cavities");
        assert_eq!(
            (other.label.as_str(), other.scale),
            ("container.cavities", 1.0)
        );
    }

    use super::*;

    #[test]
    fn table_and_chart_are_written() {
        let dir = std::env::temp_dir().join(format!("gdamp-study-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cols = vec![
            ResultColumn::F64("a".into(), vec![Some(1.0), None]),
            ResultColumn::U64("n".into(), vec![Some(3), Some(4)]),
            ResultColumn::Str("s".into(), vec![None, Some("x".into())]),
        ];
        let files = write_results(&dir, "results", &cols).unwrap();
        let csv = std::fs::read_to_string(&files[0]).unwrap();
        assert_eq!(csv.lines().next().unwrap(), "a,n,s");
        assert_eq!(csv.lines().count(), 3);
        for log in [false, true] {
            let chart = Chart {
                title: "t".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                log_x: log,
                log_y: log,
                curves: vec![Curve {
                    label: "c".into(),
                    points: vec![(1.0, 1.0, Some(0.1)), (2.0, 3.0, None)],
                    model: false,
                    ..Curve::default()
                }],
                marks: vec![Marks {
                    label: "m".into(),
                    points: vec![(2.0, 3.0)],
                    ring: log,
                }],
                legend_top: log,
            };
            let files = write_chart(&dir, "chart", &chart).unwrap();
            assert!(std::fs::metadata(&files[1]).unwrap().len() > 1000);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
