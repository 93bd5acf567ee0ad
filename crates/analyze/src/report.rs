//! `gdamp analyze` as text: a table per period and the run's verdicts.

use std::fmt::Write as _;

use crate::analysis::{Analysis, GapSource};
use crate::quasi::{CavitiesPrediction, Prediction};

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or("-".into(), f)
}

/// The readable report.
pub fn render_text(a: &Analysis) -> String {
    let mut s = String::new();
    let r = &a.run;
    let _ = writeln!(
        s,
        "log:    {}{}",
        a.log,
        if a.complete { "" } else { " (INCOMPLETE)" }
    );
    let container = match r.mesh_cavity {
        Some([volume, length]) => format!(
            "a mesh cavity of {:.0} mm^3 ({:.2} mm free along the drive; bounding box {:.2} x {:.2} x {:.2} mm)",
            volume * 1e9,
            length * 1e3,
            r.box_size[0] * 1e3,
            r.box_size[1] * 1e3,
            r.box_size[2] * 1e3
        ),
        None => format!(
            "a {} x {} x {} mm box",
            r.box_size[0] * 1e3,
            r.box_size[1] * 1e3,
            r.box_size[2] * 1e3
        ),
    };
    let _ = writeln!(
        s,
        "run:    {}: {} grains of r = {} mm in {container}, drive along {}: A = {} mm, f = {} Hz, e = {}, mu = {}",
        r.name,
        r.particles,
        r.radius * 1e3,
        r.axis,
        r.amplitude * 1e3,
        r.frequency,
        r.restitution,
        r.friction
    );
    let _ = writeln!(
        s,
        "        M = {:.5} kg, E_max = 4 M A^2 w^2 = {:.5e} J per period, dt = {:e} s, {} steps per period",
        r.total_mass, r.e_max, r.dt, r.steps_per_period
    );
    let _ = writeln!(
        s,
        "        {} wall samples, {} frames, {} energy samples",
        r.wall_samples, r.frames, r.energy_samples
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:>6} {:>9} {:>12} {:>12} {:>8} {:>8} {:>7} {:>5} {:>10} {:>8} {:>7} {:>6} {:>11}",
        "period",
        "t_end",
        "E_diss [J]",
        "sampled [J]",
        "eta",
        "eta_smp",
        "impacts",
        "top2",
        "F_peak [N]",
        "com [mm]",
        "phase",
        "R2",
        "KE [J]"
    );
    let steady_from = a.steady_from.unwrap_or(u32::MAX);
    for p in &a.periods {
        let _ = writeln!(
            s,
            "{:>5}{} {:>9.4} {:>12.5e} {:>12.5e} {:>8.4} {:>8.4} {:>7} {:>5.2} {:>10.4e} {:>8} {:>7} {:>6} {:>11}",
            p.index,
            if p.index >= steady_from { "*" } else { " " },
            p.t_end,
            p.work,
            p.work_sampled,
            p.eta,
            p.eta_sampled,
            p.impacts,
            p.impulse_top2,
            p.peak_force,
            opt(p.com_amplitude(1), |v| format!("{:.3}", v * 1e3)),
            opt(p.com_phase(1), |v| format!("{v:.0}")),
            opt(p.com.as_ref().map(|c| c.r2), |v| format!("{v:.3}")),
            opt(p.kinetic_mean, |v| format!("{v:.4e}")),
        );
    }
    let _ = writeln!(s, "(* steady; com: fundamental amplitude of the centre of mass relative to the box, phase against the box displacement in degrees)");
    let _ = writeln!(s);
    match &a.steady {
        Some(st) => {
            let _ = writeln!(
                s,
                "steady: from period {} ({} periods; {})",
                a.steady_from.map_or("-".into(), |v| v.to_string()),
                st.count,
                st.method
            );
            let _ = writeln!(
                s,
                "eta:    {:.4} +- {:.4} (standard error), std {:.4}; from sampled power: {}",
                st.mean,
                st.stderr,
                st.std,
                opt(a.eta_sampled_mean, |v| format!("{v:.4}"))
            );
        }
        None => {
            let _ = writeln!(s, "eta:    no whole period to average");
        }
    }
    if let Some(c) = &a.com_fit {
        let h: Vec<String> = c
            .harmonics
            .iter()
            .map(|h| {
                format!(
                    "{}w: {:.3} mm at {:.0} deg",
                    h.order,
                    h.amplitude * 1e3,
                    h.phase_deg
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "com:    mean {:.3} mm, {} (R2 {:.3}, {} frames)",
            c.mean * 1e3,
            h.join(", "),
            c.r2,
            c.samples
        );
    }
    let f = &a.regime_features;
    let _ = writeln!(
        s,
        "regime: {} (confidence {:.2})",
        a.regime, a.regime_confidence
    );
    let _ = writeln!(
        s,
        "        com swing / L_g {:.3}, phase lock R2 {:.3}, impulse phase lock {:.3} (top-2 impacts {:.3}, {:.1} impacts per period), wall contact {:.3} of samples, eta cv {:.3}",
        f.com_swing, f.phase_lock, f.impulse_phase_lock, f.impulse_top2, f.impacts_per_period, f.wall_contact_fraction, f.eta_cv
    );
    if a.cavities.len() > 1 {
        let _ = writeln!(
            s,
            "cavities: (the damper's eta is theirs combined: E_diss the sum of their wall work, E_max from the total mass)"
        );
        for c in &a.cavities {
            let _ = writeln!(
                s,
                "  {}: eta {} +- {}, {} J per period; {}; L_g = {:.2} mm, A_0 = {:.2} mm, eta_model {}",
                cavity_label(c.index, c.box_size, c.particles, c.mass),
                opt(c.eta_mean, |v| format!("{v:.4}")),
                opt(c.eta_std, |v| format!("{v:.4}")),
                opt(c.work, |v| format!("{v:.4e}")),
                c.regime,
                c.gap_length * 1e3,
                c.a0 * 1e3,
                opt(c.eta_model, |v| format!("{v:.4}")),
            );
        }
    }
    let q = &a.quasi_particle;
    if a.cavities.len() > 1 {
        let _ = writeln!(s, "quasi-particle: {}", q.gap_source.name());
    } else {
        let _ = writeln!(
            s,
            "quasi-particle: layer {:.3} mm (solid fraction {:.3}), L_g = {:.3} mm ({}), A_0 = L_g/pi = {:.3} mm, A/A_0 = {:.3}",
            q.layer_thickness * 1e3,
            q.layer_solid_fraction,
            q.gap_length * 1e3,
            q.gap_source.name(),
            q.a0 * 1e3,
            q.amplitude_over_a0
        );
    }
    match (q.eta_model, &q.reason) {
        (Some(m), _) => {
            let _ = writeln!(
                s,
                "        eta_model = {m:.4} (collision phase {:.1} deg); measured - model = {}",
                q.collision_phase.unwrap_or(f64::NAN).to_degrees(),
                opt(q.eta_difference, |v| format!("{v:+.4}"))
            );
        }
        (None, Some(reason)) => {
            let _ = writeln!(s, "        eta_model: not applicable: {reason}");
        }
        (None, None) => {}
    }
    if let (Some(r), GapSource::Frames) = (q.com_range, q.gap_source) {
        let _ = writeln!(
            s,
            "        centre-of-mass range {:.3} mm (the lump's travel: a second measure of L_g)",
            r * 1e3
        );
    }
    for n in &q.notes {
        let _ = writeln!(s, "        note: {n}");
    }
    let g = &a.effective_gap;
    match (g.eta_model, &g.prediction, &g.reason) {
        (Some(m), Some(p), _) => {
            let gaps: Vec<String> = p
                .cavities
                .iter()
                .map(|c| format!("{:.2}", c.effective_gap * 1e3))
                .collect();
            let _ = writeln!(
                s,
                "effective-gap model (docs/model.md): L_eff = {} mm, eta = {m:.4} +- {:.3}; simulated - model = {}",
                gaps.join(", "),
                g.uncertainty.unwrap_or(f64::NAN),
                opt(g.eta_difference, |v| format!("{v:+.4}"))
            );
        }
        (_, _, Some(reason)) => {
            let _ = writeln!(s, "effective-gap model: none: {reason}");
        }
        _ => {}
    }
    let e = &a.engine_check;
    let e_max = opt(e.e_max_relative_difference, |v| {
        format!(", E_max relative difference {v:.1e}")
    });
    if e.periods_compared == 0 && a.periods.iter().any(|p| p.eta_engine.is_some()) {
        let _ = writeln!(
            s,
            "engine: each period's work is the engine's /period record (no period boundary falls on a /wall sample to check it by){e_max}"
        );
    } else {
        let _ = writeln!(
            s,
            "engine: {} periods compared with /period (work from /wall at sampled boundaries), largest |eta - engine| = {:.3e}{e_max}",
            e.periods_compared, e.max_eta_difference,
        );
    }
    if let Some(d) = &a.decay {
        s.push_str(&render_decay(d));
    }
    if let Some(r) = &a.species {
        s.push_str(&crate::species::render(r));
    }
    if let Some(c) = &a.cost {
        s.push_str(&render_cost(c));
    }
    for w in &a.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

/// The run's estimated cost against what it took, per period.
fn render_cost(c: &crate::load::CostReport) -> String {
    let e = &c.estimate;
    let per = |x: f64| x / e.periods.max(1) as f64;
    let ratio = |r: Option<f64>| opt(r, |v| format!(" (actual {v:.2}x the estimate)"));
    match &c.actual {
        Some(a) => {
            let per_run = |x: f64| x / a.periods.max(1) as f64;
            format!(
                "cost per period: wall {:.3} s estimated, {:.3} s taken{}; log {:.2} MB estimated, {:.2} MB written{}; \
                 steps {:.0} estimated, {:.0} taken ({} periods run of {} estimated)\n",
                per(e.wall_seconds),
                per_run(a.wall_seconds),
                ratio(c.wall_time_ratio),
                per(e.log_bytes) / 1e6,
                per_run(c.log_bytes as f64) / 1e6,
                ratio(c.log_bytes_ratio),
                per(e.steps),
                per_run(a.steps as f64),
                a.periods,
                e.periods
            )
        }
        None => format!(
            "cost: estimated {:.3} s and {:.2} MB per period; the run did not finish its log, so what it took is not recorded\n",
            per(e.wall_seconds),
            per(e.log_bytes) / 1e6
        ),
    }
}

/// The decay of a container on a spring, cycle by cycle, and a forced run's response.
pub fn render_decay(d: &crate::decay::Decay) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "container on a spring: mass {:.1} x the grains', natural frequency {} Hz, {} turning points, {} whole cycles{}",
        d.mass_ratio,
        d.natural_frequency,
        d.turning_points.len(),
        d.cycles.len(),
        opt(d.log_decrement, |v| format!(", logarithmic decrement {v:.4} per cycle"))
    );
    if !d.cycles.is_empty() {
        let compared = d.comparison.as_ref();
        let _ = writeln!(
            s,
            "  cycle   t_start s   A mm  A_start mm  A_end mm   f Hz   lost mJ      eta   log dec  regime{}",
            if compared.is_some() { "               eta sweep  decay-sweep" } else { "" }
        );
        for (k, c) in d.cycles.iter().enumerate() {
            let _ = write!(
                s,
                "  {:5} {:11.4} {:6.2} {:11.2} {:9.2} {:6.3} {:9.3} {:8.4} {:9.4}  {:<20}",
                c.index,
                c.t_start,
                c.amplitude * 1e3,
                c.amplitude_start * 1e3,
                c.amplitude_end * 1e3,
                c.frequency,
                c.energy_lost * 1e3,
                c.eta,
                c.log_decrement,
                c.regime
            );
            if let Some(cmp) = compared {
                let _ = write!(
                    s,
                    " {:>9} {:>12}",
                    opt(cmp.eta_prescribed[k], |v| format!("{v:.4}")),
                    opt(cmp.difference[k], |v| format!("{v:+.4}"))
                );
            }
            s.push('\n');
        }
    }
    if let Some(cmp) = &d.comparison {
        let _ = writeln!(
            s,
            "  against {} ({} prescribed runs, {:.1}-{:.1} mm)",
            cmp.source,
            cmp.points.len(),
            cmp.points.first().map_or(f64::NAN, |p| p.amplitude * 1e3),
            cmp.points.last().map_or(f64::NAN, |p| p.amplitude * 1e3)
        );
    }
    if let Some(f) = &d.forced {
        let _ = writeln!(
            s,
            "  forced: {} N at {} Hz (ratio {:.3}): steady amplitude {:.3} mm, lag {:.1} deg behind the force, over the last {} forcing periods (amplitude change between their halves {:+.2}%{})",
            f.force,
            f.forcing_frequency,
            f.frequency_ratio,
            f.amplitude * 1e3,
            f.phase_lag_deg,
            f.periods_fitted,
            f.amplitude_change * 100.0,
            if f.steady { "" } else { ": not yet steady" }
        );
    }
    for n in &d.notes {
        let _ = writeln!(s, "  note: {n}");
    }
    s
}

/// "cavity K: L x W x H mm, N grains (M kg)".
fn cavity_label(index: usize, size: [f64; 3], particles: usize, mass: f64) -> String {
    format!(
        "cavity {index}: {:.0} x {:.0} x {:.0} mm, {particles} grains ({mass:.4} kg)",
        size[0] * 1e3,
        size[1] * 1e3,
        size[2] * 1e3
    )
}

/// `gdamp predict` of a multicomponent damper as text: each cavity, then the damper.
pub fn render_cavities_prediction(name: &str, p: &CavitiesPrediction) -> String {
    let mut s = String::new();
    for c in &p.cavities {
        let _ = writeln!(
            s,
            "{}",
            cavity_label(c.index, c.box_size, c.particles, c.mass)
        );
        for line in render_prediction(name, &c.prediction).lines() {
            let _ = writeln!(s, "  {line}");
        }
    }
    match (p.eta_model, &p.reason) {
        (Some(e), _) => {
            let _ = writeln!(
                s,
                "damper: eta {e:.4} (the cavities' etas weighted by mass)"
            );
        }
        (None, Some(r)) => {
            let _ = writeln!(s, "damper: eta not applicable: {r}");
        }
        (None, None) => {}
    }
    s
}

/// `gdamp predict` as text.
/// The effective-gap model's answer (docs/model.md), per cavity and for the damper.
pub fn render_effective_gap(d: &crate::model::DamperPrediction) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "effective-gap model (docs/model.md): eta = {:.3} +- {:.3}",
        d.eta, d.uncertainty
    );
    if let Some(caveat) = &d.caveat {
        let _ = writeln!(s, "  {caveat}");
    }
    for (k, p) in d.cavities.iter().enumerate() {
        let which = if d.cavities.len() > 1 {
            format!("cavity {k}: ")
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "  {which}lump {:.0} mm^3 (packed {:.0}, a cloud {:.1} mm deep {:.0}), its centre travels \
             L_eff = {:.2} mm; A_0 = {:.2} mm, peak at A = {:.2} mm; at A = {:.2} mm: eta {:.3} +- {:.3} \
             ({} side)",
            p.lump_volume * 1e9,
            p.packed_volume * 1e9,
            p.cloud_depth * 1e3,
            p.cloud_volume * 1e9,
            p.effective_gap * 1e3,
            p.a0 * 1e3,
            p.peak_amplitude * 1e3,
            p.amplitude * 1e3,
            p.eta,
            p.uncertainty,
            p.side
        );
        // a cavity whose lines do not carry its lump unchanged: where the number lies
        if let Some(columns) = p
            .eta_columns
            .filter(|c| (c - p.eta_conforming).abs() > 5e-4)
        {
            let _ = writeln!(
                s,
                "    between its limits: {:.3} with the lump conforming to each end, {columns:.3} \
                 with its grains keeping their lines along the drive",
                p.eta_conforming
            );
        }
    }
    s
}

pub fn render_prediction(name: &str, p: &Prediction) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scene:  {name}: A = {} mm, box length {} mm along the drive",
        p.amplitude * 1e3,
        p.box_length * 1e3
    );
    if let Some(how) = &p.length_source {
        let _ = writeln!(s, "length: a mesh cavity's: {how}");
    }
    let _ = writeln!(
        s,
        "layer:  {:.3} mm, from the {}",
        p.layer_thickness * 1e3,
        p.layer_source
    );
    let _ = writeln!(
        s,
        "gap:    L_g = {:.3} mm, A_0 = L_g/pi = {:.3} mm, A/A_0 = {:.3}: {}",
        p.gap_length * 1e3,
        p.a0 * 1e3,
        p.amplitude_over_a0,
        p.regime
    );
    match (p.eta_model, &p.reason) {
        (Some(e), _) => {
            let _ = writeln!(
                s,
                "eta:    {e:.4} (collision phase {:.1} deg); {} at random loose packing, {} at random close packing",
                p.collision_phase.unwrap_or(f64::NAN).to_degrees(),
                opt(p.eta_model_loose, |v| format!("{v:.4}")),
                opt(p.eta_model_close, |v| format!("{v:.4}")),
            );
        }
        (None, Some(r)) => {
            let _ = writeln!(s, "eta:    not applicable: {r}");
        }
        (None, None) => {}
    }
    s
}
