//! The error of a scenario value out of range, naming its field, and the checks every
//! part of a scenario (materials, setup, numerics, skips) shares. A leaf module: the
//! modules that validate import it, it imports none of them.

use serde::{Deserialize, Serialize};

/// A scenario value that is out of range, with the dotted path of the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error, Serialize, Deserialize)]
#[error("{field}: {problem}")]
pub struct ScenarioError {
    /// Dotted path of the offending field, e.g. `setup.radii[1]`.
    pub field: String,
    /// What is wrong with the value, e.g. `must be > 0, got -1`.
    pub problem: String,
}

impl ScenarioError {
    /// The error for the field at dotted path `field`.
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> Self {
        ScenarioError { field: field.into(), problem: problem.into() }
    }
}

pub(crate) fn positive(field: &str, x: f64) -> Result<(), ScenarioError> {
    if !x.is_finite() {
        Err(ScenarioError::new(field, format!("must be a finite number, got {x}")))
    } else if x <= 0.0 {
        Err(ScenarioError::new(field, format!("must be > 0, got {x}")))
    } else {
        Ok(())
    }
}

pub(crate) fn non_negative(field: &str, x: f64) -> Result<(), ScenarioError> {
    if !x.is_finite() {
        Err(ScenarioError::new(field, format!("must be a finite number, got {x}")))
    } else if x < 0.0 {
        Err(ScenarioError::new(field, format!("must be >= 0, got {x}")))
    } else {
        Ok(())
    }
}

pub(crate) fn finite3(field: &str, v: &[f64; 3]) -> Result<(), ScenarioError> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(ScenarioError::new(format!("{field}[{k}]"), "must be a finite number"));
        }
    }
    Ok(())
}
