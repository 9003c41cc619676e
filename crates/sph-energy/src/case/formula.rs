//! Initial-field formulas of a case file: compiled once with `exmex`, their names bound to x, z,
//! the built-ins and the case's `[initial.constants]`, evaluated at every lattice point with a
//! clear error for a value that is not finite.
//!
//! Before `exmex` sees a formula it is scanned here: numbers in scientific notation (`1e-3`)
//! become named values (exmex would read `1e-3` as `1·e - 3`), an unknown function is reported as
//! an unknown name, and formulas longer than [`MAX_FORMULA_CHARS`] are refused (the parser's time
//! grows much faster than linearly with the length).

use super::CaseError;
use exmex::prelude::*;
use std::collections::BTreeMap;

pub(super) const BUILTINS: [&str; 7] = ["rho0", "c0", "nu", "mu", "g", "dx", "h"];

/// The constants of the expression language (`exmex`): a case constant of the same name would be
/// shadowed by them, so they are reserved.
const LANGUAGE_CONSTANTS: [&str; 6] = ["PI", "π", "TAU", "τ", "E", "e"];

/// The functions of the expression language.
const FUNCTIONS: [&str; 27] = [
    "abs", "acos", "acosh", "asin", "asinh", "atan", "atanh", "cbrt", "ceil", "cos", "cosh", "exp",
    "floor", "fract", "ln", "log", "log10", "log2", "max", "min", "round", "signum", "sin", "sinh",
    "sqrt", "tan", "tanh",
];

/// Longest formula accepted, in characters.
pub(super) const MAX_FORMULA_CHARS: usize = 4000;

/// Characters of a formula echoed in an error message.
const ECHO_CHARS: usize = 120;

/// Prefix of the names given to numbers in scientific notation (reserved).
const SCI_PREFIX: &str = "__sci";

/// Whether `name` may not be used for a case constant: x, z, the built-ins, the expression
/// language's constants and functions, and the names used internally.
pub(super) fn is_reserved(name: &str) -> bool {
    name == "x"
        || name == "z"
        || BUILTINS.contains(&name)
        || LANGUAGE_CONSTANTS.contains(&name)
        || FUNCTIONS.contains(&name)
        || name.starts_with("__")
}

/// The reserved names, for messages.
pub(super) fn reserved_names() -> String {
    let mut v = vec!["x", "z"];
    v.extend(BUILTINS);
    v.extend(LANGUAGE_CONSTANTS);
    format!(
        "{} and the functions ({})",
        v.join(", "),
        FUNCTIONS.join(", ")
    )
}

/// `text` cut to [`ECHO_CHARS`] characters for an error message.
pub(super) fn echo(text: &str) -> String {
    match text.char_indices().nth(ECHO_CHARS) {
        Some((i, _)) => format!("{}… ({} characters)", &text[..i], text.chars().count()),
        None => text.to_string(),
    }
}

/// A formula as the expression language reads it: numbers in scientific notation replaced by
/// names, with their values; and the names used as functions.
struct Scanned {
    text: String,
    sci: Vec<f64>,
    calls: Vec<String>,
}

fn is_name_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn is_name_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

fn scan(text: &str) -> Scanned {
    let chars: Vec<char> = text.chars().collect();
    let (mut out, mut sci, mut calls) = (String::with_capacity(text.len()), Vec::new(), Vec::new());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if is_name_start(c) {
            let start = i;
            while i < chars.len() && is_name_char(chars[i]) {
                i += 1;
            }
            let name: String = chars[start..i].iter().collect();
            let mut j = i;
            while j < chars.len() && chars[j].is_whitespace() {
                j += 1;
            }
            if j < chars.len() && chars[j] == '(' {
                calls.push(name.clone());
            }
            out.push_str(&name);
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            // an exponent: e or E, an optional sign, at least one digit
            let mut j = i;
            if j < chars.len() && (chars[j] == 'e' || chars[j] == 'E') {
                j += 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                let digits = j;
                while j < chars.len() && chars[j].is_ascii_digit() {
                    j += 1;
                }
                let ends_name = j < chars.len() && is_name_char(chars[j]);
                if j > digits && !ends_name {
                    let literal: String = chars[start..j].iter().collect();
                    if let Ok(v) = literal.parse::<f64>() {
                        out.push_str(&format!("{SCI_PREFIX}{}", sci.len()));
                        sci.push(v);
                        i = j;
                        continue;
                    }
                }
            }
            out.extend(&chars[start..i]);
        } else {
            out.push(c);
            i += 1;
        }
    }
    Scanned {
        text: out,
        sci,
        calls,
    }
}

/// A compiled initial-field formula.
pub(super) struct Formula<'a> {
    field: &'a str,
    text: &'a str,
    expr: FlatEx<f64>,
    /// The value of each variable of `expr`, in the order of `var_names`.
    slots: Vec<Slot>,
}

#[derive(Clone, Copy)]
enum Slot {
    X,
    Z,
    Value(f64),
}

impl<'a> Formula<'a> {
    pub(super) fn compile(
        field: &'a str,
        text: &'a str,
        names: &BTreeMap<String, f64>,
    ) -> Result<Self, CaseError> {
        let n = text.chars().count();
        if n > MAX_FORMULA_CHARS {
            return Err(CaseError::FormulaParse {
                field: field.to_string(),
                formula: echo(text),
                message: format!(
                    "the formula has {n} characters, more than the limit of {MAX_FORMULA_CHARS}"
                ),
            });
        }
        let scanned = scan(text);
        let unknown = |name: &str| CaseError::FormulaUnknown {
            field: field.to_string(),
            formula: echo(text),
            name: name.to_string(),
            builtins: BUILTINS.join(", "),
        };
        if let Some(f) = scanned
            .calls
            .iter()
            .find(|f| !FUNCTIONS.contains(&f.as_str()))
        {
            return Err(unknown(f));
        }
        let expr = exmex::parse::<f64>(&scanned.text).map_err(|e| CaseError::FormulaParse {
            field: field.to_string(),
            formula: echo(text),
            message: e.to_string(),
        })?;
        let mut slots = Vec::new();
        for name in expr.var_names() {
            slots.push(match name.as_str() {
                "x" => Slot::X,
                "z" => Slot::Z,
                other => match other
                    .strip_prefix(SCI_PREFIX)
                    .and_then(|k| k.parse::<usize>().ok())
                {
                    Some(k) if k < scanned.sci.len() => Slot::Value(scanned.sci[k]),
                    _ => match names.get(other) {
                        Some(v) => Slot::Value(*v),
                        None => return Err(unknown(other)),
                    },
                },
            });
        }
        Ok(Self {
            field,
            text,
            expr,
            slots,
        })
    }

    pub(super) fn eval(&self, x: f64, z: f64, vars: &mut Vec<f64>) -> Result<f64, CaseError> {
        vars.clear();
        vars.extend(self.slots.iter().map(|s| match s {
            Slot::X => x,
            Slot::Z => z,
            Slot::Value(v) => *v,
        }));
        let err = |value: String| CaseError::FormulaValue {
            field: self.field.to_string(),
            formula: echo(self.text),
            x,
            z,
            value,
        };
        match self.expr.eval(vars) {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(err(v.to_string())),
            Err(e) => Err(err(format!("an error ({e})"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(text: &str, x: f64, z: f64) -> Result<f64, CaseError> {
        let names = BTreeMap::from([("A".to_string(), 2.0), ("k".to_string(), 3.0)]);
        let f = Formula::compile("initial.u", text, &names)?;
        f.eval(x, z, &mut Vec::new())
    }

    /// Scientific notation means what it says (a number, not `1·e - 3`), beside names that
    /// contain digits and the language's e.
    #[test]
    fn scientific_notation_is_a_number() {
        assert_eq!(at("1e-3*x", 2.0, 0.0).unwrap(), 2e-3);
        assert_eq!(at("2.5E+2 + A", 0.0, 0.0).unwrap(), 252.0);
        assert_eq!(at(".5e1*k", 0.0, 0.0).unwrap(), 15.0);
        assert_eq!(at("3e2", 0.0, 0.0).unwrap(), 300.0);
        // `e` alone is Euler's number; `2*e` and `x2e1`-like names are not numbers
        assert!((at("2*e", 0.0, 0.0).unwrap() - 2.0 * std::f64::consts::E).abs() < 1e-15);
        assert!((at("exp(1)", 0.0, 0.0).unwrap() - std::f64::consts::E).abs() < 1e-15);
    }

    /// An unknown function is an unknown name (not the parser's internal message); a formula
    /// too long to parse in reasonable time is refused at once, its echo cut short.
    #[test]
    fn unknown_functions_and_long_formulas_get_clear_messages() {
        let msg = at("foo(x) + 1", 0.0, 0.0).unwrap_err().to_string();
        assert!(msg.contains("unknown name `foo`"), "{msg}");
        let msg = at("A*bar", 0.0, 0.0).unwrap_err().to_string();
        assert!(msg.contains("unknown name `bar`"), "{msg}");
        let long = vec!["x"; 60_000].join("+");
        let t = std::time::Instant::now();
        let msg = at(&long, 0.0, 0.0).unwrap_err().to_string();
        assert!(t.elapsed().as_secs_f64() < 1.0);
        assert!(msg.contains("more than the limit of 4000"), "{msg}");
        assert!(msg.len() < 400, "{msg}");
        // the longest accepted formula parses and evaluates
        let ok = vec!["x"; MAX_FORMULA_CHARS / 2].join("+");
        assert_eq!(at(&ok, 1.0, 0.0).unwrap(), (MAX_FORMULA_CHARS / 2) as f64);
    }

    #[test]
    fn language_names_are_reserved() {
        for n in ["e", "E", "PI", "TAU", "π", "sin", "x", "g", "__sci0"] {
            assert!(is_reserved(n), "{n}");
        }
        for n in ["A", "k", "eps", "e0", "omega"] {
            assert!(!is_reserved(n), "{n}");
        }
    }
}
