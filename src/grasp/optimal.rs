//! Gabiccini's grasp-force optimization over the active internal forces of a synergy subset
//! (SPEC §6, G-34): f = E_s y in the cones, f_n ≥ f_min, zero load; minimize Ψ_f, Ψ_τ or Ψ_η.

use nalgebra::DMatrix as Mat;

use super::matrices::{DerivedMotions, GraspMatrices, SynergySubspace};
use crate::force::{ConeProgram, ContactCone, ForceProblem, ForceSolution, Objective, Solver, SolverSettings, Status};

/// Gabiccini's costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cost {
    /// Ψ_f = ‖f‖₂ (N).
    Force,
    /// Ψ_τ = ‖τ‖₂, τ = Jᵀ f (N·mm).
    Torque,
    /// Ψ_η = ‖η‖₂, η = Sᵀ Jᵀ f (N·mm per unit synergy).
    SynergyTorque,
}

impl Cost {
    pub const ALL: [Cost; 3] = [Cost::Force, Cost::Torque, Cost::SynergyTorque];
    pub fn as_str(self) -> &'static str {
        match self {
            Cost::Force => "psi_f",
            Cost::Torque => "psi_tau",
            Cost::SynergyTorque => "psi_eta",
        }
    }
    /// The cost [`Cost::as_str`] spells `name`.
    pub fn parse(name: &str) -> Option<Cost> {
        Cost::ALL.into_iter().find(|c| c.as_str() == name)
    }
    /// Its symbol, as the papers write it.
    pub fn symbol(self) -> &'static str {
        match self {
            Cost::Force => "Ψ_f",
            Cost::Torque => "Ψ_τ",
            Cost::SynergyTorque => "Ψ_η",
        }
    }
}

/// An optimum of one cost, with everything SPEC §6 asks to return.
#[derive(Debug, Clone)]
pub struct SynergyOptimum {
    pub cost: Cost,
    pub status: Status,
    pub iterations: u32,
    /// The backend whose answer this is.
    pub backend: Solver,
    /// Optimal Ψ (None unless solved).
    pub value: Option<f64>,
    /// f = E_s y (N), y, τ = Jᵀ f (N·mm), η = Sᵀ τ, and the motions δf = f implies (SPEC §4).
    pub f: Option<Vec<f64>>,
    pub y: Option<Vec<f64>>,
    pub tau: Option<Vec<f64>>,
    pub eta: Option<Vec<f64>>,
    pub motions: Option<DerivedMotions>,
}

/// The optimum of `cost` alone (value, f, y, status): f = E_s y (`e_s`, c × e_s) with every
/// contact in its cone and every f_n ≥ `f_min` (N); `s` is the subset's synergy matrix (n × s).
pub fn optimal_cost(
    m: &GraspMatrices,
    s: &Mat<f64>,
    e_s: &Mat<f64>,
    cones: &[ContactCone],
    cost: Cost,
    f_min: f64,
    settings: &SolverSettings,
) -> ForceSolution {
    optimal_costs(m, &[(s, e_s)], cones, cost, f_min, settings)
        .pop()
        .expect("one optimum per subset")
}

/// [`optimal_cost`] for each subset (S, E_s) of one grasp, every answer exactly what it gives
/// alone; same-shaped programs run in lockstep ([`ForceProblem::solve_many`]).
pub fn optimal_costs(
    m: &GraspMatrices,
    subsets: &[(&Mat<f64>, &Mat<f64>)],
    cones: &[ContactCone],
    cost: Cost,
    f_min: f64,
    settings: &SolverSettings,
) -> Vec<ForceSolution> {
    let wanted = vec![vec![cost]; subsets.len()];
    optimal_costs_of(m, subsets, &wanted, cones, f_min, settings)
        .into_iter()
        .map(|mut costs| costs.pop().expect("the one cost asked").1)
        .collect()
}

/// Each subset's optimum of each cost in `wanted[i]`, answered in [`Cost::ALL`]'s order, every
/// answer exactly what [`optimal_cost`] gives alone: one solve call per cost over the subsets that
/// want it (same-shaped programs in lockstep), and a subset's programs sharing the rows every
/// cost has (its cones and f_n ≥ f_min), formed once.
pub fn optimal_costs_of(
    m: &GraspMatrices,
    subsets: &[(&Mat<f64>, &Mat<f64>)],
    wanted: &[Vec<Cost>],
    cones: &[ContactCone],
    f_min: f64,
    settings: &SolverSettings,
) -> Vec<Vec<(Cost, ForceSolution)>> {
    let c = m.c();
    // Ψ_f's weight (I) and Ψ_τ's (Jᵀ) are the grasp's, formed once; Ψ_η's (Sᵀ Jᵀ) the subset's
    let jt = m.j.transpose();
    let synergy: Vec<Option<Objective>> = subsets
        .iter()
        .zip(wanted)
        .map(|(&(s, _), w)| w.contains(&Cost::SynergyTorque).then(|| Objective::Norm(s.transpose() * &jt)))
        .collect();
    let force = Objective::Norm(Mat::identity(c, c));
    let torque = Objective::Norm(jt);
    let objective = |i: usize, cost: Cost| match cost {
        Cost::Force => &force,
        Cost::Torque => &torque,
        Cost::SynergyTorque => synergy[i].as_ref().expect("Ψ_η's weight where it is wanted"),
    };
    let problems: Vec<ForceProblem> = subsets
        .iter()
        .map(|&(_, e_s)| ForceProblem {
            cones: cones.to_vec(),
            f0: vec![0.0; c],
            basis: e_s.clone(),
            f_min: Some(f_min),
            bounds: None,
            joints: None,
        })
        .collect();
    // each subset's programs, in the order of its `wanted`, taken out cost by cost below
    let mut programs: Vec<Vec<Option<ConeProgram>>> = (0..subsets.len())
        .map(|i| {
            let objectives: Vec<&Objective> = wanted[i].iter().map(|&cost| objective(i, cost)).collect();
            problems[i].programs(&objectives).into_iter().map(Some).collect()
        })
        .collect();
    let mut out: Vec<Vec<(Cost, ForceSolution)>> = vec![Vec::new(); subsets.len()];
    for cost in Cost::ALL {
        let who: Vec<usize> = (0..subsets.len()).filter(|&i| wanted[i].contains(&cost)).collect();
        if who.is_empty() {
            continue;
        }
        let progs: Vec<ConeProgram> = who
            .iter()
            .map(|&i| {
                let k = wanted[i].iter().position(|&c| c == cost).expect("`who` wants the cost");
                programs[i][k].take().expect("each cost's program taken once")
            })
            .collect();
        let items: Vec<(&ForceProblem, &Objective)> =
            who.iter().map(|&i| (&problems[i], objective(i, cost))).collect();
        for (&i, sol) in who.iter().zip(ForceProblem::solve_programs(&items, &progs, settings)) {
            out[i].push((cost, sol));
        }
    }
    out
}

/// Minimizes `cost` over f = E_s y with every contact in its cone and every f_n ≥ `f_min` (N),
/// with the torques and motions that optimum implies.
pub fn optimal_grasp_force(
    m: &GraspMatrices,
    sub: &SynergySubspace,
    cones: &[ContactCone],
    cost: Cost,
    f_min: f64,
    settings: &SolverSettings,
) -> SynergyOptimum {
    let c = m.c();
    let sol = optimal_cost(m, &sub.s, &sub.e_s, cones, cost, f_min, settings);
    let mut out = SynergyOptimum {
        cost,
        status: sol.status,
        iterations: sol.iterations,
        backend: sol.backend,
        value: sol.objective,
        f: None,
        y: None,
        tau: None,
        eta: None,
        motions: None,
    };
    if let (Some(f), Some(y)) = (sol.f, sol.z) {
        let fm = Mat::from_fn(c, 1, |i, _| f[i]);
        let tau = m.j.transpose() * &fm;
        let eta = sub.s.transpose() * &tau;
        out.tau = Some((0..tau.nrows()).map(|i| tau[(i, 0)]).collect());
        out.eta = Some((0..eta.nrows()).map(|i| eta[(i, 0)]).collect());
        out.motions = Some(m.derived_motions(sub, &y));
        out.f = Some(f);
        out.y = Some(y);
    }
    out
}
