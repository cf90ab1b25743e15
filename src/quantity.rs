//! The range every number read from a file or a flag must lie in, one [`Quantity`] per kind
//! of number (a length, an angle, a force…). Readers check each value where it enters
//! ([`Quantity::check`]) and report the file and field; the core then never sees a NaN, an
//! infinity or a magnitude whose square overflows (a normal of 1e200 mm has no length in
//! double precision).
//!
//! The ranges are generous: a hand is millimetres to a metre, a grasp force newtons. They
//! exist to keep arithmetic finite, not to judge the science.

/// A kind of number and its admissible closed range `[lo, hi]`, in `unit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantity {
    /// What the number is, for messages ("a length").
    pub what: &'static str,
    pub unit: &'static str,
    pub lo: f64,
    pub hi: f64,
}

/// A value outside its quantity's range (or not a number at all).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{} is not {what} in [{lo:e}, {hi:e}]{unit}", readable(*value), what = quantity.what, lo = quantity.lo, hi = quantity.hi, unit = if quantity.unit.is_empty() { String::new() } else { format!(" {}", quantity.unit) })]
pub struct OutOfRange {
    pub quantity: Quantity,
    pub value: f64,
}

/// `v` as Rust prints it when that is short, else in exponent form (`-1e200`).
pub fn readable(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

impl Quantity {
    /// `value` when finite and in `[lo, hi]`.
    pub fn check(self, value: f64) -> Result<f64, OutOfRange> {
        if value.is_finite() && value >= self.lo && value <= self.hi {
            Ok(value)
        } else {
            Err(OutOfRange {
                quantity: self,
                value,
            })
        }
    }

    /// Every value checked; the first bad one with its index.
    pub fn check_all(self, values: &[f64]) -> Result<(), (usize, OutOfRange)> {
        for (i, &v) in values.iter().enumerate() {
            self.check(v).map_err(|e| (i, e))?;
        }
        Ok(())
    }
}

/// A position or a length (mm): contact points, centres, D-H lengths, Jacobian entries (N·mm/N).
pub const LENGTH: Quantity = Quantity {
    what: "a length",
    unit: "mm",
    lo: -1e6,
    hi: 1e6,
};

/// A strictly positive length (mm): a contact search radius.
pub const POSITIVE_LENGTH: Quantity = Quantity {
    what: "a positive length",
    unit: "mm",
    lo: 1e-9,
    hi: 1e6,
};

/// An angle (rad): joint angles, limits, D-H twists, offsets.
pub const ANGLE: Quantity = Quantity {
    what: "an angle",
    unit: "rad",
    lo: -1e3,
    hi: 1e3,
};

/// A component of a direction (a normal, a tangent): any scale, the direction is what counts.
pub const DIRECTION: Quantity = Quantity {
    what: "a direction component",
    unit: "",
    lo: -1e6,
    hi: 1e6,
};

/// A force (N): loads, bounds on contact components, f_min.
pub const FORCE: Quantity = Quantity {
    what: "a force",
    unit: "N",
    lo: -1e6,
    hi: 1e6,
};

/// A moment or a joint torque (N·mm).
pub const MOMENT: Quantity = Quantity {
    what: "a moment",
    unit: "N·mm",
    lo: -1e9,
    hi: 1e9,
};

/// A coefficient with no unit of its own: entries of an internal-force basis, of a synergy
/// matrix, glove calibration factors.
pub const COEFFICIENT: Quantity = Quantity {
    what: "a coefficient",
    unit: "",
    lo: -1e6,
    hi: 1e6,
};

/// A strictly positive weight of an objective.
pub const WEIGHT: Quantity = Quantity {
    what: "a positive weight",
    unit: "",
    lo: 1e-9,
    hi: 1e6,
};

/// A duration (s): posture windows, recording times.
pub const DURATION: Quantity = Quantity {
    what: "a duration",
    unit: "s",
    lo: 0.0,
    hi: 1e9,
};

/// A time stamp (s).
pub const TIME: Quantity = Quantity {
    what: "a time",
    unit: "s",
    lo: -1e9,
    hi: 1e9,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ends_are_in_and_everything_past_them_or_not_finite_is_out() {
        assert_eq!(LENGTH.check(1e6), Ok(1e6));
        assert_eq!(LENGTH.check(-1e6), Ok(-1e6));
        for bad in [1.000_001e6, -1e300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(LENGTH.check(bad).is_err(), "{bad}");
        }
        assert!(WEIGHT.check(0.0).is_err());
        assert_eq!(
            FORCE.check_all(&[1.0, 2.0, f64::NAN]).map_err(|(i, _)| i),
            Err(2)
        );
    }

    #[test]
    fn the_message_names_the_value_the_quantity_and_the_range() {
        let e = LENGTH.check(1e300).unwrap_err().to_string();
        assert_eq!(e, "1e300 is not a length in [-1e6, 1e6] mm");
        let e = WEIGHT.check(-1.0).unwrap_err().to_string();
        assert_eq!(e, "-1 is not a positive weight in [1e-9, 1e6]");
    }
}
