//! The four contact models of SPEC §2: which force components a contact transmits, in its
//! frame C_i (tangent x, tangent y, normal[, normal moment]; SPEC §1).

/// Contact model (SPEC §2). Components per contact, in its frame C_i:
/// (tangent x, tangent y, normal[, normal moment]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Deserialize)]
pub enum ContactModel {
    /// Frictionless point contact: f_n only.
    #[serde(rename = "FPC")]
    Fpc,
    /// Point contact with friction: (f_x, f_y, f_n), ‖(f_x, f_y)‖ ≤ μ f_n.
    #[serde(rename = "PCWF")]
    Pcwf,
    /// Soft finger, elliptic: (f_x, f_y, f_n, m_n), ‖(f_x/μ, f_y/μ, m_n/μ_t)‖ ≤ f_n.
    #[serde(rename = "SFCE")]
    Sfce,
    /// Soft finger, linearized: ‖(f_x, f_y)‖/μ + |m_n|/μ_t ≤ f_n.
    #[serde(rename = "SFCL")]
    Sfcl,
}

impl ContactModel {
    /// Number of force components c_i.
    pub fn dims(self) -> usize {
        match self {
            ContactModel::Fpc => 1,
            ContactModel::Pcwf => 3,
            ContactModel::Sfce | ContactModel::Sfcl => 4,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ContactModel::Fpc => "FPC",
            ContactModel::Pcwf => "PCWF",
            ContactModel::Sfce => "SFCE",
            ContactModel::Sfcl => "SFCL",
        }
    }

    /// Index of the normal component within a contact's block.
    pub fn normal_index(self) -> usize {
        match self {
            ContactModel::Fpc => 0,
            _ => 2,
        }
    }

    /// The constrained directions, as (is_angular, axis of C_i) per component.
    pub fn components(self) -> &'static [(bool, usize)] {
        match self {
            ContactModel::Fpc => &[(false, 2)],
            ContactModel::Pcwf => &[(false, 0), (false, 1), (false, 2)],
            ContactModel::Sfce | ContactModel::Sfcl => {
                &[(false, 0), (false, 1), (false, 2), (true, 2)]
            }
        }
    }
}
