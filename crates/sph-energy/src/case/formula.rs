//! Initial-field formulas of a case file: compiled once with `exmex`, their names bound to x, z,
//! the built-ins and the case's `[initial.constants]`, evaluated at every lattice point with a
//! clear error for a value that is not finite.

use super::CaseError;
use exmex::prelude::*;
use std::collections::BTreeMap;

pub(super) const BUILTINS: [&str; 7] = ["rho0", "c0", "nu", "mu", "g", "dx", "h"];

/// A compiled initial-field formula.
pub(super) struct Formula<'a> {
    field: &'a str,
    text: &'a str,
    expr: FlatEx<f64>,
    /// For each variable of `expr` (alphabetical): None = x, Some(None) = z, or a constant.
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
        let expr = exmex::parse::<f64>(text).map_err(|e| {
            let sci = text.as_bytes().windows(3).any(|w| {
                w[0].is_ascii_digit()
                    && (w[1] == b'e' || w[1] == b'E')
                    && (w[2].is_ascii_digit() || w[2] == b'-' || w[2] == b'+')
            });
            let hint = if sci {
                " (numbers in scientific notation are not understood inside formulas: \
                 name the value in [initial.constants])"
            } else {
                ""
            };
            CaseError::FormulaParse {
                field: field.to_string(),
                formula: text.to_string(),
                message: format!("{e}{hint}"),
            }
        })?;
        let mut slots = Vec::new();
        for name in expr.var_names() {
            slots.push(match name.as_str() {
                "x" => Slot::X,
                "z" => Slot::Z,
                other => match names.get(other) {
                    Some(v) => Slot::Value(*v),
                    None => {
                        return Err(CaseError::FormulaUnknown {
                            field: field.to_string(),
                            formula: text.to_string(),
                            name: other.to_string(),
                            builtins: BUILTINS.join(", "),
                        });
                    }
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
            formula: self.text.to_string(),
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
