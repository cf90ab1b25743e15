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

/// How the report tables spell a solve's status (`fc_status`, `psi_*_status`); `handsyn
/// analyze` and the run's notes spell it the same way.
pub mod status {
    use crate::force::Status;

    /// A cost not solved for: not asked for, or the subset is not force-closure.
    pub const NOT_COMPUTED: &str = "not-computed";

    /// `status` spelled out.
    pub fn name(status: Status) -> &'static str {
        match status {
            Status::Optimal => "optimal",
            Status::AlmostOptimal => "almost-optimal",
            Status::Infeasible => "infeasible",
            Status::AlmostInfeasible => "almost-infeasible",
            Status::Unbounded => "unbounded",
            Status::AlmostUnbounded => "almost-unbounded",
            Status::MaxIterations => "max-iterations",
            Status::MaxTime => "max-time",
            Status::NumericalError => "numerical-error",
            Status::InsufficientProgress => "insufficient-progress",
            Status::SetupError => "setup-error",
        }
    }

    /// The status spelled `s` by [`name`].
    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| name(*x) == s)
    }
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

/// The columns of `postures.parquet` (and of `samples.parquet`), written by ingest and import,
/// read by PCA, grasps, the sweep and the page; the joint angles are [`joint_column`]s.
pub mod postures {
    /// `trial` or `object` (the per-object mean).
    pub const LEVEL: &str = "level";
    pub const SUBJECT: &str = "subject";
    pub const OBJECT: &str = "object";
    pub const TRIAL: &str = "trial";
    pub const N_TRIALS: &str = "n_trials";
    pub const N_SAMPLES: &str = "n_samples";
    /// s.
    pub const T_START: &str = "t_start_s";
    /// s.
    pub const T_END: &str = "t_end_s";
    /// A sample's time, s (`samples.parquet`).
    pub const T: &str = "t_s";
    /// `group_<column>`: a trial's value of one of the dataset's `columns.groups`.
    pub const GROUP_PREFIX: &str = "group_";
}

/// The columns of `synergies.parquet` (written by PCA and import, read by the sweep and the
/// page) and of `variance.parquet` (written by PCA, read by the page).
pub mod synergies {
    pub const JOINT: &str = "joint";
    /// rad.
    pub const MEAN: &str = "mean_rad";
    /// Synergy k (0-based) as a column and as a name: `S{k+1}`.
    pub fn synergy(k: usize) -> String {
        format!("S{}", k + 1)
    }
    pub const SYNERGY: &str = "synergy";
    pub const COMPONENT: &str = "component";
    /// rad².
    pub const VARIANCE: &str = "variance_rad2";
    /// rad.
    pub const STD: &str = "std_rad";
    pub const EXPLAINED: &str = "explained_fraction";
    pub const CUMULATIVE: &str = "cumulative_fraction";
    pub const N_POSTURES: &str = "n_postures";
    /// The recordings column the postures were grouped by (`*_by_group.parquet`).
    pub const GROUP_BY: &str = "group_by";
    /// That column's value for the group.
    pub const GROUP: &str = "group";
}

/// The columns of `grasps.parquet`, written by the grasps stage and read back by
/// `grasps::read_grasps` (for the page).
pub mod grasps {
    const XYZ: [&str; 3] = ["x", "y", "z"];
    /// Contact point, axis `a` (0 = x), mm, hand base frame.
    pub fn point(a: usize) -> String {
        format!("point_{}_mm", XYZ[a])
    }
    /// Contact normal (the contact frame's z, into the object), axis `a`.
    pub fn normal(a: usize) -> String {
        format!("normal_{}", XYZ[a])
    }
    /// Object centre, axis `a`, mm.
    pub fn center(a: usize) -> String {
        format!("center_{}_mm", XYZ[a])
    }
    pub const OBJECT: &str = "object";
    pub const CONTACT: &str = "contact";
    pub const LIMB: &str = "limb";
    pub const MODEL: &str = "model";
    pub const MU: &str = "mu";
    /// mm.
    pub const MU_TORSION: &str = "mu_torsion_mm";
    /// rank G, c, h, e, p of the grasp, in this order.
    pub const COUNTS: [&str; 5] = ["rank_g", "c", "h", "e", "p"];
    pub const STATUS: &str = "status";
}

/// The columns of `forces.parquet`, written by the sweep stage and read back by
/// `forces::read_forces` (for the page's grasp drawings).
pub mod forces {
    const XYZ: [&str; 3] = ["x", "y", "z"];
    /// `psi_f`, `psi_tau` or `psi_eta`: the cost minimised.
    pub const COST: &str = "cost";
    pub const STATUS: &str = "status";
    /// The optimal Ψ: N for Ψ_f, N·mm for Ψ_τ and Ψ_η; null unless solved.
    pub const VALUE: &str = "value";
    /// The contact's force components in its frame C_i (tangent x, tangent y, normal: N;
    /// normal moment: N·mm), null where its model has no such component or nothing was solved.
    pub const COMPONENTS: [&str; 4] = ["f_tx_N", "f_ty_N", "f_n_N", "m_n_Nmm"];
    /// The force on the object, axis `a` (0 = x), palm frame, N.
    pub fn force(a: usize) -> String {
        format!("force_{}_N", XYZ[a])
    }
}

/// The columns of the synergy analysis' tables (`reconstruction.parquet`,
/// `similarity.parquet`, `bootstrap.parquet`), written by `synergy-analysis` and read by the
/// page; with `synergies::GROUP`, `SYNERGY`, `COMPONENT`, `N_POSTURES`.
pub mod analysis {
    /// `pooled` (every posture) or `group` (one value of the grouping column).
    pub const SCOPE: &str = "scope";
    pub const POOLED: &str = "pooled";
    pub const GROUP: &str = "group";
    /// `in-sample`, `leave-one-trial-out` or `leave-one-subject-out`.
    pub const VALIDATION: &str = "validation";
    pub const IN_SAMPLE: &str = "in-sample";
    pub const LOTO: &str = "leave-one-trial-out";
    pub const LOSO: &str = "leave-one-subject-out";
    /// Number of synergies (reconstruction), or of the first synergies spanning a subspace
    /// (similarity).
    pub const K: &str = "k";
    /// rad.
    pub const RMS: &str = "rms_error_rad";
    /// rad.
    pub const WORST: &str = "worst_error_rad";
    pub const N_FOLDS: &str = "n_folds";
    /// rad: the RMS error a reader accepts (the stage's `threshold_deg`).
    pub const THRESHOLD: &str = "threshold_rad";
    /// The two synergy sets compared: `pooled`, `<column>=<value>`, `compare:<folder>`.
    pub const A: &str = "a";
    pub const B: &str = "b";
    pub const COMPARE_PREFIX: &str = "compare:";
    /// The synergy of `b` matched to `a`'s.
    pub const MATCH: &str = "b_match";
    pub const ABS_COSINE: &str = "abs_cosine";
    /// rad: the largest principal angle between the first-k subspaces.
    pub const PRINCIPAL_ANGLE: &str = "principal_angle_rad";
    /// Mean cos² of the principal angles of the first-k subspaces, in [0, 1].
    pub const OVERLAP: &str = "subspace_overlap";
    /// `explained_fraction` or a joint's name (its loading).
    pub const QUANTITY: &str = "quantity";
    pub const ESTIMATE: &str = "estimate";
    pub const CI_LOW: &str = "ci_low";
    pub const CI_HIGH: &str = "ci_high";
    pub const CONFIDENCE: &str = "confidence";
    pub const N_RESAMPLES: &str = "n_resamples";
    pub const N_FAILED: &str = "n_failed";
}
