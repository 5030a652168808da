//! The plain data a model shares with the layer that exports it, so that neither depends
//! on the other: the physics core declares its parameters with these types, and the FMI
//! layer checks and publishes them.
//!
//! - [`Range`]: the admissible values of a variable (open, closed or half-open);
//! - [`CodeName`] and [`describe_codes`]: the meaning of each value of an integer code;
//! - [`codec`]: the little-endian byte format saved states are written in.
//!
//! No dependencies, no FFI, no physics.

use std::fmt;

pub mod codec;

/// A closed, open or half-open interval of admissible values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub min_inclusive: bool,
    pub max_inclusive: bool,
}

impl Range {
    pub const fn any() -> Self {
        Range {
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            min_inclusive: false,
            max_inclusive: false,
        }
    }
    pub const fn positive(max: f64) -> Self {
        Range {
            min: 0.0,
            max,
            min_inclusive: false,
            max_inclusive: true,
        }
    }
    pub const fn non_negative(max: f64) -> Self {
        Range {
            min: 0.0,
            max,
            min_inclusive: true,
            max_inclusive: true,
        }
    }
    pub const fn closed(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            min_inclusive: true,
            max_inclusive: true,
        }
    }

    pub fn contains(&self, v: f64) -> bool {
        if !v.is_finite() {
            return false;
        }
        let lo = if self.min_inclusive {
            v >= self.min
        } else {
            v > self.min
        };
        let hi = if self.max_inclusive {
            v <= self.max
        } else {
            v < self.max
        };
        lo && hi
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lo_b = if self.min_inclusive { '[' } else { '(' };
        let hi_b = if self.max_inclusive { ']' } else { ')' };
        let lo = if self.min.is_finite() {
            format!("{}", self.min)
        } else {
            "-inf".into()
        };
        let hi = if self.max.is_finite() {
            format!("{}", self.max)
        } else {
            "inf".into()
        };
        write!(f, "{lo_b}{lo}, {hi}{hi_b}")
    }
}

/// `description`, and for an integer code the meaning of each code after it:
/// `Interpolation: 1 = ramp (linear), 2 = hold`.
pub fn describe_codes(description: &str, codes: &[CodeName]) -> String {
    if codes.is_empty() {
        return description.to_string();
    }
    let codes: Vec<String> = codes
        .iter()
        .map(|c| match c.summary {
            "" => format!("{} = {}", c.code, c.name),
            s => format!("{} = {} ({s})", c.code, c.name),
        })
        .collect();
    format!("{description}: {}", codes.join(", "))
}

/// One value of an integer code and what it selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CodeName {
    pub code: i64,
    pub name: &'static str,
    /// A few words after the name, in parentheses (may be empty).
    pub summary: &'static str,
}
