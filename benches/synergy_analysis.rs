//! Synergy-analysis benchmark: the West & Hogan recordings (140 trials, 165,174 samples,
//! 7 subjects; ../shared) through the stages of #18 as pipelines/west-hogan.toml sets them —
//! ingest resampling every trial to 100 postures, PCA pooled and per subject, and the synergy
//! analysis (reconstruction in sample and cross-validated, similarity to each other and to
//! Santello's published matrix, 1,000 bootstrap resamples) — each stage timed on its own by
//! forcing it alone. Target: each new stage under 5 s on 2 cores.
//!
//! Run: `cargo bench --bench synergy_analysis`

use std::time::Instant;

use handsyn::pipeline::{run, Pipeline, RunOptions, StageKind};

fn main() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if !root.join("../shared/datasets/west-hogan-r2g/recordings.csv").is_file() {
        eprintln!("needs ../shared/datasets/west-hogan-r2g beside the repository");
        std::process::exit(2);
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"bench\"\ndataset = \"{}\"\nreports = \"r\"\n\
             [[stage]]\nname = \"ingest\"\nposture = {{ rule = \"resample\", samples = 100 }}\n\
             [[stage]]\nname = \"pca\"\ngroup_by = \"subject\"\n\
             [[stage]]\nname = \"synergy-analysis\"\nbootstrap = 1000\ncompare = \"{}\"\n",
            root.join("datasets/west-hogan-r2g").display(),
            root.join("../shared/reference/santello-synergies").display()
        ),
    )
    .unwrap();
    let pipeline = Pipeline::load(&p).unwrap();
    let first = Instant::now();
    run(&pipeline, &RunOptions::default(), &mut |_, _| {}).unwrap();
    println!("all three stages, first run: {:.2} s", first.elapsed().as_secs_f64());
    for kind in [StageKind::Ingest, StageKind::Pca, StageKind::SynergyAnalysis] {
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let options = RunOptions { force: Some(vec![kind]), ..RunOptions::default() };
            let t = Instant::now();
            let report = run(&pipeline, &options, &mut |_, _| {}).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            assert!(report.stages.iter().any(|s| s.stage == kind));
        }
        println!("{:<17} {best:.3} s (best of 3, forced alone; {} threads)", kind.name(), rayon::current_num_threads());
    }
}
