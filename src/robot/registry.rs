//! Robot models shared by their document: jobs that bring the same robot document (every
//! stored job does: its canonical document names the whole robot) get one [`RobotModel`],
//! built once while the registry keeps it, instead of one model per validation.

use super::model::{ModelError, RobotModel};
use super::spec::RobotSpec;
use moka::sync::Cache;
use std::sync::Arc;

/// Models kept by default: a plant runs a handful of robot variants.
pub const MODELS_KEPT: u64 = 64;

/// Robot models by their document.
#[derive(Clone)]
pub struct ModelRegistry {
    models: Cache<String, Arc<RobotModel>>,
}

impl std::fmt::Debug for ModelRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelRegistry")
            .field("models", &self.models.entry_count())
            .finish()
    }
}

impl Default for ModelRegistry {
    fn default() -> Self {
        Self::new(MODELS_KEPT)
    }
}

impl ModelRegistry {
    /// A registry keeping at most `capacity` models (the least used are dropped first).
    pub fn new(capacity: u64) -> Self {
        ModelRegistry {
            models: Cache::new(capacity),
        }
    }

    /// The model of `spec`: the one already built from an equal document, or a new one. The
    /// key is the document's exact contents (`Debug` keeps every bit of every number, NaN
    /// and absent values apart), so two documents share a model only when they are equal.
    pub fn model(&self, spec: RobotSpec) -> Result<Arc<RobotModel>, ModelError> {
        let key = format!("{spec:?}");
        if let Some(model) = self.models.get(&key) {
            return Ok(model);
        }
        let model = Arc::new(RobotModel::from_spec(spec)?);
        self.models.insert(key, model.clone());
        Ok(model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_documents_share_one_model_and_different_ones_do_not() {
        let registry = ModelRegistry::default();
        let spec = RobotModel::vincitech().spec.clone();
        let a = registry.model(spec.clone()).unwrap();
        let b = registry.model(spec.clone()).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let mut heavier = spec;
        heavier.platform.mass_kg += 1.0;
        let c = registry.model(heavier).unwrap();
        assert!(!Arc::ptr_eq(&a, &c));
        assert_eq!(c.spec.platform.mass_kg, a.spec.platform.mass_kg + 1.0);
    }

    #[test]
    fn an_invalid_document_is_refused_every_time_and_never_kept() {
        let registry = ModelRegistry::default();
        let mut spec = RobotModel::vincitech().spec.clone();
        spec.platform.mass_kg = -1.0;
        assert!(registry.model(spec.clone()).is_err());
        assert!(registry.model(spec).is_err());
        registry.models.run_pending_tasks();
        assert_eq!(registry.models.entry_count(), 0);
    }
}
