//! Column names shared by the report tables.

/// Column name of a joint angle in reports: `<joint>_rad`.
pub fn joint_column(joint: &str) -> String {
    format!("{joint}_rad")
}

/// The columns of `subsets.parquet` and `summary.parquet` that more than one place writes or
/// reads (the sweep's writer and reader, the shard merge, the page), spelled once.
pub mod sweep {
    pub const OBJECT: &str = "object";
    /// N·mm/rad.
    pub const K_SS: &str = "k_ss_Nmm_per_rad";
    /// N/mm.
    pub const K_STRU: &str = "k_stru_N_per_mm";
    pub const MASK: &str = "mask";
    pub const SYNERGIES: &str = "synergies";
    pub const SIZE: &str = "size";
    pub const E_S: &str = "e_s";
    pub const FORCE_CLOSURE: &str = "force_closure";
    /// N.
    pub const FC_MARGIN: &str = "fc_margin_N";
    pub const FC_STATUS: &str = "fc_status";
    /// Value and status columns of Ψ_f (N), Ψ_τ and Ψ_η (N·mm), in `Cost::ALL` order.
    pub const COSTS: [(&str, &str); 3] = [
        ("psi_f_N", "psi_f_status"),
        ("psi_tau_Nmm", "psi_tau_status"),
        ("psi_eta_Nmm", "psi_eta_status"),
    ];
    pub const NESTED_FORWARD: &str = "nested_forward";
    pub const NESTED_BACKWARD: &str = "nested_backward";
    pub const SINGLE: &str = "single";
    pub const ITERATIONS: &str = "iterations";
    pub const FALLBACKS: &str = "fallbacks";
    /// summary.parquet: the smallest force-closure subset size.
    pub const MIN_FORCE_CLOSURE_SIZE: &str = "min_force_closure_size";
}

/// The columns of `quality.parquet` that its writer (ingest) and the page both spell.
pub mod quality {
    pub const SEVERITY: &str = "severity";
    pub const KIND: &str = "kind";
    pub const JOINT: &str = "joint";
    pub const COUNT: &str = "count";
    pub const FILE: &str = "file";
    pub const LINE: &str = "line";
    pub const SUBJECT: &str = "subject";
    pub const OBJECT: &str = "object";
    pub const TRIAL: &str = "trial";
    pub const WORST_VALUE: &str = "worst_value";
    pub const MESSAGE: &str = "message";
}
