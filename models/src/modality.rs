//! The input modality of every learner: vision only or visuotactile.
use serde::{Deserialize, Serialize};

/// Which inputs a network sees. The vision-only variant keeps the same networks and
/// parameter counts; its normalised touch input is zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Modality {
    /// Visuotactile: RGB, touch and proprioception.
    Vt,
    /// Vision only: normalised touch is zero.
    V,
}

impl Modality {
    /// Both, in the order of the study's tables (vision first).
    pub const ALL: [Modality; 2] = [Modality::V, Modality::Vt];

    /// `vt` or `v`.
    pub fn name(self) -> &'static str {
        match self {
            Modality::Vt => "vt",
            Modality::V => "v",
        }
    }

    /// Parses `vt` or `v`.
    pub fn parse(s: &str) -> Option<Modality> {
        match s {
            "vt" => Some(Modality::Vt),
            "v" => Some(Modality::V),
            _ => None,
        }
    }

    /// Whether the tactile input is zeroed.
    pub fn vision_only(self) -> bool {
        self == Modality::V
    }
}

impl std::fmt::Display for Modality {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Modality {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Modality::parse(s).ok_or_else(|| format!("unknown modality `{s}` (v, vt)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modalities_parse_from_their_names() {
        for m in Modality::ALL {
            assert_eq!(m.name().parse::<Modality>(), Ok(m));
            assert_eq!(m.to_string(), m.name());
        }
        let e = "rgb".parse::<Modality>().unwrap_err();
        assert!(e.contains("unknown modality `rgb` (v, vt)"), "{e}");
        assert!(Modality::V.vision_only() && !Modality::Vt.vision_only());
    }
}
