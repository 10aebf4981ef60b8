//! The method registry: method names → policies.
//!
//! Fixed controllers (`script`, `ffb`, `reactive`, `reactive-guard`) need nothing; learned and
//! model-assisted methods load their checkpoints from a models directory.
use vtlift_sim::policy::{self, Policy};

/// Errors naming an unknown or unavailable method.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MethodError {
    /// No such method.
    #[error("unknown method `{0}` (fixed controllers: script, ffb, reactive, reactive-guard)")]
    Unknown(String),
    /// The method needs trained models.
    #[error("method `{method}` needs trained models: {why}")]
    NeedsModels {
        /// Method.
        method: String,
        /// What is missing.
        why: String,
    },
}

/// A method as the protocol runner sees it: a name, its table group, and a policy factory.
pub struct Method {
    /// Record name (e.g. `ffb`, `model-guard-s1`).
    pub name: String,
    /// Table group (seed replicates share one, e.g. `model-guard`).
    pub group: String,
    factory: Box<dyn Fn() -> Box<dyn Policy> + Send + Sync>,
}

impl Method {
    /// A method from a factory.
    pub fn new(
        name: impl Into<String>,
        group: impl Into<String>,
        factory: impl Fn() -> Box<dyn Policy> + Send + Sync + 'static,
    ) -> Self {
        Method {
            name: name.into(),
            group: group.into(),
            factory: Box::new(factory),
        }
    }

    /// A fresh policy.
    pub fn policy(&self) -> Box<dyn Policy> {
        (self.factory)()
    }
}

impl std::fmt::Debug for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Method({})", self.name)
    }
}

/// Resolves a comma-separated method list. Fixed controllers only for now; learned methods
/// come from `vtlift-models` adapters.
pub fn resolve(list: &str) -> Result<Vec<Method>, MethodError> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let canonical = match name {
            "force_feedback" => "ffb",
            "reactive_no_guard" => "reactive",
            "reactive_guard" => "reactive-guard",
            n => n,
        };
        if policy::fixed(canonical).is_none() {
            return Err(MethodError::Unknown(name.into()));
        }
        let n = canonical.to_string();
        out.push(Method::new(n.clone(), n.clone(), move || {
            policy::fixed(&n).expect("checked above")
        }));
    }
    Ok(out)
}
