//! LIGGGHTS (LAMMPS) equal-style formulas: numbers, `v_name`, thermo keywords the import can
//! know (step, dt, time, elapsed), math functions, arithmetic, comparisons and logic.

use std::f64::consts::PI;

/// What a formula may read while it is evaluated.
pub trait Context {
    /// The value of variable `name` (`v_name`, `${name}`), evaluated now.
    fn variable(&self, name: &str) -> Result<f64, String>;
    /// A thermo keyword (step, dt, time, elapsed) at this point of the script.
    fn keyword(&self, name: &str) -> Result<f64, String>;
}

pub fn evaluate(text: &str, ctx: &dyn Context) -> Result<f64, String> {
    let tokens = tokenize(text)?;
    let mut p = Parser {
        tokens: &tokens,
        at: 0,
        depth: 0,
        ctx,
    };
    let v = p.or()?;
    if p.at != tokens.len() {
        return Err(format!(
            "unexpected '{}' in formula '{text}'",
            tokens[p.at].text()
        ));
    }
    Ok(v)
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Number(f64),
    Name(String),
    Op(&'static str),
    Open,
    Close,
    Comma,
}

impl Token {
    fn text(&self) -> String {
        match self {
            Token::Number(x) => x.to_string(),
            Token::Name(n) => n.clone(),
            Token::Op(o) => o.to_string(),
            Token::Open => "(".into(),
            Token::Close => ")".into(),
            Token::Comma => ",".into(),
        }
    }
}

const OPS: [&str; 15] = [
    "&&", "||", "==", "!=", "<=", ">=", "<", ">", "+", "-", "*", "/", "^", "%", "!",
];

fn tokenize(text: &str) -> Result<Vec<Token>, String> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && b[j].is_ascii_digit() {
                    i = j;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let s = &text[start..i];
            out.push(Token::Number(s.parse().map_err(|_| {
                format!("'{s}' is not a number in formula '{text}'")
            })?));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len()
                && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'[' || b[i] == b']')
            {
                i += 1;
            }
            out.push(Token::Name(text[start..i].to_string()));
        } else if c == '(' {
            out.push(Token::Open);
            i += 1;
        } else if c == ')' {
            out.push(Token::Close);
            i += 1;
        } else if c == ',' {
            out.push(Token::Comma);
            i += 1;
        } else if let Some(op) = OPS.iter().find(|op| text[i..].starts_with(**op)) {
            out.push(Token::Op(op));
            i += op.len();
        } else {
            return Err(format!("'{c}' is not allowed in formula '{text}'"));
        }
    }
    Ok(out)
}

struct Parser<'a> {
    tokens: &'a [Token],
    at: usize,
    /// Open parentheses: bounded, so a formula cannot overflow the stack.
    depth: usize,
    ctx: &'a dyn Context,
}

impl Parser<'_> {
    fn peek_op(&self, ops: &[&str]) -> Option<&'static str> {
        match self.tokens.get(self.at) {
            Some(Token::Op(o)) if ops.contains(o) => Some(o),
            _ => None,
        }
    }

    fn binary(
        &mut self,
        ops: &[&str],
        next: fn(&mut Self) -> Result<f64, String>,
        apply: fn(&str, f64, f64) -> f64,
    ) -> Result<f64, String> {
        let mut v = next(self)?;
        while let Some(op) = self.peek_op(ops) {
            self.at += 1;
            let rhs = next(self)?;
            v = apply(op, v, rhs);
        }
        Ok(v)
    }

    fn or(&mut self) -> Result<f64, String> {
        self.binary(&["||"], Self::and, |_, a, b| truth(a != 0.0 || b != 0.0))
    }
    fn and(&mut self) -> Result<f64, String> {
        self.binary(&["&&"], Self::equality, |_, a, b| {
            truth(a != 0.0 && b != 0.0)
        })
    }
    fn equality(&mut self) -> Result<f64, String> {
        self.binary(&["==", "!="], Self::relation, |op, a, b| {
            truth(if op == "==" { a == b } else { a != b })
        })
    }
    fn relation(&mut self) -> Result<f64, String> {
        self.binary(&["<", "<=", ">", ">="], Self::sum, |op, a, b| {
            truth(match op {
                "<" => a < b,
                "<=" => a <= b,
                ">" => a > b,
                _ => a >= b,
            })
        })
    }
    fn sum(&mut self) -> Result<f64, String> {
        self.binary(&["+", "-"], Self::product, |op, a, b| {
            if op == "+" {
                a + b
            } else {
                a - b
            }
        })
    }
    fn product(&mut self) -> Result<f64, String> {
        let mut v = self.power()?;
        while let Some(op) = self.peek_op(&["*", "/", "%"]) {
            self.at += 1;
            let rhs = self.power()?;
            v = match op {
                "*" => v * rhs,
                _ if rhs == 0.0 => return Err("division by zero in a formula".into()),
                "/" => v / rhs,
                _ => v % rhs,
            };
        }
        Ok(v)
    }
    /// LAMMPS: exponentiation binds less than unary minus and goes left to right.
    fn power(&mut self) -> Result<f64, String> {
        self.binary(&["^"], Self::unary, |_, a, b| a.powf(b))
    }
    fn unary(&mut self) -> Result<f64, String> {
        // a loop, not recursion: a long run of signs cannot overflow the stack
        let mut ops = Vec::new();
        while let Some(op) = self.peek_op(&["-", "!"]) {
            self.at += 1;
            ops.push(op);
        }
        let mut v = self.atom()?;
        for op in ops.iter().rev() {
            v = if *op == "-" { -v } else { truth(v == 0.0) };
        }
        Ok(v)
    }
    fn atom(&mut self) -> Result<f64, String> {
        let token = self
            .tokens
            .get(self.at)
            .cloned()
            .ok_or("a formula ends where a value was expected")?;
        self.at += 1;
        match token {
            Token::Number(x) => Ok(x),
            Token::Open => {
                self.depth += 1;
                if self.depth > 200 {
                    return Err("a formula nests parentheses more than 200 deep".into());
                }
                let v = self.or()?;
                self.depth -= 1;
                self.expect_close()?;
                Ok(v)
            }
            Token::Name(name) => {
                if self.tokens.get(self.at) == Some(&Token::Open) {
                    self.at += 1;
                    let mut args = Vec::new();
                    if self.tokens.get(self.at) != Some(&Token::Close) {
                        loop {
                            args.push(self.or()?);
                            if self.tokens.get(self.at) == Some(&Token::Comma) {
                                self.at += 1;
                            } else {
                                break;
                            }
                        }
                    }
                    self.expect_close()?;
                    return self.function(&name, &args);
                }
                if let Some(v) = name.strip_prefix("v_") {
                    return self.ctx.variable(v);
                }
                if name == "PI" {
                    return Ok(PI);
                }
                if let Some(kind) = ["c_", "f_"].iter().find(|p| name.starts_with(**p)) {
                    return Err(format!(
                        "'{name}' is a {} of the running simulation, which the import cannot evaluate",
                        if *kind == "c_" { "compute" } else { "fix" }
                    ));
                }
                self.ctx.keyword(&name)
            }
            other => Err(format!("unexpected '{}' in a formula", other.text())),
        }
    }
    fn expect_close(&mut self) -> Result<(), String> {
        if self.tokens.get(self.at) == Some(&Token::Close) {
            self.at += 1;
            Ok(())
        } else {
            Err("a '(' in a formula is not closed".into())
        }
    }
    fn function(&self, name: &str, a: &[f64]) -> Result<f64, String> {
        let want = |n: usize| {
            if a.len() == n {
                Ok(())
            } else {
                Err(format!("{name}() takes {n} argument(s), got {}", a.len()))
            }
        };
        let one = |f: fn(f64) -> f64| want(1).map(|_| f(a[0]));
        match name {
            "sqrt" => one(f64::sqrt),
            "exp" => one(f64::exp),
            "ln" => one(f64::ln),
            "log" => one(f64::log10),
            "abs" => one(f64::abs),
            "sin" => one(f64::sin),
            "cos" => one(f64::cos),
            "tan" => one(f64::tan),
            "asin" => one(f64::asin),
            "acos" => one(f64::acos),
            "atan" => one(f64::atan),
            "ceil" => one(f64::ceil),
            "floor" => one(f64::floor),
            "round" => one(f64::round),
            "atan2" => want(2).map(|_| a[0].atan2(a[1])),
            "swiggle" | "cwiggle" => {
                want(3)?;
                let elapsed = self.ctx.keyword("elapsed")? * self.ctx.keyword("dt")?;
                let phase = 2.0 * PI * elapsed / a[2];
                // LAMMPS: x + y sin(w t) and x + y (1 - cos(w t)), t the time since the run began
                Ok(if name == "swiggle" {
                    a[0] + a[1] * phase.sin()
                } else {
                    a[0] + a[1] * (1.0 - phase.cos())
                })
            }
            _ => Err(format!(
                "{name}() is not a function the import evaluates (sqrt exp ln log abs sin cos tan asin acos atan atan2 ceil floor round swiggle cwiggle)"
            )),
        }
    }
}

fn truth(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Vars;
    impl Context for Vars {
        fn variable(&self, name: &str) -> Result<f64, String> {
            match name {
                "freq" => Ok(5.0),
                _ => Err(format!("no variable {name}")),
            }
        }
        fn keyword(&self, name: &str) -> Result<f64, String> {
            match name {
                "dt" => Ok(1e-6),
                "elapsed" => Ok(50000.0),
                _ => Err(format!("no keyword {name}")),
            }
        }
    }

    fn eval(s: &str) -> f64 {
        evaluate(s, &Vars).unwrap()
    }

    #[test]
    fn arithmetic_as_lammps() {
        assert_eq!(eval("1.0/v_freq"), 0.2);
        assert!((eval("2.0*PI*v_freq") - 10.0 * PI).abs() < 1e-12);
        assert_eq!(eval("-2^2"), 4.0);
        assert_eq!(eval("2^3^2"), 64.0);
        assert_eq!(eval("1+2*3-4/2"), 5.0);
        assert_eq!(eval("203.e8"), 2.03e10);
        assert_eq!(eval("(1 == 1) && (2 > 3 || 1)"), 1.0);
        assert_eq!(eval("round(0.2/dt)"), 200000.0);
        // a quarter period into the run: cwiggle is at its middle
        assert!(eval("-1*cwiggle(-0.013,0.013,0.2)").abs() < 1e-12);
        assert!(evaluate("1/0", &Vars).is_err());
        assert!(evaluate("c_fwall*2", &Vars)
            .unwrap_err()
            .contains("compute"));
        assert!(evaluate("v_nope", &Vars).unwrap_err().contains("nope"));
        assert!(evaluate("(1+2", &Vars).is_err());
        assert!(evaluate("1 2", &Vars).is_err());
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(evaluate(&deep, &Vars).unwrap_err().contains("deep"));
        assert!(evaluate(&"-".repeat(100_000), &Vars).is_err());
    }
}
