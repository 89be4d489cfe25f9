//! Field-level validation errors shared by every input document: each names the field path
//! (`tasks[2].position_m[2]`) and the rule it breaks (`must be finite`).

use serde::Serialize;
use std::fmt;

/// One broken rule of one field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct FieldError {
    /// Path of the field in the document, e.g. `robot.platform.mass_kg`.
    pub field: String,
    /// The rule it breaks, e.g. `must be positive`.
    pub rule: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.rule)
    }
}

/// All broken rules of a document, in document order.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, thiserror::Error)]
#[serde(transparent)]
pub struct ValidationErrors(pub Vec<FieldError>);

impl fmt::Display for ValidationErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, "; ")?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl ValidationErrors {
    /// Prefix every field path with `prefix.` (used when a document is embedded in another).
    pub fn prefixed(self, prefix: &str) -> Self {
        ValidationErrors(
            self.0
                .into_iter()
                .map(|e| FieldError {
                    field: format!("{prefix}.{}", e.field),
                    rule: e.rule,
                })
                .collect(),
        )
    }
}

/// Collects [`FieldError`]s while a document is checked.
#[derive(Debug, Default)]
pub struct Validator {
    errors: Vec<FieldError>,
}

impl Validator {
    pub fn new() -> Self {
        Self::default()
    }

    /// Record that `field` breaks `rule`.
    pub fn fail(&mut self, field: impl Into<String>, rule: impl Into<String>) {
        self.errors.push(FieldError {
            field: field.into(),
            rule: rule.into(),
        });
    }

    /// Check `ok`, recording `rule` for `field` when it is false; returns `ok`.
    pub fn check(&mut self, ok: bool, field: impl Into<String>, rule: impl Into<String>) -> bool {
        if !ok {
            self.fail(field, rule);
        }
        ok
    }

    /// `value` must be a finite number.
    pub fn finite(&mut self, field: impl Into<String>, value: f64) -> bool {
        self.check(value.is_finite(), field, "must be finite")
    }

    /// `value` must be finite and > 0.
    pub fn positive(&mut self, field: impl Into<String>, value: f64) -> bool {
        let field = field.into();
        self.finite(field.clone(), value) && self.check(value > 0.0, field, "must be positive")
    }

    /// `value` must be finite and ≥ 0.
    pub fn non_negative(&mut self, field: impl Into<String>, value: f64) -> bool {
        let field = field.into();
        self.finite(field.clone(), value) && self.check(value >= 0.0, field, "must not be negative")
    }

    /// Every element of `values` must be finite (paths `field[i]`).
    pub fn all_finite(&mut self, field: &str, values: &[f64]) -> bool {
        let mut ok = true;
        for (i, v) in values.iter().enumerate() {
            ok &= self.finite(format!("{field}[{i}]"), *v);
        }
        ok
    }

    /// `values` must have exactly `len` elements.
    pub fn length(&mut self, field: &str, actual: usize, len: usize) -> bool {
        self.check(
            actual == len,
            field,
            format!("must have exactly {len} elements (has {actual})"),
        )
    }

    pub fn is_ok(&self) -> bool {
        self.errors.is_empty()
    }

    /// `Ok(value)` when nothing failed, else every recorded error.
    pub fn finish<T>(self, value: T) -> Result<T, ValidationErrors> {
        if self.errors.is_empty() {
            Ok(value)
        } else {
            Err(ValidationErrors(self.errors))
        }
    }

    pub fn into_errors(self) -> Vec<FieldError> {
        self.errors
    }
}
