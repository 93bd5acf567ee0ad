//! Designing a damper for a band of amplitudes (the thesis's chapter-5 question): a table of
//! one cavity's simulated efficiency on a grid of grain count, amplitude and gap, interpolated;
//! a design (cavities side by side under one prescribed drive, so independent) scored by its
//! cavities' curves weighted by mass; and the search for the design whose worst efficiency over
//! the band is highest. No engine here: the caller simulates the grid and hands over the results.
//!
//! The table's coordinates follow the quasi-particle model (docs/physics.md 6): a cavity's efficiency
//! depends on its length L and amplitude A mostly through x = A / L_g, where L_g = L - (the
//! grains' packed layer) is the gap the lump crosses; at fixed x it varies only slowly with A and
//! with the grain count. So each (count, amplitude) pair of the grid holds a curve of eta against
//! x, sampled densely where eta rises steeply (x from 0.15 to 0.45, around the optimum 1/pi), and
//! the interpolation is monotone cubic (PCHIP) in ln x along a curve, linear in ln A between
//! amplitudes and linear in ln(count) between counts.

use std::collections::BinaryHeap;

use serde::Serialize;

use crate::quasi::{collision_phase, eta_of_phase, DEFAULT_PACKING};

/// The x = A / L_g levels a curve may be sampled at (a curve takes those the search needs).
pub const X_LEVELS: [f64; 13] = [
    0.03, 0.06, 0.1, 0.15, 0.2, 0.24, 0.28, 0.32, 0.37, 0.45, 0.6, 0.9, 1.5,
];

/// The grain counts the table is built at: the smallest share a search gives a cavity
/// (`total / parts`), doubling up to the total (a cavity's count is interpolated in ln(count)
/// between them).
pub fn count_levels(total: usize, parts: usize) -> Vec<usize> {
    let mut levels = Vec::new();
    let mut n = total as f64 / parts.max(1) as f64;
    while n < total as f64 * 0.99 {
        levels.push((n.round() as usize).max(1));
        n *= 2.0;
    }
    levels.push(total);
    levels.dedup();
    levels
}

/// The amplitudes the table is built at: geometric from the band's lower to its upper edge,
/// at most a factor of two apart.
pub fn amplitude_levels(band: Band) -> Vec<f64> {
    let steps = ((band.max / band.min).ln() / 2f64.ln()).ceil().max(1.0) as usize;
    (0..=steps)
        .map(|i| band.min * (band.max / band.min).powf(i as f64 / steps as f64))
        .collect()
}

/// A band of amplitudes, m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Band {
    pub min: f64,
    pub max: f64,
}

impl Band {
    pub fn new(min: f64, max: f64) -> Result<Band, String> {
        if !(min.is_finite() && max.is_finite() && min > 0.0) {
            return Err(format!(
                "band {min}..{max}: amplitudes are positive lengths in m (e.g. 0.01..0.07)"
            ));
        }
        if min >= max {
            return Err(format!(
                "band {min}..{max} is reversed or empty: give A_MIN..A_MAX with A_MIN < A_MAX"
            ));
        }
        Ok(Band { min, max })
    }

    /// `points` amplitudes evenly spaced from the lower edge to the upper.
    pub fn samples(&self, points: usize) -> Vec<f64> {
        let n = points.max(2);
        (0..n)
            .map(|i| self.min + (self.max - self.min) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

/// The cavity's cross-section and grains: what turns a count into a packed layer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// The two sides across the drive axis, m.
    pub cross_section: [f64; 2],
    pub radius: f64,
}

impl Cell {
    pub fn grain_volume(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3)
    }

    /// Thickness of `count` grains packed across the section at random packing (0.60, as
    /// `gdamp predict`), m.
    pub fn layer(&self, count: f64) -> f64 {
        count * self.grain_volume()
            / (DEFAULT_PACKING * self.cross_section[0] * self.cross_section[1])
    }

    /// The gap L_g of a cavity of `length` holding `count` grains, m.
    pub fn gap(&self, length: f64, count: f64) -> f64 {
        length - self.layer(count)
    }

    /// The shortest cavity `count` grains can be put into at random, at most `max_fill` of its
    /// volume (the engine's insertion limit), and at least three grains long.
    pub fn min_length(&self, count: f64, max_fill: f64) -> f64 {
        let fill = count * self.grain_volume()
            / (max_fill * self.cross_section[0] * self.cross_section[1]);
        fill.max(6.0 * self.radius)
    }
}

/// Whether a table point is part of the grid the search interpolates, or held out to check
/// the interpolation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Grid,
    Check,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Grid => "grid",
            Role::Check => "check",
        }
    }
}

/// One simulated cavity: its count, length and amplitude, and what the run gave.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TablePoint {
    pub role: Role,
    pub count: usize,
    pub length: f64,
    pub amplitude: f64,
    pub eta: f64,
    pub eta_std: Option<f64>,
    pub eta_stderr: Option<f64>,
    pub periods: u32,
    pub regime: Option<String>,
}

/// A point to simulate: what the caller runs to fill the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPoint {
    pub role: Role,
    pub count: usize,
    pub length: f64,
    pub amplitude: f64,
}

/// What the table must cover: the counts, lengths and amplitudes a search may ask for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coverage {
    pub band: Band,
    pub total_count: usize,
    /// The grains are shared among cavities in this many equal parts.
    pub parts: usize,
    pub max_length: f64,
    /// The engine's insertion limit (solid fraction of a cavity).
    pub max_fill: f64,
}

/// The grid a search over `cover` needs: at each count level and amplitude level, the x
/// levels that bracket every x a cavity of that count can have at that amplitude or its
/// neighbouring levels (interpolation in A reads the curves on both sides at the same x).
pub fn grid(cell: &Cell, cover: &Coverage) -> Vec<GridPoint> {
    let amps = amplitude_levels(cover.band);
    let mut out = Vec::new();
    for n in count_levels(cover.total_count, cover.parts) {
        let nf = n as f64;
        let g_max = cell.gap(cover.max_length, nf);
        let g_min = cell.gap(cell.min_length(nf, cover.max_fill), nf);
        if g_max <= 0.0 || g_min <= 0.0 {
            continue;
        }
        for (j, &a) in amps.iter().enumerate() {
            let below = amps[j.saturating_sub(1)];
            let above = amps[(j + 1).min(amps.len() - 1)];
            let (lo, hi) = (below / g_max, above / g_min);
            let first = X_LEVELS.iter().rposition(|&x| x <= lo).unwrap_or(0);
            let last = X_LEVELS
                .iter()
                .position(|&x| x >= hi)
                .unwrap_or(X_LEVELS.len() - 1);
            for &x in &X_LEVELS[first..=last] {
                let length = a / x + cell.layer(nf);
                if length < cell.min_length(nf, cover.max_fill) {
                    continue;
                }
                out.push(GridPoint {
                    role: Role::Grid,
                    count: n,
                    length,
                    amplitude: a,
                });
            }
        }
    }
    out
}

/// Points off the grid in every coordinate (counts and amplitudes between levels, x between
/// levels), simulated to measure the interpolation error.
pub fn check_points(cell: &Cell, cover: &Coverage) -> Vec<GridPoint> {
    let counts = count_levels(cover.total_count, cover.parts);
    let amps = amplitude_levels(cover.band);
    let xs = [0.22, 0.3, 0.5, 1.0];
    let mut out = Vec::new();
    for (i, w) in counts.windows(2).enumerate() {
        let n = ((w[0] * w[1]) as f64).sqrt().round() as usize;
        for (j, v) in amps.windows(2).enumerate() {
            let a = (v[0] * v[1]).sqrt();
            let x = xs[(i + j) % xs.len()];
            let length = a / x + cell.layer(n as f64);
            if length <= cover.max_length && length >= cell.min_length(n as f64, cover.max_fill) {
                out.push(GridPoint {
                    role: Role::Check,
                    count: n,
                    length,
                    amplitude: a,
                });
            }
        }
    }
    out
}

/// One count's curves: (count, [(amplitude, [(x, eta)] ascending in x)] ascending in amplitude).
type CountLevel = (usize, Vec<(f64, Vec<(f64, f64)>)>);

/// The simulated table, ready to interpolate.
#[derive(Clone, Debug)]
pub struct Table {
    pub cell: Cell,
    pub points: Vec<TablePoint>,
    /// count level -> amplitude level -> curve (x ascending, eta)
    levels: Vec<CountLevel>,
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Where `v` lies between sorted levels: (index, weight of the next), linear in ln.
fn bracket(levels: &[f64], v: f64) -> Option<(usize, f64)> {
    let n = levels.len();
    if n == 0 || v < levels[0] * (1.0 - 1e-9) || v > levels[n - 1] * (1.0 + 1e-9) {
        return None;
    }
    if n == 1 {
        return Some((0, 0.0));
    }
    let i = levels.partition_point(|&l| l <= v).clamp(1, n - 1) - 1;
    let t = (v / levels[i]).ln() / (levels[i + 1] / levels[i]).ln();
    Some((i, t.clamp(0.0, 1.0)))
}

/// The quasi-particle model's eta at x = A / L_g (None below A_0, x < 1/pi).
pub fn model_at(x: f64) -> Option<f64> {
    if x.is_nan() || x < 1.0 / std::f64::consts::PI {
        return None;
    }
    collision_phase(1.0 / x).map(eta_of_phase)
}

/// Monotone cubic (Fritsch-Carlson) through `pts` (x ascending) at `u`, in the variable ln x.
fn pchip(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    let n = pts.len();
    if n == 0 {
        return None;
    }
    if n == 1 {
        return same(pts[0].0, x).then_some(pts[0].1);
    }
    let u: Vec<f64> = pts.iter().map(|p| p.0.ln()).collect();
    let q = x.ln();
    if q < u[0] - 1e-9 || q > u[n - 1] + 1e-9 {
        return None;
    }
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let h: Vec<f64> = (0..n - 1).map(|i| u[i + 1] - u[i]).collect();
    let d: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    let mut m = vec![0.0; n];
    if n == 2 {
        m = vec![d[0], d[0]];
    } else {
        for i in 1..n - 1 {
            if d[i - 1] * d[i] > 0.0 {
                let (w1, w2) = (2.0 * h[i] + h[i - 1], h[i] + 2.0 * h[i - 1]);
                m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
            }
        }
        let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
            let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
            if s * d0 <= 0.0 {
                0.0
            } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
                3.0 * d0
            } else {
                s
            }
        };
        m[0] = end(h[0], h[1], d[0], d[1]);
        m[n - 1] = end(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
    }
    let i = u.partition_point(|&v| v <= q).clamp(1, n - 1) - 1;
    let t = ((q - u[i]) / h[i]).clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    Some(
        (2.0 * t3 - 3.0 * t2 + 1.0) * y[i]
            + (t3 - 2.0 * t2 + t) * h[i] * m[i]
            + (-2.0 * t3 + 3.0 * t2) * y[i + 1]
            + (t3 - t2) * h[i] * m[i + 1],
    )
}

impl Table {
    /// The table of these points (the grid ones are interpolated; check points are kept to be
    /// compared). Points with the same count and amplitude form one curve in x.
    pub fn new(cell: Cell, points: Vec<TablePoint>) -> Table {
        let mut levels: Vec<CountLevel> = Vec::new();
        for p in points.iter().filter(|p| p.role == Role::Grid) {
            let gap = cell.gap(p.length, p.count as f64);
            if !(gap > 0.0 && p.eta.is_finite()) {
                continue;
            }
            let x = p.amplitude / gap;
            let at = match levels.iter().position(|l| l.0 == p.count) {
                Some(i) => i,
                None => {
                    levels.push((p.count, Vec::new()));
                    levels.len() - 1
                }
            };
            let amps = &mut levels[at].1;
            let curve = match amps.iter().position(|c| same(c.0, p.amplitude)) {
                Some(i) => i,
                None => {
                    amps.push((p.amplitude, Vec::new()));
                    amps.len() - 1
                }
            };
            amps[curve].1.push((x, p.eta));
        }
        levels.sort_by_key(|l| l.0);
        for l in &mut levels {
            l.1.sort_by(|a, b| a.0.total_cmp(&b.0));
            for c in &mut l.1 {
                c.1.sort_by(|a, b| a.0.total_cmp(&b.0));
                c.1.dedup_by(|a, b| same(a.0, b.0));
            }
        }
        Table {
            cell,
            points,
            levels,
        }
    }

    /// One curve's eta at x: PCHIP inside it; beyond its largest x (deep in collect-and-collide)
    /// the last value scaled by the quasi-particle model, which holds its shape there.
    fn curve_eta(curve: &[(f64, f64)], x: f64) -> Option<f64> {
        let &(x_last, eta_last) = curve.last()?;
        if x > x_last {
            return Some(eta_last * model_at(x)? / model_at(x_last)?);
        }
        pchip(curve, x)
    }

    fn at_count(amps: &[(f64, Vec<(f64, f64)>)], x: f64, amplitude: f64) -> Option<f64> {
        let levels: Vec<f64> = amps.iter().map(|a| a.0).collect();
        let (j, t) = bracket(&levels, amplitude)?;
        let lo = Self::curve_eta(&amps[j].1, x)?;
        if t == 0.0 {
            return Some(lo);
        }
        let hi = Self::curve_eta(&amps[j + 1].1, x)?;
        Some(lo + t * (hi - lo))
    }

    /// eta of a cavity of `length` holding `count` grains (fractional counts allowed) at
    /// `amplitude`; None outside the table.
    pub fn eta(&self, count: f64, length: f64, amplitude: f64) -> Option<f64> {
        let gap = self.cell.gap(length, count);
        if gap.is_nan() || gap <= 0.0 {
            return None;
        }
        let x = amplitude / gap;
        let counts: Vec<f64> = self.levels.iter().map(|l| l.0 as f64).collect();
        // a grain or two beyond the end levels (whole-grain shares of the smallest part) reads
        // the end level
        let count = match (counts.first(), counts.last()) {
            (Some(&lo), Some(&hi)) if count >= 0.95 * lo && count <= 1.05 * hi => {
                count.clamp(lo, hi)
            }
            _ => return None,
        };
        let (i, t) = bracket(&counts, count)?;
        let lo = Self::at_count(&self.levels[i].1, x, amplitude)?;
        if t == 0.0 {
            return Some(lo);
        }
        let hi = Self::at_count(&self.levels[i + 1].1, x, amplitude)?;
        Some(lo + t * (hi - lo))
    }

    /// The table as CSV (one line per simulated cavity).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "role,count,length,amplitude,gap,x,eta,eta_std,eta_stderr,periods,regime,eta_model\n",
        );
        let opt = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
        for p in &self.points {
            let gap = self.cell.gap(p.length, p.count as f64);
            s += &format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                p.role.name(),
                p.count,
                p.length,
                p.amplitude,
                gap,
                p.amplitude / gap,
                p.eta,
                opt(p.eta_std),
                opt(p.eta_stderr),
                p.periods,
                p.regime.clone().unwrap_or_default(),
                opt(model_at(p.amplitude / gap)),
            );
        }
        s
    }

    /// Reads [`Table::to_csv`]'s text back (the derived columns are recomputed).
    pub fn from_csv(cell: Cell, text: &str) -> Result<Table, String> {
        let table = crate::output::TextTable::parse(text)?;
        let head: Vec<&str> = table.header.iter().map(String::as_str).collect();
        let col = |name: &str| {
            table
                .column(name)
                .ok_or_else(|| format!("the design table has no column '{name}'"))
        };
        let (role, count, length, amplitude, eta) = (
            col("role")?,
            col("count")?,
            col("length")?,
            col("amplitude")?,
            col("eta")?,
        );
        let optional = |name: &str| optional_col(&head, name);
        let gap_col = optional_col(&head, "gap");
        let (std, stderr, periods, regime) = (
            optional("eta_std"),
            optional("eta_stderr"),
            optional("periods"),
            optional("regime"),
        );
        let mut points = Vec::new();
        for (k, f) in table.rows.iter().enumerate() {
            let bad = |what: &str| format!("design table line {}: {what}", k + 2);
            let get = |i: usize| f.get(i).map(|s| s.trim()).unwrap_or("");
            let num = |i: usize, what: &str| -> Result<f64, String> {
                get(i)
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(&format!("{what} '{}' is not a number", get(i))))
            };
            let opt_num = |i: Option<usize>| i.and_then(|i| get(i).parse::<f64>().ok());
            if let Some(g) = gap_col.and_then(|i| get(i).parse::<f64>().ok()) {
                let own = cell.gap(
                    num(length, "length")?,
                    get(count).parse::<f64>().unwrap_or(0.0),
                );
                if (g - own).abs() > 1e-6 * own.abs().max(1e-3) {
                    return Err(bad(&format!(
                        "its gap {g} m is not this cavity's {own} m: the table was built for \
                         another cross-section or grain size"
                    )));
                }
            }
            points.push(TablePoint {
                role: match get(role) {
                    "grid" => Role::Grid,
                    "check" => Role::Check,
                    other => return Err(bad(&format!("role '{other}' is not grid or check"))),
                },
                count: get(count)
                    .parse()
                    .map_err(|_| bad(&format!("count '{}' is not a whole number", get(count))))?,
                length: num(length, "length")?,
                amplitude: num(amplitude, "amplitude")?,
                eta: num(eta, "eta")?,
                eta_std: opt_num(std),
                eta_stderr: opt_num(stderr),
                periods: periods.and_then(|i| get(i).parse().ok()).unwrap_or(0),
                regime: regime.map(get).filter(|s| !s.is_empty()).map(String::from),
            });
        }
        Ok(Table::new(cell, points))
    }

    /// The interpolation against the held-out check points, and the quasi-particle model
    /// against the grid where it applies.
    pub fn check(&self) -> TableCheck {
        let mut held_out = Vec::new();
        for p in self.points.iter().filter(|p| p.role == Role::Check) {
            held_out.push(CheckPoint {
                count: p.count,
                length: p.length,
                amplitude: p.amplitude,
                x: p.amplitude / self.cell.gap(p.length, p.count as f64),
                eta_simulated: p.eta,
                eta_stderr: p.eta_stderr,
                eta_interpolated: self.eta(p.count as f64, p.length, p.amplitude),
            });
        }
        let errors: Vec<f64> = held_out
            .iter()
            .filter_map(|c| Some(c.eta_interpolated? - c.eta_simulated))
            .collect();
        let model: Vec<f64> = self
            .points
            .iter()
            .filter(|p| p.role == Role::Grid)
            .filter_map(|p| {
                let x = p.amplitude / self.cell.gap(p.length, p.count as f64);
                Some(model_at(x)? - p.eta)
            })
            .collect();
        let stderrs: Vec<f64> = self.points.iter().filter_map(|p| p.eta_stderr).collect();
        TableCheck {
            grid_points: self.points.iter().filter(|p| p.role == Role::Grid).count(),
            interpolation_rms: rms(&errors),
            interpolation_max: max_abs(&errors),
            held_out,
            model_points: model.len(),
            model_mean: (!model.is_empty()).then(|| model.iter().sum::<f64>() / model.len() as f64),
            model_rms: rms(&model),
            model_max: max_abs(&model),
            stderr_median: median(&stderrs),
        }
    }
}

fn optional_col(head: &[&str], name: &str) -> Option<usize> {
    head.iter().position(|h| h.trim() == name)
}

fn rms(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt())
}

fn max_abs(v: &[f64]) -> Option<f64> {
    v.iter().map(|e| e.abs()).reduce(f64::max)
}

fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s.get(s.len() / 2).copied()
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckPoint {
    pub count: usize,
    pub length: f64,
    pub amplitude: f64,
    pub x: f64,
    pub eta_simulated: f64,
    pub eta_stderr: Option<f64>,
    pub eta_interpolated: Option<f64>,
}

/// How good the table is: interpolation against held-out runs, the model against the grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableCheck {
    pub grid_points: usize,
    pub held_out: Vec<CheckPoint>,
    pub interpolation_rms: Option<f64>,
    pub interpolation_max: Option<f64>,
    /// Grid points where the quasi-particle model applies (A >= A_0), and its error there
    /// (model minus simulation).
    pub model_points: usize,
    pub model_mean: Option<f64>,
    pub model_rms: Option<f64>,
    pub model_max: Option<f64>,
    /// The median standard error of a simulated point (the period noise).
    pub stderr_median: Option<f64>,
}

/// One cavity of a design.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CavitySpec {
    pub length: f64,
    pub count: usize,
}

/// How many cavities a design may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CavityCount {
    Exactly(usize),
    AtMost(usize),
}

impl CavityCount {
    fn allows(self, k: usize) -> bool {
        match self {
            CavityCount::Exactly(n) => k == n,
            CavityCount::AtMost(n) => (1..=n).contains(&k),
        }
    }
    fn most(self) -> usize {
        match self {
            CavityCount::Exactly(n) | CavityCount::AtMost(n) => n,
        }
    }
}

/// What to search.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    pub total_count: usize,
    pub max_length: f64,
    pub cavities: CavityCount,
    pub wall_thickness: f64,
    /// Cavity lengths are multiples of this, m.
    pub length_step: f64,
    /// The grains are shared in this many equal parts.
    pub count_parts: usize,
    pub max_fill: f64,
    /// The amplitudes a design is scored at.
    pub amplitudes: Vec<f64>,
    /// How many of the best designs to keep.
    pub keep: usize,
}

/// A design and its predicted efficiency at the search's amplitudes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scored {
    pub cavities: Vec<CavitySpec>,
    pub eta: Vec<f64>,
    pub eta_min: f64,
    pub eta_mean: f64,
}

/// The search's answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Found {
    /// The best designs, best first (worst-case eta, then mean), counts in whole grains.
    pub best: Vec<Scored>,
    /// The best design with each number of cavities (index 0: one cavity).
    pub best_by_cavities: Vec<Option<Scored>>,
    /// Designs scored.
    pub evaluated: u64,
    /// For each of the thresholds asked: how many designs have a higher worst-case eta.
    pub better_than: Vec<u64>,
}

/// Worst and mean of a curve.
fn summary(eta: &[f64]) -> (f64, f64) {
    let min = eta.iter().copied().fold(f64::INFINITY, f64::min);
    (min, eta.iter().sum::<f64>() / eta.len().max(1) as f64)
}

/// Scores a design with whole-grain counts: each cavity's curve weighted by its mass share.
pub fn evaluate(
    table: &Table,
    cavities: &[CavitySpec],
    amplitudes: &[f64],
) -> Result<Scored, String> {
    let total: usize = cavities.iter().map(|c| c.count).sum();
    if total == 0 {
        return Err("a design needs grains".into());
    }
    let mut eta = vec![0.0; amplitudes.len()];
    for c in cavities {
        let w = c.count as f64 / total as f64;
        for (e, &a) in eta.iter_mut().zip(amplitudes) {
            *e += w * table.eta(c.count as f64, c.length, a).ok_or_else(|| {
                format!(
                    "a cavity of {:.1} mm with {} grains at A = {:.1} mm is outside the table \
                     (counts {:?}, amplitudes {:.1}-{:.1} mm)",
                    c.length * 1e3,
                    c.count,
                    a * 1e3,
                    table.count_range(),
                    table.amplitude_range().0 * 1e3,
                    table.amplitude_range().1 * 1e3
                )
            })?;
        }
    }
    let (eta_min, eta_mean) = summary(&eta);
    Ok(Scored {
        cavities: cavities.to_vec(),
        eta,
        eta_min,
        eta_mean,
    })
}

impl Table {
    /// The smallest and largest count level.
    pub fn count_range(&self) -> (usize, usize) {
        (
            self.levels.first().map(|l| l.0).unwrap_or(0),
            self.levels.last().map(|l| l.0).unwrap_or(0),
        )
    }
    /// The smallest and largest amplitude level, m.
    pub fn amplitude_range(&self) -> (f64, f64) {
        let a = self.levels.iter().flat_map(|l| l.1.iter().map(|c| c.0));
        a.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
    }
}

/// Whole counts in proportion to `parts` that add up to `total` (largest remainders).
pub fn share(total: usize, parts: &[usize]) -> Vec<usize> {
    let weights: Vec<f64> = parts.iter().map(|&p| p as f64).collect();
    gdamp_scene::distribution::largest_remainder(total, &weights)
}

/// The thesis's three-part damper (L2/L1 = 2, L3/L1 = 3, grains shared by length) in `length`.
pub fn three_part(total_count: usize, length: f64, wall_thickness: f64) -> Vec<CavitySpec> {
    let l1 = (length - 2.0 * wall_thickness) / 6.0;
    let counts = share(total_count, &[1, 2, 3]);
    (1..=3)
        .zip(counts)
        .map(|(k, count)| CavitySpec {
            length: l1 * k as f64,
            count,
        })
        .collect()
}

#[derive(PartialEq)]
struct Ranked(f64, f64, Vec<usize>);

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    /// Reversed: the heap's top is the worst kept design.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.total_cmp(&self.1))
    }
}

/// One candidate cavity: a length and a number of parts, with its curve already weighted.
struct Candidate {
    length: f64,
    parts: usize,
    weighted: Vec<f64>,
}

/// Searches every design of the spec on the table: lengths on the step, grains in equal parts,
/// cavities unordered (they are independent, so order does not matter), total length with the
/// walls at most the limit. `thresholds`: worst-case etas to rank (e.g. of reference designs).
pub fn search(table: &Table, spec: &Search, thresholds: &[f64]) -> Result<Found, String> {
    let n_amp = spec.amplitudes.len();
    if n_amp == 0 {
        return Err("no amplitudes to score a design at".into());
    }
    let parts = spec.count_parts.max(1);
    let steps = (spec.max_length / spec.length_step + 1e-9).floor() as usize;
    let mut cands = Vec::new();
    for p in 1..=parts {
        let count = spec.total_count as f64 * p as f64 / parts as f64;
        let w = p as f64 / parts as f64;
        let shortest = table.cell.min_length(count, spec.max_fill);
        for s in 1..=steps {
            let length = s as f64 * spec.length_step;
            if length < shortest {
                continue;
            }
            let curve: Option<Vec<f64>> = spec
                .amplitudes
                .iter()
                .map(|&a| table.eta(count, length, a).map(|e| w * e))
                .collect();
            if let Some(weighted) = curve {
                cands.push(Candidate {
                    length,
                    parts: p,
                    weighted,
                });
            }
        }
    }
    if cands.is_empty() {
        let (lo, hi) = table.amplitude_range();
        return Err(format!(
            "no cavity of at most {:.1} mm holding a share of the {} grains is inside the table at \
             every amplitude scored (the table: counts {:?}, amplitudes {:.1}-{:.1} mm): it was \
             built for another band or total; build one for this search (without --table)",
            spec.max_length * 1e3,
            spec.total_count,
            table.count_range(),
            lo * 1e3,
            hi * 1e3
        ));
    }
    let most = spec.cavities.most().min(parts);
    let mut heap: BinaryHeap<Ranked> = BinaryHeap::new();
    let mut best_by: Vec<Option<Ranked>> = (0..most).map(|_| None).collect();
    let mut better = vec![0u64; thresholds.len()];
    let mut evaluated = 0u64;
    let mut chosen: Vec<usize> = Vec::new();
    let mut sums = vec![vec![0.0; n_amp]; most + 1];
    #[allow(clippy::too_many_arguments)]
    fn walk(
        cands: &[Candidate],
        spec: &Search,
        most: usize,
        start: usize,
        parts_left: usize,
        length_used: f64,
        chosen: &mut Vec<usize>,
        sums: &mut Vec<Vec<f64>>,
        heap: &mut BinaryHeap<Ranked>,
        best_by: &mut [Option<Ranked>],
        better: &mut [u64],
        thresholds: &[f64],
        evaluated: &mut u64,
    ) {
        let depth = chosen.len();
        if parts_left == 0 {
            if !spec.cavities.allows(depth) {
                return;
            }
            *evaluated += 1;
            let (min, mean) = summary(&sums[depth]);
            for (b, t) in better.iter_mut().zip(thresholds) {
                if min > *t {
                    *b += 1;
                }
            }
            let r = Ranked(min, mean, chosen.clone());
            let slot = &mut best_by[depth - 1];
            if slot.as_ref().is_none_or(|s| r < *s) {
                *slot = Some(Ranked(min, mean, chosen.clone()));
            }
            if heap.len() < spec.keep.max(1) {
                heap.push(r);
            } else if heap.peek().is_some_and(|worst| r < *worst) {
                heap.pop();
                heap.push(r);
            }
            return;
        }
        if depth == most {
            return;
        }
        let wall = if depth > 0 { spec.wall_thickness } else { 0.0 };
        for i in start..cands.len() {
            let c = &cands[i];
            if c.parts > parts_left {
                continue;
            }
            // the rest must fit in the cavities still allowed
            if parts_left - c.parts > 0 && depth + 1 == most {
                continue;
            }
            let used = length_used + wall + c.length;
            if used > spec.max_length + 1e-9 {
                continue;
            }
            let (head, tail) = sums.split_at_mut(depth + 1);
            for ((t, h), w) in tail[0].iter_mut().zip(&head[depth]).zip(&c.weighted) {
                *t = h + w;
            }
            chosen.push(i);
            walk(
                cands,
                spec,
                most,
                i,
                parts_left - c.parts,
                used,
                chosen,
                sums,
                heap,
                best_by,
                better,
                thresholds,
                evaluated,
            );
            chosen.pop();
        }
    }
    walk(
        &cands,
        spec,
        most,
        0,
        parts,
        0.0,
        &mut chosen,
        &mut sums,
        &mut heap,
        &mut best_by,
        &mut better,
        thresholds,
        &mut evaluated,
    );
    // whole grains, rescored exactly
    let whole = |r: &Ranked| -> Result<Scored, String> {
        let ps: Vec<usize> = r.2.iter().map(|&i| cands[i].parts).collect();
        let counts = share(spec.total_count, &ps);
        let cavities: Vec<CavitySpec> =
            r.2.iter()
                .zip(counts)
                .map(|(&i, count)| CavitySpec {
                    length: cands[i].length,
                    count,
                })
                .collect();
        evaluate(table, &cavities, &spec.amplitudes)
    };
    let mut best: Vec<Scored> = heap
        .into_sorted_vec()
        .iter()
        .map(whole)
        .collect::<Result<_, _>>()?;
    best.sort_by(|a, b| {
        b.eta_min
            .total_cmp(&a.eta_min)
            .then(b.eta_mean.total_cmp(&a.eta_mean))
    });
    let best_by_cavities = best_by
        .iter()
        .map(|r| r.as_ref().map(whole).transpose())
        .collect::<Result<_, _>>()?;
    Ok(Found {
        best,
        best_by_cavities,
        evaluated,
        better_than: better,
    })
}

/// Designs that differ from each other (another number of cavities, or a cavity more than 15%
/// longer or shorter, or more than a tenth of the grains moved), best first, at most `n`.
pub fn distinct(designs: &[Scored], n: usize) -> Vec<Scored> {
    let mut out: Vec<Scored> = Vec::new();
    let differs = |a: &Scored, b: &Scored| {
        if a.cavities.len() != b.cavities.len() {
            return true;
        }
        let sorted = |s: &Scored| {
            let mut c = s.cavities.clone();
            c.sort_by(|x, y| x.length.total_cmp(&y.length));
            c
        };
        let total: usize = a.cavities.iter().map(|c| c.count).sum();
        sorted(a).iter().zip(sorted(b)).any(|(x, y)| {
            (x.length - y.length).abs() > 0.15 * x.length.max(y.length)
                || x.count.abs_diff(y.count) * 10 > total
        })
    };
    for d in designs {
        if out.len() >= n {
            break;
        }
        if out.iter().all(|o| differs(o, d)) {
            out.push(d.clone());
        }
    }
    out
}

/// What a design is in the report.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesignRole {
    Winner,
    RunnerUp,
    BestSingleBox,
    ThreePart,
    /// The scene's own container with all the grains (the seed: the 50 mm cube).
    Scene,
}

impl DesignRole {
    pub fn label(self) -> &'static str {
        match self {
            DesignRole::Winner => "winner",
            DesignRole::RunnerUp => "runner-up",
            DesignRole::BestSingleBox => "best single box",
            DesignRole::ThreePart => "three-part (1:2:3)",
            DesignRole::Scene => "scene's box",
        }
    }
}

/// One amplitude of a design's curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CurvePoint {
    pub amplitude: f64,
    pub eta_predicted: f64,
    pub eta_simulated: Option<f64>,
    pub eta_simulated_std: Option<f64>,
}

/// One design of the report (`--json` `designs[]`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DesignReport {
    pub role: DesignRole,
    pub cavities: Vec<CavitySpec>,
    pub total_length: f64,
    /// Over the band's scoring amplitudes, from the table.
    pub eta_min: f64,
    pub eta_mean: f64,
    /// 1 + how many searched designs have a higher predicted worst-case eta.
    pub rank: Option<u64>,
    /// Over the simulated amplitudes (null when the design was not simulated).
    pub eta_simulated_min: Option<f64>,
    pub eta_simulated_mean: Option<f64>,
    /// The prediction at the simulated amplitudes only, to compare like with like.
    pub eta_predicted_min_at_simulated: Option<f64>,
    pub eta_curve: Vec<CurvePoint>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> Cell {
        Cell {
            cross_section: [0.05, 0.05],
            radius: 0.002,
        }
    }

    /// A table whose every curve is f(x) at all counts and amplitudes.
    fn table_of(f: impl Fn(f64) -> f64, counts: &[usize], amps: &[f64]) -> Table {
        let c = cell();
        let mut pts = Vec::new();
        for &n in counts {
            for &a in amps {
                for &x in &X_LEVELS {
                    let length = a / x + c.layer(n as f64);
                    pts.push(TablePoint {
                        role: Role::Grid,
                        count: n,
                        length,
                        amplitude: a,
                        eta: f(x),
                        eta_std: None,
                        eta_stderr: None,
                        periods: 5,
                        regime: None,
                    });
                }
            }
        }
        Table::new(c, pts)
    }

    #[test]
    fn levels_bracket_the_range() {
        assert_eq!(count_levels(507, 12), vec![42, 85, 169, 338, 507]);
        assert_eq!(count_levels(512, 8), vec![64, 128, 256, 512]);
        let a = amplitude_levels(Band::new(0.01, 0.07).unwrap());
        assert_eq!(a.len(), 4);
        assert!((a[0] - 0.01).abs() < 1e-12 && (a[3] - 0.07).abs() < 1e-12);
        assert!(a.windows(2).all(|w| w[1] / w[0] <= 2.0));
    }

    #[test]
    fn bad_bands_say_why() {
        assert!(Band::new(0.07, 0.01).unwrap_err().contains("reversed"));
        assert!(Band::new(0.01, 0.01).unwrap_err().contains("reversed"));
        assert!(Band::new(-0.01, 0.01).unwrap_err().contains("positive"));
    }

    #[test]
    fn interpolation_is_exact_on_the_grid_and_between_linear_data() {
        // eta linear in ln x: PCHIP reproduces it between the levels
        let t = table_of(|x| 0.5 + 0.1 * x.ln(), &[64, 128], &[0.01, 0.02]);
        let c = cell();
        for &x in &[0.05, 0.1, 0.3, 0.5, 1.0] {
            for &(n, a) in &[(64.0, 0.01), (90.0, 0.013), (128.0, 0.02)] {
                let length = a / x + c.layer(n);
                let got = t.eta(n, length, a).unwrap();
                assert!(
                    (got - (0.5 + 0.1 * x.ln())).abs() < 1e-9,
                    "{x} {n} {a}: {got}"
                );
            }
        }
        // outside the counts and amplitudes: nothing
        assert!(t.eta(200.0, 0.1, 0.015).is_none());
        assert!(t.eta(100.0, 0.1, 0.03).is_none());
        // below the smallest x: nothing; a gap that is not there: nothing
        assert!(t.eta(100.0, 1.0, 0.01).is_none());
        assert!(t.eta(100.0, 0.001, 0.01).is_none());
    }

    #[test]
    fn beyond_the_last_x_the_model_scales_the_last_value() {
        let t = table_of(
            |x| model_at(x).unwrap_or(0.2) * 0.9,
            &[64, 128],
            &[0.01, 0.02],
        );
        let c = cell();
        let x = 4.0;
        let length = 0.01 / x + c.layer(100.0);
        let got = t.eta(100.0, length, 0.01).unwrap();
        assert!((got - 0.9 * model_at(x).unwrap()).abs() < 1e-9, "{got}");
    }

    #[test]
    fn pchip_keeps_a_step_monotone() {
        let pts = [(0.1, 0.0), (0.2, 0.0), (0.3, 1.0), (0.4, 1.0)];
        let mut last = -1.0;
        for i in 0..=100 {
            let x = 0.1 + 0.3 * i as f64 / 100.0;
            let y = pchip(&pts, x).unwrap();
            assert!((-1e-12..=1.0 + 1e-12).contains(&y), "{x}: {y}");
            assert!(y >= last - 1e-12);
            last = y;
        }
    }

    #[test]
    fn a_design_weighs_its_cavities_by_mass() {
        // eta = x / 4 everywhere: each cavity's own value is known by hand
        let t = table_of(|x| x / 4.0, &[64, 512], &[0.01, 0.04]);
        let c = cell();
        let a = 0.02;
        let (n1, n2) = (100usize, 300usize);
        let (x1, x2) = (0.6, 0.9);
        let cav = [
            CavitySpec {
                length: a / x1 + c.layer(n1 as f64),
                count: n1,
            },
            CavitySpec {
                length: a / x2 + c.layer(n2 as f64),
                count: n2,
            },
        ];
        let s = evaluate(&t, &cav, &[a]).unwrap();
        let want = (100.0 * x1 / 4.0 + 300.0 * x2 / 4.0) / 400.0;
        assert!((s.eta[0] - want).abs() < 1e-9, "{} vs {want}", s.eta[0]);
    }

    #[test]
    fn shares_add_up() {
        assert_eq!(share(507, &[1, 2, 3]), vec![85, 169, 253]);
        assert_eq!(share(507, &[1, 1]).iter().sum::<usize>(), 507);
        let tp = three_part(507, 0.25, 0.0);
        assert!((tp.iter().map(|c| c.length).sum::<f64>() - 0.25).abs() < 1e-12);
        assert!((tp[2].length / tp[0].length - 3.0).abs() < 1e-12);
    }

    /// A table whose answer is had by hand: every curve a tent in ln x, 1 at x = 0.32 and 0 from
    /// a factor of 2 away (x <= 0.16, x >= 0.64). One amplitude: one box at the peak, eta 1. Two
    /// amplitudes a factor of 4 apart (10, 40 mm): one box cannot be inside both tents (0 at
    /// best); half the grains in a box at each one's peak give 0.5 at both, and no split does
    /// better (a cavity in one tent is 0 in the other, so min(w, 1 - w) <= 0.5).
    #[test]
    fn the_search_finds_the_hand_optimum() {
        let tent = |ratio: f64| move |x: f64| (1.0 - (x / 0.32).ln().abs() / ratio.ln()).max(0.0);
        let counts = [64usize, 128, 256, 512];
        let amps = [0.01, 0.02, 0.04];
        let t = table_of(tent(2.0), &counts, &amps);
        let c = cell();
        let n = 256usize;
        let spec = |amplitudes: Vec<f64>, cavities| Search {
            total_count: n,
            max_length: 0.3,
            cavities,
            wall_thickness: 0.0,
            length_step: 0.001,
            count_parts: 4,
            max_fill: 0.36,
            amplitudes,
            keep: 20,
        };
        // one amplitude: the best is one box whose gap is A / 0.32
        let f = search(&t, &spec(vec![0.02], CavityCount::AtMost(2)), &[]).unwrap();
        let w = &f.best[0];
        assert!(w.eta_min > 0.99, "{w:?}");
        let gap = c.gap(w.cavities.iter().map(|c| c.length).sum(), n as f64);
        if w.cavities.len() == 1 {
            assert!((gap - 0.02 / 0.32).abs() < 0.002, "{w:?}");
        }
        // 10 and 40 mm with a tent of ratio 2: one box is 0 at one end or the other, two boxes
        // (half the grains each, one at each peak) give 0.5 at both
        let f = search(&t, &spec(vec![0.01, 0.04], CavityCount::AtMost(3)), &[0.4]).unwrap();
        let w = &f.best[0];
        assert_eq!(w.cavities.len(), 2, "{w:?}");
        assert!((w.eta_min - 0.5).abs() < 0.05, "{w:?}");
        let mut lengths: Vec<(f64, usize)> =
            w.cavities.iter().map(|c| (c.length, c.count)).collect();
        lengths.sort_by(|a, b| a.0.total_cmp(&b.0));
        for ((l, k), a) in lengths.iter().zip([0.01, 0.04]) {
            assert_eq!(*k, n / 2);
            assert!((c.gap(*l, *k as f64) - a / 0.32).abs() < 0.003, "{w:?}");
        }
        let single = f.best_by_cavities[0].as_ref().unwrap();
        assert!(single.eta_min < 0.1, "{single:?}");
        assert!(f.better_than[0] >= 1);
        // exactly one cavity: the single box
        let f = search(&t, &spec(vec![0.01, 0.04], CavityCount::Exactly(1)), &[]).unwrap();
        assert!(f.best.iter().all(|d| d.cavities.len() == 1));
        // the total length holds
        let f = search(&t, &spec(vec![0.01, 0.04], CavityCount::AtMost(3)), &[]).unwrap();
        assert!(f
            .best
            .iter()
            .all(|d| d.cavities.iter().map(|c| c.length).sum::<f64>() <= 0.3 + 1e-9));
        assert!(f
            .best
            .iter()
            .all(|d| d.cavities.iter().map(|c| c.count).sum::<usize>() == n));
    }

    #[test]
    fn the_table_reads_back_from_its_csv() {
        let t = table_of(|x| x / 4.0, &[64, 128], &[0.01, 0.02]);
        let back = Table::from_csv(cell(), &t.to_csv()).unwrap();
        assert_eq!(back.points, t.points);
        assert!(Table::from_csv(cell(), "role,count\n")
            .unwrap_err()
            .contains("length"));
        let bad = "role,count,length,amplitude,eta\ngrid,1,x,0.01,0.5\n";
        assert!(Table::from_csv(cell(), bad).unwrap_err().contains("line 2"));
        let other = Cell {
            cross_section: [0.04, 0.05],
            ..cell()
        };
        let e = Table::from_csv(other, &t.to_csv()).unwrap_err();
        assert!(e.contains("another cross-section"), "{e}");
    }

    #[test]
    fn the_grid_brackets_what_the_search_asks() {
        let cover = Coverage {
            band: Band::new(0.01, 0.07).unwrap(),
            total_count: 507,
            parts: 12,
            max_length: 0.25,
            max_fill: 0.36,
        };
        let c = cell();
        let g = grid(&c, &cover);
        let cost: usize = g.iter().map(|p| p.count).sum();
        eprintln!("{} grid points, {cost} grain-runs", g.len());
        assert!(g.len() > 50 && g.len() < 300, "{}", g.len());
        let checks = check_points(&c, &cover);
        assert!(checks.len() >= 6, "{}", checks.len());
        // every grid length fits its grains
        assert!(g
            .iter()
            .all(|p| p.length >= c.min_length(p.count as f64, 0.36)));
    }
}
