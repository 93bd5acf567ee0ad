//! What a sweep runs, apart from the engine: parsing `--vary`, expanding the combinations,
//! naming each run, how long each run goes ([`Plan`]), and study files.

use serde::{Deserialize, Serialize};

/// One `--vary KEY=...`: a scene key and the values (as `--set` text) it takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    pub key: String,
    pub values: Vec<String>,
    /// Given as a log-spaced range: chart its axis logarithmically.
    pub log: bool,
}

/// Shortest decimal text that reads back as `x` rounded to 9 significant digits (so a range
/// gives 0.3, not 0.30000000000000004).
pub fn number_text(x: f64) -> String {
    let rounded: f64 = format!("{x:.8e}").parse().unwrap_or(x);
    format!("{rounded}")
}

/// One `--vary`: a single key, or several keys joined by `&` that take their values together
/// (the i-th run of the group has the i-th value of every key), e.g.
/// `particles.count=250,507,1000 & particles.radius=0.0025315,0.002,0.0015948`.
#[derive(Clone, Debug, PartialEq)]
pub struct VaryGroup {
    /// At least one; all with the same number of values.
    pub members: Vec<Vary>,
}

impl VaryGroup {
    /// How many values each key takes (the runs this group contributes to the product).
    pub fn count(&self) -> usize {
        self.members[0].values.len()
    }

    /// The first key: the chart's x axis when this group comes first.
    pub fn first(&self) -> &Vary {
        &self.members[0]
    }

    /// `particles.count & particles.radius`.
    pub fn keys(&self) -> String {
        self.members
            .iter()
            .map(|v| v.key.as_str())
            .collect::<Vec<_>>()
            .join(" & ")
    }
}

/// Parses one `--vary`: `KEY=VALUES`, or several `KEY=VALUES` joined by `&` to vary those keys
/// together (each with the same number of values). Errors name the keys and their counts.
pub fn parse_group(spec: &str) -> Result<VaryGroup, String> {
    if split_top_level(spec, '&').len() == 1 {
        return Ok(VaryGroup {
            members: vec![parse_vary(spec)?],
        });
    }
    let bad = |why: String| format!("bad --vary '{spec}': {why}");
    let mut members: Vec<Vary> = Vec::new();
    for part in split_top_level(spec, '&') {
        let part = part.trim();
        if part.is_empty() {
            return Err(bad(
                "nothing on one side of '&' (keys varied together: KEY=VALUES & KEY=VALUES)".into(),
            ));
        }
        let v = parse_key_values(part).map_err(|why| bad(format!("in '{part}': {why}")))?;
        if members.iter().any(|m| m.key == v.key) {
            return Err(bad(format!("{} is given twice", v.key)));
        }
        members.push(v);
    }
    let n = members[0].values.len();
    if members.iter().any(|m| m.values.len() != n) {
        let counts: Vec<String> = members
            .iter()
            .map(|m| {
                let k = m.values.len();
                format!("{} has {k} value{}", m.key, if k == 1 { "" } else { "s" })
            })
            .collect();
        return Err(bad(format!(
            "keys varied together ('&') need the same number of values: {}",
            counts.join(", ")
        )));
    }
    Ok(VaryGroup { members })
}

/// Parses `KEY=V1,V2,...`, `KEY=START..STOP:N` (N values, linear) or `KEY=START..STOP:Nlog`
/// (N values, log-spaced). Errors say what is wrong with the text.
pub fn parse_vary(spec: &str) -> Result<Vary, String> {
    parse_key_values(spec).map_err(|why| format!("bad --vary '{spec}': {why}"))
}

/// [`parse_vary`] without the `bad --vary '...'` around the reason.
fn parse_key_values(spec: &str) -> Result<Vary, String> {
    let bad = |why: String| why;
    let (key, rhs) = spec.split_once('=').ok_or_else(|| {
        bad("expected KEY=LIST or KEY=START..STOP:N (e.g. drive.amplitude=0.004..0.05:15)".into())
    })?;
    let key = key.trim();
    if key.is_empty() {
        return Err(bad("the key before '=' is empty".into()));
    }
    if key.contains('[') {
        gdamp_sim::scene::check_key(key).map_err(|e| bad(e.to_string()))?;
    } else if !gdamp_sim::scene::known_keys().iter().any(|k| k == key) {
        let section = key.split('.').next().unwrap_or("");
        let near: Vec<String> = gdamp_sim::scene::known_keys()
            .into_iter()
            .filter(|k| k.split('.').next() == Some(section))
            .collect();
        return Err(bad(format!(
            "unknown scene key '{key}'{}",
            if near.is_empty() {
                String::new()
            } else {
                format!("; keys of [{section}]: {}", near.join(", "))
            }
        )));
    }
    let rhs = rhs.trim();
    if let Some((range, count)) = rhs.split_once(':') {
        let (start, stop) = range
            .split_once("..")
            .ok_or_else(|| bad(format!("'{range}' is not START..STOP")))?;
        let num = |s: &str, what: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("{what} '{}' is not a number", s.trim())))
        };
        let (a, b) = (num(start, "START")?, num(stop, "STOP")?);
        let count = count.trim();
        let (n, log) = match count.strip_suffix("log") {
            Some(n) => (n, true),
            None => (count, false),
        };
        let n: usize = n.trim().parse().map_err(|_| {
            bad(format!(
                "N '{count}' is not a whole number of values (optionally followed by 'log')"
            ))
        })?;
        if n == 0 {
            return Err(bad("N must be at least 1".into()));
        }
        if n == 1 && a != b {
            return Err(bad(format!(
                "one value cannot span {a}..{b}; give N >= 2 or a single value"
            )));
        }
        if log && (a <= 0.0 || b <= 0.0) {
            return Err(bad(format!(
                "a log-spaced range needs positive ends, not {a}..{b}"
            )));
        }
        let values = (0..n)
            .map(|i| {
                let f = if n == 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                };
                let x = if log {
                    (a.ln() + f * (b.ln() - a.ln())).exp()
                } else {
                    a + f * (b - a)
                };
                number_text(x)
            })
            .collect();
        return Ok(Vary {
            key: key.into(),
            values,
            log,
        });
    }
    let values: Vec<String> = split_top_level(rhs, ',')
        .into_iter()
        .map(|v| v.trim().to_string())
        .collect();
    if values.iter().any(|v| v.is_empty()) {
        return Err(bad("an empty value in the list (V1,V2,...)".into()));
    }
    Ok(Vary {
        key: key.into(),
        values,
        log: false,
    })
}

/// `text` cut at each `sep` outside brackets, braces and quotes, so a value may be a TOML
/// array or table: `container.size=[0.06,0.05,0.05],[0.12,0.05,0.05]` is two values.
fn split_top_level(text: &str, sep: char) -> Vec<&str> {
    let (mut parts, mut depth, mut quote, mut start) = (Vec::new(), 0i32, None, 0);
    for (i, c) in text.char_indices() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, _) if c == sep && depth == 0 => {
                parts.push(&text[start..i]);
                start = i + c.len_utf8();
            }
            _ => {}
        }
    }
    parts.push(&text[start..]);
    parts
}

/// Checks a set of `--vary`: at least one, no key twice (in one group or across groups).
pub fn check_varies(groups: &[VaryGroup]) -> Result<(), String> {
    if groups.is_empty() {
        return Err("a sweep needs at least one --vary KEY=VALUES".into());
    }
    let keys = all_keys(groups);
    for (i, v) in keys.iter().enumerate() {
        if keys[..i].iter().any(|w| w.key == v.key) {
            return Err(format!("--vary {} is given twice", v.key));
        }
    }
    Ok(())
}

/// Every varied key, in the order of the `--vary` options and within a group of its `&`: the
/// order of a [`Combo`]'s pairs and of the results table's columns.
pub fn all_keys(groups: &[VaryGroup]) -> Vec<&Vary> {
    groups.iter().flat_map(|g| &g.members).collect()
}

/// One combination: (key, value) per varied key, in the order of [`all_keys`].
pub type Combo = Vec<(String, String)>;

/// Every combination of the groups (the keys of a group move together); the first group
/// varies slowest.
pub fn expand(groups: &[VaryGroup]) -> Vec<Combo> {
    let mut out: Vec<Combo> = vec![Vec::new()];
    for g in groups {
        out = out
            .into_iter()
            .flat_map(|c| {
                (0..g.count()).map(move |i| {
                    let mut c = c.clone();
                    c.extend(
                        g.members
                            .iter()
                            .map(|v| (v.key.clone(), v.values[i].clone())),
                    );
                    c
                })
            })
            .collect();
    }
    out
}

/// The `--set` overrides of a combination.
pub fn overrides(combo: &Combo) -> Vec<String> {
    combo.iter().map(|(k, v)| format!("{k}={v}")).collect()
}

/// A combination as a chart's legend names it, in the reader's units: `amplitude A = 18.5 mm, ...`.
pub fn legend(combo: &Combo) -> String {
    combo
        .iter()
        .map(|(k, v)| gdamp_analyze::study::key_value_text(k, v))
        .filter(|text| !text.is_empty())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A file name for a combination, readable and unique: `drive.amplitude=0.01_material.friction=0.1`.
pub fn run_name(combo: &Combo) -> String {
    combo
        .iter()
        .map(|(k, v)| {
            let v: String = v
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+') {
                        c
                    } else {
                        '~'
                    }
                })
                .collect();
            format!("{k}={v}")
        })
        .collect::<Vec<_>>()
        .join("_")
}

/// How long each run goes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Plan {
    Periods(u32),
    /// Stop once the steady eta's standard error is <= tol, between min and max periods.
    UntilSteady {
        tol: f64,
        min: u32,
        max: u32,
    },
}

impl Plan {
    /// The plan the command line asks for: `periods` (default: the scene's), or with
    /// `until_steady` a tolerance between `min` and `max` periods (default: the scene's).
    pub fn from_flags(
        periods: Option<u32>,
        until_steady: Option<f64>,
        min: u32,
        max: Option<u32>,
        scene_periods: u32,
    ) -> Result<Plan, String> {
        let plan = match until_steady {
            Some(tol) => {
                if !(tol.is_finite() && tol > 0.0) {
                    return Err(format!(
                        "--until-steady {tol}: give a positive standard error"
                    ));
                }
                let max = max.unwrap_or(scene_periods);
                if max < min {
                    return Err(format!("--max-periods {max} is below --min-periods {min}"));
                }
                Plan::UntilSteady { tol, min, max }
            }
            None => Plan::Periods(periods.unwrap_or(scene_periods)),
        };
        if plan.max_periods() == 0 {
            return Err("a sweep run needs at least one period".into());
        }
        Ok(plan)
    }

    pub fn max_periods(&self) -> u32 {
        match self {
            Plan::Periods(n) => *n,
            Plan::UntilSteady { max, .. } => *max,
        }
    }

    /// The fewest periods a run of this plan takes (all of them, without `until_steady`).
    pub fn min_periods(&self) -> u32 {
        match self {
            Plan::Periods(n) => *n,
            Plan::UntilSteady { min, max, .. } => (*min).min(*max),
        }
    }

    /// Whether a run with these per-period efficiencies may stop now.
    pub fn done(&self, efficiencies: &[f64]) -> bool {
        let n = efficiencies.len() as u32;
        match self {
            Plan::Periods(p) => n >= *p,
            Plan::UntilSteady { tol, min, max } => {
                n >= *max || (n >= (*min).max(2) && steady_stderr(efficiencies) <= *tol)
            }
        }
    }
}

/// Fewest steady periods whose spread is trusted to stop a run.
pub const MIN_STEADY: usize = 3;

/// Standard error of the steady mean (MSER truncation, as `gdamp analyze`); infinite while
/// fewer than [`MIN_STEADY`] periods are steady (two values say little about their spread).
pub fn steady_stderr(efficiencies: &[f64]) -> f64 {
    match gdamp_analyze::steady::detect(efficiencies) {
        Some(s) if s.count >= MIN_STEADY && s.stderr.is_finite() => s.stderr,
        _ => f64::INFINITY,
    }
}

/// A sweep file (`fixtures/studies/*.toml`): a base scene, overrides and the `--vary` lists.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// What the study asks (shown when it runs).
    #[serde(default)]
    pub question: String,
    /// Scene file, relative to the study file (absent: the seed scene).
    pub scene: Option<String>,
    /// `--set` overrides of the base scene.
    #[serde(default)]
    pub set: Vec<String>,
    /// `--vary` specifications (`KEY=VALUES`, or `KEY=VALUES & KEY=VALUES` for keys varied
    /// together), first the chart's x axis.
    pub vary: Vec<String>,
    pub periods: Option<u32>,
    pub until_steady: Option<f64>,
    pub min_periods: Option<u32>,
    pub max_periods: Option<u32>,
}

impl Study {
    pub fn from_toml(text: &str) -> Result<Study, String> {
        let s: Study = toml::from_str(text).map_err(|e| e.message().to_string())?;
        if s.vary.is_empty() {
            return Err("the study has no vary = [\"KEY=VALUES\", ...]".into());
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_studies_parse() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/studies");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                let s = Study::from_toml(&std::fs::read_to_string(&path).unwrap())
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                let groups: Vec<VaryGroup> = s
                    .vary
                    .iter()
                    .map(|v| parse_group(v).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
                    .collect();
                check_varies(&groups).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                n += 1;
            }
        }
        assert!(n >= 6);
        assert!(Study::from_toml("vary = []").is_err());
        assert!(Study::from_toml("vary = ['a=1']\nbogus = 1").is_err());
    }

    #[test]
    fn lists_and_ranges_parse() {
        let v = parse_vary("species[1].radius=0.001,0.002").unwrap();
        assert_eq!((v.key.as_str(), v.values.len()), ("species[1].radius", 2));
        let v = parse_vary("material.friction=0.1, 0.3,0.5").unwrap();
        assert_eq!(v.key, "material.friction");
        assert_eq!(v.values, ["0.1", "0.3", "0.5"]);
        let v = parse_vary("drive.amplitude=0.004..0.05:3").unwrap();
        assert_eq!(v.values, ["0.004", "0.027", "0.05"]);
        assert!(!v.log);
        let v = parse_vary("material.youngs_modulus=1e7..1e9:3log").unwrap();
        assert_eq!(v.values, ["10000000", "100000000", "1000000000"]);
        assert!(v.log);
        let v = parse_vary("contact.model=viscoelastic,hertz").unwrap();
        assert_eq!(v.values, ["viscoelastic", "hertz"]);
    }

    #[test]
    fn bad_specs_say_what_is_wrong() {
        for (spec, says) in [
            ("drive.amplitude", "expected KEY=LIST"),
            ("drive.amplitdue=1,2", "unknown scene key 'drive.amplitdue'"),
            ("drive.amplitude=1..x:3", "STOP 'x' is not a number"),
            ("drive.amplitude=1..2:three", "N 'three'"),
            ("drive.amplitude=0..2:3log", "positive ends"),
            ("drive.amplitude=1,,2", "empty value"),
            ("drive.amplitude=1..2:0", "at least 1"),
            ("specie[1].radius=1,2", "specie"),
            ("species[one].radius=1,2", "LIST[K].FIELD"),
            ("species[1]=1,2", "LIST[K].FIELD"),
        ] {
            let e = parse_vary(spec).unwrap_err();
            assert!(e.contains(says), "{spec}: {e}");
        }
        let a = parse_group("drive.amplitude=1,2").unwrap();
        assert!(check_varies(&[a.clone(), a]).unwrap_err().contains("twice"));
        assert!(check_varies(&[]).is_err());
        let g = parse_group("material.friction=0,1 & drive.amplitude=3,4").unwrap();
        let a = parse_group("drive.amplitude=1,2").unwrap();
        let e = check_varies(&[g, a]).unwrap_err();
        assert!(e.contains("drive.amplitude is given twice"), "{e}");
    }

    #[test]
    fn combinations_expand_first_key_slowest() {
        let a = parse_group("drive.amplitude=1,2").unwrap();
        let b = parse_group("material.friction=0.1,0.2,0.3").unwrap();
        let c = expand(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(
            overrides(&c[1]),
            ["drive.amplitude=1", "material.friction=0.2"]
        );
        assert_eq!(run_name(&c[5]), "drive.amplitude=2_material.friction=0.3");
        let names: std::collections::BTreeSet<_> = c.iter().map(run_name).collect();
        assert_eq!(names.len(), 6);
    }

    #[test]
    fn a_value_may_be_a_toml_array_or_table() {
        let v = parse_vary("container.size=[0.06,0.05,0.05], [0.12,0.05,0.05]").unwrap();
        assert_eq!(v.values, ["[0.06,0.05,0.05]", "[0.12,0.05,0.05]"]);
        let g = parse_group(
            "container.cavities=[{size=[0.06,0.05,0.05]},{size=[0.12,0.05,0.05]}],[{size=[0.06,0.05,0.05]}] & particles.count=600,200",
        )
        .unwrap();
        assert_eq!(g.count(), 2);
        assert_eq!(g.members[0].values[1], "[{size=[0.06,0.05,0.05]}]");
        assert_eq!(g.members[1].values, ["600", "200"]);
        let v = parse_vary("name=\"a,b\",c").unwrap();
        assert_eq!(v.values, ["\"a,b\"", "c"]);
    }

    #[test]
    fn keys_joined_by_ampersand_vary_together() {
        let g = parse_group("particles.count=250,507,1000 &particles.radius=3..1:3").unwrap();
        assert_eq!(g.count(), 3);
        assert_eq!(g.keys(), "particles.count & particles.radius");
        assert_eq!(g.members[0].values, ["250", "507", "1000"]);
        let h = parse_group("drive.amplitude=0.01,0.02").unwrap();
        let c = expand(&[g.clone(), h.clone()]);
        assert_eq!(c.len(), 6);
        assert_eq!(
            overrides(&c[3]),
            [
                "particles.count=507",
                "particles.radius=2",
                "drive.amplitude=0.02"
            ]
        );
        assert_eq!(
            run_name(&c[4]),
            "particles.count=1000_particles.radius=1_drive.amplitude=0.01"
        );
        let c = expand(&[h, g]);
        assert_eq!(
            run_name(&c[1]),
            "drive.amplitude=0.01_particles.count=507_particles.radius=2"
        );
        for (spec, says) in [
            (
                "particles.count=1,2,3 & particles.radius=1,2",
                "particles.count has 3 values, particles.radius has 2 values",
            ),
            (
                "particles.count=1,2 & particles.radius=1 & drive.amplitude=1,2",
                "particles.radius has 1 value,",
            ),
            ("particles.count=1,2 & ", "nothing on one side of '&'"),
            (
                "particles.count=1,2 & particles.count=3,4",
                "particles.count is given twice",
            ),
            (
                "particles.count=1,2 & particles.radus=1,2",
                "in 'particles.radus=1,2': unknown scene key 'particles.radus'",
            ),
        ] {
            let e = parse_group(spec).unwrap_err();
            assert!(e.contains(says), "{spec}: {e}");
            assert!(e.starts_with(&format!("bad --vary '{spec}'")), "{e}");
        }
    }

    #[test]
    fn plans_stop_when_they_should() {
        let p = Plan::UntilSteady {
            tol: 0.01,
            min: 3,
            max: 10,
        };
        assert!(!p.done(&[0.5, 0.5]));
        assert!(p.done(&[0.5, 0.5, 0.5]));
        // a transient then two equal values: too few steady periods to trust
        assert!(!p.done(&[0.9, 0.5, 0.3, 0.3]));
        assert!(!p.done(&[0.1, 0.9, 0.1, 0.9]));
        assert!(p.done(&[0.1, 0.9, 0.1, 0.9, 0.1, 0.9, 0.1, 0.9, 0.1, 0.9]));
        assert!(Plan::Periods(2).done(&[0.1, 0.2]));
        assert!(!Plan::Periods(2).done(&[0.1]));
    }
}
