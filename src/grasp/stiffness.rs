//! The grasp's stiffness point, validated once where it enters (pipeline file, `inspect`
//! flags) and passed typed from there on.

/// Nominal structural stiffness k_stru, N/mm (SPEC §3).
pub const NOMINAL_K_STRU: f64 = 1.0;
/// Nominal joint stiffness k_ss, N·mm/rad (SPEC §3).
pub const NOMINAL_K_SS: f64 = 100.0;

/// The range both stiffnesses must lie in: beyond it C_s + J C_q Jᵀ loses every digit of one
/// of its two terms in double precision (a million times the nominal values either way).
pub const STIFFNESS_RANGE: [f64; 2] = [1e-6, 1e6];

/// A stiffness point: structural stiffness k_stru (N/mm, C_s = I/k_stru) and joint stiffness
/// k_ss (N·mm/rad, C_q = I/k_ss), each finite and in [`STIFFNESS_RANGE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiffness {
    k_stru: f64,
    k_ss: f64,
}

/// Which stiffness was out of range, and its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {} {unit} is not a finite number in [{lo:e}, {hi:e}]", crate::quantity::readable(*value), lo = STIFFNESS_RANGE[0], hi = STIFFNESS_RANGE[1])]
pub struct StiffnessError {
    /// `k_stru` or `k_ss`.
    pub name: &'static str,
    pub value: f64,
    pub unit: &'static str,
}

impl Stiffness {
    /// The nominal point (k_stru = 1 N/mm, k_ss = 100 N·mm/rad).
    pub const NOMINAL: Stiffness = Stiffness {
        k_stru: NOMINAL_K_STRU,
        k_ss: NOMINAL_K_SS,
    };

    /// k_stru in N/mm, k_ss in N·mm/rad, each checked.
    pub fn new(k_stru: f64, k_ss: f64) -> Result<Stiffness, StiffnessError> {
        Stiffness::check("k_stru", k_stru, "N/mm")?;
        Stiffness::check("k_ss", k_ss, "N·mm/rad")?;
        Ok(Stiffness { k_stru, k_ss })
    }

    /// One stiffness value checked against [`STIFFNESS_RANGE`].
    pub fn check(name: &'static str, value: f64, unit: &'static str) -> Result<(), StiffnessError> {
        let [lo, hi] = STIFFNESS_RANGE;
        if value.is_finite() && (lo..=hi).contains(&value) {
            Ok(())
        } else {
            Err(StiffnessError { name, value, unit })
        }
    }

    /// k_stru, N/mm.
    pub fn k_stru(self) -> f64 {
        self.k_stru
    }

    /// k_ss, N·mm/rad.
    pub fn k_ss(self) -> f64 {
        self.k_ss
    }
}
