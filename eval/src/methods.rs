//! The method registry: method names → policies.
//!
//! - Fixed controllers: `script`, `ffb`, `reactive`, `reactive-guard` (no models).
//! - Learned and model-assisted methods, each a group with seed policies `-s0`, `-s1`, `-s2`:
//!   `bc-v`, `bc-vt`, `iql-v`, `iql-vt` (reactive, `MODELS/<group>-s<k>/`),
//!   `wm-bc-v`, `wm-bc-vt`, `wm-rl-v`, `wm-rl-vt` (imagined actors),
//!   `model`, `model-guard` (the selector on `MODELS/wm-vt-s<k>/`).
//!   A group name without a seed expands to its three seed policies.
//! - `study`: the 34 policy configurations of the study's Table 1.
use std::path::{Path, PathBuf};
use std::sync::Arc;
use vtlift_sim::policy::{self, Policy};
use vtlift_sim::provenance::PolicySource;

/// Errors naming an unknown or unavailable method.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MethodError {
    /// No such method.
    #[error("unknown method `{0}` (fixed: script, ffb, reactive, reactive-guard; learned groups: bc-v, bc-vt, iql-v, iql-vt, wm-bc-v, wm-bc-vt, wm-rl-v, wm-rl-vt, model, model-guard, each with -s0..-s2; or `study`)")]
    Unknown(String),
    /// The list names no method.
    #[error("the method list is empty (name at least one, e.g. `ffb` or `study`)")]
    Empty,
    /// The method's policy could not be built (a model that does not load, say).
    #[error("method `{method}`: {reason}")]
    Load {
        /// Method.
        method: String,
        /// What its factory reported.
        reason: String,
    },
    /// The method needs trained models.
    #[error("method `{method}` needs trained models: {why}")]
    NeedsModels {
        /// Method.
        method: String,
        /// What is missing.
        why: String,
    },
}

/// Builds a method's policy, or says in words why it cannot (the registry names the method
/// around the words: [`MethodError::Load`]).
type Factory = dyn Fn() -> Result<Box<dyn Policy>, String> + Send + Sync;

/// A method as the protocol runner sees it: a name, its table group, what its policy is
/// made of, and a policy factory.
#[derive(Clone)]
pub struct Method {
    /// Record name (e.g. `ffb`, `model-guard-s1`).
    pub name: String,
    /// Table group (seed replicates share one, e.g. `model-guard`).
    pub group: String,
    /// The policy's provenance (fixed controller, or the hashes of the checkpoints it loaded
    /// when the method was resolved): a stored record is reused only if it matches.
    pub source: PolicySource,
    factory: Arc<Factory>,
}

impl Method {
    /// A method from a factory; its source is read from one policy the factory builds.
    pub fn new(
        name: impl Into<String>,
        group: impl Into<String>,
        factory: impl Fn() -> Result<Box<dyn Policy>, String> + Send + Sync + 'static,
    ) -> Result<Self, MethodError> {
        let name = name.into();
        let source = factory()
            .map_err(|reason| MethodError::Load {
                method: name.clone(),
                reason,
            })?
            .source();
        Ok(Method {
            name,
            group: group.into(),
            source,
            factory: Arc::new(factory),
        })
    }

    /// A fresh policy (learned ones are read from disk again).
    pub fn policy(&self) -> Result<Box<dyn Policy>, MethodError> {
        (self.factory)().map_err(|reason| MethodError::Load {
            method: self.name.clone(),
            reason,
        })
    }
}

impl std::fmt::Debug for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Method({})", self.name)
    }
}

/// The learned and model-assisted groups of the study, in Table 1 order.
pub const LEARNED_GROUPS: [&str; 10] = [
    "wm-bc-v",
    "wm-bc-vt",
    "wm-rl-v",
    "wm-rl-vt",
    "bc-v",
    "bc-vt",
    "iql-v",
    "iql-vt",
    "model-guard",
    "model",
];

/// The study's 34 policy configurations.
pub fn study_methods() -> Vec<String> {
    let mut v: Vec<String> = LEARNED_GROUPS[..8]
        .iter()
        .flat_map(|g| (0..3).map(move |s| format!("{g}-s{s}")))
        .collect();
    v.extend(["script", "ffb"].map(String::from));
    v.extend(
        LEARNED_GROUPS[8..]
            .iter()
            .flat_map(|g| (0..3).map(move |s| format!("{g}-s{s}"))),
    );
    v.extend(["reactive-guard", "reactive"].map(String::from));
    v
}

/// The group of a method name: the name without its `-s<k>` seed suffix.
pub fn group_of(name: &str) -> String {
    vtlift_models::split_seed_suffix(name).0.to_string()
}

fn load_learned(name: &str, models: &Path) -> Result<Option<Box<dyn Policy>>, String> {
    if let Some(p) =
        vtlift_models::reactive::load_reactive_policy(name, models).map_err(|e| e.to_string())?
    {
        return Ok(Some(p));
    }
    if let Some(p) = crate::selector::load_selector(name, models).map_err(|e| e.to_string())? {
        return Ok(Some(p));
    }
    load_imagined(name, models)
}

fn load_imagined(name: &str, models: &Path) -> Result<Option<Box<dyn Policy>>, String> {
    vtlift_models::imagination::load_wm_policy(name, models).map_err(|e| e.to_string())
}

/// Resolves a comma-separated method list (a name given twice counts once); learned methods
/// load from `models` (checked once here, so a missing or corrupt checkpoint fails before any
/// episode runs).
pub fn resolve_with(list: &str, models: Option<&Path>) -> Result<Vec<Method>, MethodError> {
    let mut names: Vec<String> = Vec::new();
    let mut push = |n: String| {
        let canonical = match n.as_str() {
            "force_feedback" => "ffb".to_string(),
            "reactive_no_guard" => "reactive".to_string(),
            "reactive_guard" => "reactive-guard".to_string(),
            _ => n,
        };
        if !names.contains(&canonical) {
            names.push(canonical);
        }
    };
    for raw in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match raw {
            "study" => study_methods().into_iter().for_each(&mut push),
            g if LEARNED_GROUPS.contains(&g) => (0..3).for_each(|s| push(format!("{g}-s{s}"))),
            n => push(n.to_string()),
        }
    }
    if names.is_empty() {
        return Err(MethodError::Empty);
    }
    let mut out = Vec::new();
    for name in names {
        if policy::fixed(&name).is_some() {
            let n = name.clone();
            out.push(Method {
                name: name.clone(),
                group: name.clone(),
                source: PolicySource::fixed(&name),
                factory: Arc::new(move || policy::fixed(&n).ok_or_else(|| "fixed".to_string())),
            });
            continue;
        }
        if !LEARNED_GROUPS.contains(&group_of(&name).as_str()) {
            return Err(MethodError::Unknown(name));
        }
        let Some(dir) = models else {
            return Err(MethodError::NeedsModels {
                method: name,
                why: "pass --models DIR".into(),
            });
        };
        let source = match load_learned(&name, dir) {
            Ok(Some(p)) => p.source(),
            Ok(None) => return Err(MethodError::Unknown(name)),
            Err(why) => return Err(MethodError::NeedsModels { method: name, why }),
        };
        let (n, dir): (String, PathBuf) = (name.clone(), dir.to_path_buf());
        out.push(Method {
            group: group_of(&name),
            name,
            source,
            factory: Arc::new(move || {
                load_learned(&n, &dir)?.ok_or_else(|| format!("`{n}` is not a learned method"))
            }),
        });
    }
    Ok(out)
}

/// Resolves fixed controllers only (no models directory).
pub fn resolve(list: &str) -> Result<Vec<Method>, MethodError> {
    resolve_with(list, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_has_34_policies_in_14_groups() {
        let m = study_methods();
        assert_eq!(m.len(), 34);
        let mut groups: Vec<String> = m.iter().map(|n| group_of(n)).collect();
        groups.dedup();
        assert_eq!(groups.len(), 14);
        assert_eq!(group_of("model-guard-s2"), "model-guard");
        assert_eq!(group_of("reactive-guard"), "reactive-guard");
    }

    #[test]
    fn learned_methods_need_models_and_unknown_names_are_named() {
        let e = resolve("iql-vt-s0").unwrap_err();
        assert!(e.to_string().contains("pass --models DIR"), "{e}");
        let e = resolve("jiggle").unwrap_err();
        assert!(e.to_string().contains("unknown method `jiggle`"), "{e}");
        let e = resolve_with("model-s0", Some(Path::new("/nonexistent"))).unwrap_err();
        assert!(e.to_string().contains("model-s0"), "{e}");
        assert_eq!(resolve("script,ffb").unwrap().len(), 2);
        // Defect 7: duplicates count once, an empty list is an error.
        let m = resolve("ffb, ffb,force_feedback,script").unwrap();
        let names: Vec<&str> = m.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["ffb", "script"]);
        for empty in ["", " , ", ","] {
            let e = resolve(empty).unwrap_err();
            assert!(e.to_string().contains("empty"), "{e}");
        }
        assert_eq!(m[0].source, PolicySource::fixed("ffb"));
    }
}
