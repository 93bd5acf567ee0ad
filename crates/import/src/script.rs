//! The text of a LIGGGHTS input script as LIGGGHTS reads it: `&` continues a line, `#` starts a
//! comment outside quotes, `$x`, `${name}` and `$(formula)` are substituted when the line is
//! executed, words are split at blanks except inside quotes. Lines a printed page broke in two
//! (a command's tail, or a comment's, on a line of its own) are joined, and the join reported.

/// One command as written: its text without the comment, and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// First physical line (1-based).
    pub number: usize,
    pub text: String,
    /// Physical lines that were the tail of this one, broken in print, and how they were read.
    pub joined: Vec<Joined>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Joined {
    pub number: usize,
    pub text: String,
    /// True: the tail of a comment (ignored); false: the tail of the command (appended).
    pub comment: bool,
}

/// Every input command of LIGGGHTS 3.8 (LAMMPS's and its own): a line starting with another word
/// is no command.
pub const COMMANDS: &[&str] = &[
    "angle_coeff",
    "angle_style",
    "atom_modify",
    "atom_style",
    "balance",
    "bond_coeff",
    "bond_style",
    "boundary",
    "change_box",
    "clear",
    "comm_modify",
    "communicate",
    "compute",
    "compute_modify",
    "create_atoms",
    "create_box",
    "delete_atoms",
    "delete_bonds",
    "dielectric",
    "dihedral_coeff",
    "dihedral_style",
    "dimension",
    "displace_atoms",
    "dump",
    "dump_modify",
    "echo",
    "fix",
    "fix_modify",
    "group",
    "hard_particles",
    "if",
    "improper_coeff",
    "improper_style",
    "include",
    "jump",
    "kspace_modify",
    "kspace_style",
    "label",
    "lattice",
    "log",
    "mass",
    "min_modify",
    "min_style",
    "minimize",
    "modify_timing",
    "neigh_modify",
    "neighbor",
    "newton",
    "next",
    "package",
    "pair_coeff",
    "pair_modify",
    "pair_style",
    "pair_write",
    "partition",
    "print",
    "processors",
    "quit",
    "read_data",
    "read_dump",
    "read_restart",
    "region",
    "replicate",
    "reset_timestep",
    "restart",
    "run",
    "run_style",
    "set",
    "shell",
    "soft_particles",
    "special_bonds",
    "suffix",
    "thermo",
    "thermo_modify",
    "thermo_style",
    "timestep",
    "uncompute",
    "undump",
    "unfix",
    "units",
    "variable",
    "velocity",
    "write_data",
    "write_dump",
    "write_restart",
];

pub fn is_command(word: &str) -> bool {
    COMMANDS.contains(&word)
}

/// Splits `text` at its first `#` outside quotes: (command, comment if any).
fn split_comment(text: &str) -> (&str, Option<&str>) {
    let mut quote: Option<char> = None;
    for (i, c) in text.char_indices() {
        match (quote, c) {
            (None, '"') | (None, '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') => return (&text[..i], Some(&text[i + 1..])),
            _ => {}
        }
    }
    (text, None)
}

/// The script's commands, continuation lines joined, comments dropped, lines broken in print
/// joined to the line they belong to.
pub fn lines(source: &str) -> Vec<Line> {
    // logical lines: (first number, command text, has a comment, ends with a comment)
    struct Logical {
        number: usize,
        last: usize,
        text: String,
        comment: bool,
    }
    let physical: Vec<&str> = source.lines().collect();
    let mut logical = Vec::new();
    let mut i = 0;
    while i < physical.len() {
        let number = i + 1;
        let mut text = String::new();
        let comment = loop {
            let (cmd, rest) = split_comment(physical[i]);
            let comment = rest.is_some();
            let trimmed = cmd.trim_end();
            i += 1;
            if let Some(head) = trimmed.strip_suffix('&') {
                text.push_str(head);
                text.push(' ');
                if i < physical.len() {
                    continue;
                }
            } else {
                text.push_str(trimmed);
            }
            break comment;
        };
        logical.push(Logical {
            number,
            last: i,
            text,
            comment,
        });
    }
    let mut out: Vec<Line> = Vec::new();
    // whether the previous physical line holds a command (or a comment) a broken tail belongs to
    let mut previous: Option<(usize, bool)> = None; // (last physical line, ended in a comment)
    for l in logical {
        let first = l.text.split_whitespace().next();
        let continues = matches!(previous, Some((last, _)) if last + 1 == l.number);
        match first {
            None => {
                previous = if l.comment {
                    Some((l.last, true))
                } else {
                    None
                };
                continue;
            }
            Some(word) if continues && !is_command(word) && !word.starts_with('$') => {
                let (_, in_comment) = previous.expect("continues implies a previous line");
                let tail = l.text.trim().to_string();
                if !in_comment {
                    if let Some(prev) = out.last_mut() {
                        prev.text.push(' ');
                        prev.text.push_str(&tail);
                    }
                }
                // a comment line in between has no Line of its own: attach to the last command
                if let Some(prev) = out.last_mut() {
                    prev.joined.push(Joined {
                        number: l.number,
                        text: tail,
                        comment: in_comment,
                    });
                } else {
                    out.push(Line {
                        number: l.number,
                        text: l.text,
                        joined: Vec::new(),
                    });
                }
                previous = Some((l.last, in_comment || l.comment));
                continue;
            }
            Some(_) => {}
        }
        previous = Some((l.last, l.comment));
        out.push(Line {
            number: l.number,
            text: l.text,
            joined: Vec::new(),
        });
    }
    out
}

/// Words of a substituted line; quotes ("..." '...' """...""") group words and are removed.
pub fn words(text: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut rest = text.trim_start();
    while !rest.is_empty() {
        let (word, after) = if let Some(r) = rest.strip_prefix("\"\"\"") {
            let end = r.find("\"\"\"").ok_or("a \"\"\" quote is not closed")?;
            (r[..end].to_string(), &r[end + 3..])
        } else if let Some(q) = rest.chars().next().filter(|c| *c == '"' || *c == '\'') {
            let r = &rest[1..];
            let end = r
                .find(q)
                .ok_or_else(|| format!("a {q} quote is not closed"))?;
            (r[..end].to_string(), &r[end + 1..])
        } else {
            let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
            (rest[..end].to_string(), &rest[end..])
        };
        out.push(word);
        rest = after.trim_start();
    }
    Ok(out)
}

/// Substitutes `$x`, `${name}` and `$(formula)` outside quotes, as LIGGGHTS does when it reads a
/// line: `value(name)` gives a variable's text, `formula(text)` evaluates an immediate formula.
pub fn substitute(
    text: &str,
    value: &mut dyn FnMut(&str) -> Result<String, String>,
    formula: &mut dyn FnMut(&str) -> Result<String, String>,
) -> Result<String, String> {
    let mut out = String::new();
    let mut quote: Option<char> = None;
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match (quote, c) {
            (None, '"') | (None, '\'') => {
                quote = Some(c);
                out.push(c);
            }
            (Some(q), c) if c == q => {
                quote = None;
                out.push(c);
            }
            (None, '$') => {
                let next = chars.get(i + 1).copied();
                let (close, inner_start) = match next {
                    Some('{') => ('}', i + 2),
                    Some('(') => (')', i + 2),
                    Some(c) if !c.is_whitespace() => {
                        out.push_str(&value(&c.to_string())?);
                        i += 2;
                        continue;
                    }
                    _ => return Err("a '$' with no variable name after it".into()),
                };
                let mut depth = 0;
                let mut end = None;
                for (j, &ch) in chars.iter().enumerate().skip(inner_start) {
                    if close == ')' && ch == '(' {
                        depth += 1;
                    } else if ch == close {
                        if depth == 0 {
                            end = Some(j);
                            break;
                        }
                        depth -= 1;
                    }
                }
                let end =
                    end.ok_or_else(|| format!("'${}' is not closed by '{close}'", next.unwrap()))?;
                let inner: String = chars[inner_start..end].iter().collect();
                out.push_str(&if close == '}' {
                    value(&inner)?
                } else {
                    formula(&inner)?
                });
                i = end + 1;
                continue;
            }
            _ => out.push(c),
        }
        i += 1;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuation_comments_and_print_breaks() {
        let src = "fix a all b c &\n   d e # note\nfix t all particletemplate/sphere 1 density constant 7800\nradius constant 0.002\n\nvariable v equal 1 # a comment broken\nfor integral\nrun 10\n";
        let l = lines(src);
        assert_eq!(l.len(), 4, "{l:?}");
        assert_eq!(l[0].number, 1);
        assert_eq!(
            l[0].text.split_whitespace().collect::<Vec<_>>(),
            ["fix", "a", "all", "b", "c", "d", "e"]
        );
        assert_eq!(
            l[1].text,
            "fix t all particletemplate/sphere 1 density constant 7800 radius constant 0.002"
        );
        assert_eq!(
            l[1].joined,
            vec![Joined {
                number: 4,
                text: "radius constant 0.002".into(),
                comment: false
            }]
        );
        assert_eq!(l[2].text.trim(), "variable v equal 1");
        assert!(l[2].joined[0].comment && l[2].joined[0].number == 7);
        assert_eq!(l[3].number, 8);
    }

    #[test]
    fn an_unknown_word_after_a_blank_line_stays_a_line() {
        let l = lines("run 1\n\nbogus 3\n");
        assert_eq!(l.len(), 2);
        assert_eq!((l[1].number, l[1].text.as_str()), (3, "bogus 3"));
    }

    #[test]
    fn substitution_and_words() {
        let mut value = |n: &str| match n {
            "d" => Ok("D".to_string()),
            "dt" => Ok("1e-7".to_string()),
            _ => Err(format!("no {n}")),
        };
        let mut formula = |f: &str| Ok(format!("<{f}>"));
        let s = substitute(
            "timestep ${dt} $d $(1/(2)) \"$d\"",
            &mut value,
            &mut formula,
        )
        .unwrap();
        assert_eq!(s, "timestep 1e-7 D <1/(2)> \"$d\"");
        assert!(substitute("x ${nope}", &mut value, &mut formula).is_err());
        assert_eq!(
            words("if \"${a} == 1\" then 'x y'").unwrap(),
            ["if", "${a} == 1", "then", "x y"]
        );
        assert!(words("print \"open").is_err());
    }
}
