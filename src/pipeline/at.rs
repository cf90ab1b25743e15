//! Where in a pipeline file a stage entry is, for the errors and range checks of its
//! parameters (used by every stage's parameter reader).

use std::path::Path;

use crate::error::{Error, Result};

/// Where in the pipeline file a stage entry is: for error messages and range checks.
pub(super) struct At<'a> {
    pub(super) path: &'a Path,
    pub(super) i: usize,
}

impl At<'_> {
    pub(super) fn field(&self, f: &str) -> String {
        format!("stage[{}].{f}", self.i)
    }
    pub(super) fn err(&self, f: &str, message: impl Into<crate::Cause>) -> Error {
        Error::config(self.path, self.field(f), message)
    }
    /// At least one value, each finite and > 0.
    pub(super) fn positive(&self, k: &str, vs: &[f64]) -> Result<()> {
        if vs.is_empty() {
            return Err(self.err(k, "needs at least one value"));
        }
        match vs.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            Some(v) => Err(self.err(k, format!("must be > 0, got {v}"))),
            None => Ok(()),
        }
    }
}

