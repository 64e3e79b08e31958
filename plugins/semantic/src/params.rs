//! Parameters of the semantic layer, by the original names.

use serde::{Deserialize, Serialize};

/// `num_class` (class 0 = free) and the Dirichlet `prior` of every class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SemanticParams {
    pub num_class: usize,
    pub prior: f32,
    /// Optional names of classes 0..num_class.
    #[serde(default)]
    pub class_names: Vec<String>,
}

impl SemanticParams {
    pub fn validate(&self) -> Result<(), String> {
        if self.num_class < 2 {
            return Err(format!("num_class must be at least 2 (class 0 is free), got {}", self.num_class));
        }
        if !(self.prior.is_finite() && self.prior > 0.0) {
            return Err(format!("prior must be positive, got {}", self.prior));
        }
        if !self.class_names.is_empty() && self.class_names.len() != self.num_class {
            return Err(format!("{} class names for num_class {}", self.class_names.len(), self.num_class));
        }
        Ok(())
    }
}
