//! The code's layout as issue 22 asks for it: within each crate, no file imports a file that
//! imports it (directly or round a longer loop), so each module is a room that can be read
//! before the ones that use it; and the README's layout section names only files that exist.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

#[test]
fn no_file_imports_a_file_that_imports_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut sources = vec![root.join("src")];
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.sort();
    sources.extend(crates);
    assert!(sources.len() >= 6, "only {} crates found", sources.len());
    let mut loops = Vec::new();
    for src in &sources {
        let uses = module_uses(src);
        assert!(!uses.is_empty(), "no modules read in {}", src.display());
        for found in import_loops(&uses) {
            let shown: Vec<String> = found
                .iter()
                .map(|m| {
                    format!(
                        "{} (uses {:?})",
                        m,
                        uses[m].intersection(&found).collect::<Vec<_>>()
                    )
                })
                .collect();
            loops.push(format!("{}: {}", src.display(), shown.join(", ")));
        }
    }
    assert!(
        loops.is_empty(),
        "files that import each other (move what both need into a room of its own):\n{}",
        loops.join("\n")
    );
}

#[test]
fn every_file_the_readme_layout_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let start = readme
        .find("\n## Layout")
        .expect("README has a Layout section");
    let section = &readme[start + 1..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let mut files = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy();
            if name.starts_with('.') || name == "target" {
                continue;
            }
            if path.is_dir() {
                stack.push(path.clone());
            }
            files.push(
                path.strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/"),
            );
        }
    }
    let mut named = 0;
    let mut missing = Vec::new();
    for quoted in section.split('`').skip(1).step_by(2) {
        let is_file = [".rs", ".sh", ".toml", ".md", ".py", ".proto", ".csv"]
            .iter()
            .any(|ext| quoted.ends_with(ext));
        if !is_file || quoted.contains(' ') {
            continue;
        }
        named += 1;
        // a path from the root, or a file named by its name within its crate's part
        let exists = files
            .iter()
            .any(|f| f == quoted || f.ends_with(&format!("/{quoted}")));
        if !exists {
            missing.push(quoted.to_string());
        }
    }
    assert!(
        named >= 30,
        "only {named} files named in the layout section"
    );
    assert!(
        missing.is_empty(),
        "the README's layout section names files that are not in the tree: {missing:?}"
    );
}

/// Every module of the crate at `src` (`a::b` for src/a/b.rs or src/a/b/mod.rs, "" for the
/// root) with the crate's other modules its code names through `crate::` (comments left out).
fn module_uses(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    let module = |path: &Path| -> String {
        let rel = path.strip_prefix(src).unwrap().with_extension("");
        let mut parts: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if matches!(
            parts.last().map(String::as_str),
            Some("mod" | "lib" | "main")
        ) {
            parts.pop();
        }
        parts.join("::")
    };
    let texts: BTreeMap<String, String> = files
        .iter()
        .map(|f| {
            (
                module(f),
                without_comments(&std::fs::read_to_string(f).unwrap()),
            )
        })
        .collect();
    let names: BTreeSet<&str> = texts.keys().map(String::as_str).collect();
    // what the crate's root re-exports (`pub use sweep::{RunResult, Point};`): crate::RunResult
    // is sweep's
    let mut reexported: BTreeMap<String, String> = BTreeMap::new();
    for line in texts.get("").map_or("", String::as_str).lines() {
        let Some(rest) = line.trim().strip_prefix("pub use ") else {
            continue;
        };
        let rest = rest.trim_end_matches(';');
        let Some((module, items)) = rest.split_once("::") else {
            continue;
        };
        if !names.contains(module) {
            continue;
        }
        for item in items.trim_matches(|c| c == '{' || c == '}').split(',') {
            let item = item.trim();
            let name = item.rsplit(" as ").next().unwrap_or(item);
            let name = name.rsplit("::").next().unwrap_or(name).trim();
            if !name.is_empty() {
                reexported.insert(name.to_string(), module.to_string());
            }
        }
    }
    // the longest module a path names: crate::engine::books::Tally is engine::books
    let resolve = |path: &str| -> Option<String> {
        let segments: Vec<&str> = path.split("::").collect();
        if let Some(module) = reexported.get(segments[0]) {
            return Some(module.clone());
        }
        (1..=segments.len())
            .rev()
            .map(|k| segments[..k].join("::"))
            .find(|m| names.contains(m.as_str()))
    };
    let mut uses = BTreeMap::new();
    for (m, text) in &texts {
        let mut named = BTreeSet::new();
        for (at, _) in text.match_indices("crate::") {
            let rest = &text[at + "crate::".len()..];
            if let Some(group) = rest.strip_prefix('{') {
                // crate::{a, b::c, d::{e, f}}: each part's first path
                let inner = &group[..group.find('}').unwrap_or(group.len())];
                for part in inner.split(',') {
                    let path: String = part
                        .trim()
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                        .collect();
                    named.extend(resolve(path.trim_end_matches(':')));
                }
            } else {
                let path: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                    .collect();
                named.extend(resolve(path.trim_end_matches(':')));
            }
        }
        named.remove(m);
        named.remove("");
        uses.insert(m.clone(), named);
    }
    uses
}

/// `text` without its `//` comments (doc comments name modules without importing them).
fn without_comments(text: &str) -> String {
    text.lines()
        .map(|line| match line.find("//") {
            Some(at) if !line[..at].contains('"') => &line[..at],
            _ => line,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The sets of modules that reach each other through their uses (Tarjan's strongly connected
/// components of more than one module).
fn import_loops(uses: &BTreeMap<String, BTreeSet<String>>) -> Vec<BTreeSet<String>> {
    struct Search<'a> {
        uses: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        loops: Vec<BTreeSet<String>>,
    }
    impl<'a> Search<'a> {
        fn visit(&mut self, v: &'a str) {
            let at = self.index.len();
            self.index.insert(v, at);
            self.low.insert(v, at);
            self.stack.push(v);
            for w in &self.uses[v] {
                let w = w.as_str();
                if !self.uses.contains_key(w) {
                    continue;
                }
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let low = self.low[v].min(self.low[w]);
                    self.low.insert(v, low);
                } else if self.stack.contains(&w) {
                    let low = self.low[v].min(self.index[w]);
                    self.low.insert(v, low);
                }
            }
            if self.low[v] == self.index[v] {
                let mut component = BTreeSet::new();
                while let Some(w) = self.stack.pop() {
                    component.insert(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    self.loops.push(component);
                }
            }
        }
    }
    let mut search = Search {
        uses,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        loops: Vec::new(),
    };
    for m in uses.keys() {
        if !search.index.contains_key(m.as_str()) {
            search.visit(m);
        }
    }
    search.loops
}
