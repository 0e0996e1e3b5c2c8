//! The unit of length of an input file or document (`mm`, `m`, `in`).

use std::fmt;
use std::str::FromStr;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A unit of length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub enum LengthUnit {
    /// Millimetres.
    #[serde(rename = "mm")]
    Millimetre,
    /// Metres.
    #[serde(rename = "m")]
    Metre,
    /// Inches (25.4 mm).
    #[serde(rename = "in")]
    Inch,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Metre => 1.0,
            LengthUnit::Inch => 0.0254,
        }
    }

    /// The short name, as written in files: `mm`, `m` or `in`.
    pub fn name(self) -> &'static str {
        match self {
            LengthUnit::Millimetre => "mm",
            LengthUnit::Metre => "m",
            LengthUnit::Inch => "in",
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for LengthUnit {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "mm" => Ok(LengthUnit::Millimetre),
            "m" => Ok(LengthUnit::Metre),
            "in" => Ok(LengthUnit::Inch),
            other => Err(format!("unknown unit `{other}`: use mm, m or in")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_serialize_and_scale_alike() {
        for u in [LengthUnit::Millimetre, LengthUnit::Metre, LengthUnit::Inch] {
            assert_eq!(u.name().parse::<LengthUnit>().unwrap(), u);
            assert_eq!(
                serde_json::to_string(&u).unwrap(),
                format!("\"{}\"", u.name())
            );
            assert_eq!(u.to_string(), u.name());
        }
        assert_eq!(LengthUnit::Inch.metres(), 0.0254);
        assert!("ft"
            .parse::<LengthUnit>()
            .unwrap_err()
            .contains("use mm, m or in"));
    }
}
