//! `pgo/rustc-wrapper`, through which cargo runs rustc (`.cargo/config.toml`): the profile is
//! given to optimised crates of release builds only, by its absolute path, where the rustc's
//! LLVM is the profile's; every argument reaches rustc unchanged; `HANDSYN_PGO` switches it
//! off or to an instrumented build. A stand-in rustc records the arguments it gets.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// A stand-in for rustc in `dir` that answers `-vV` with LLVM `llvm` and otherwise writes its
/// arguments, one per line, to `dir/args`.
fn fake_rustc(dir: &Path, llvm: &str) -> PathBuf {
    let path = dir.join("rustc");
    let script = format!(
        "#!/bin/sh\nif [ \"$1\" = -vV ]; then echo 'rustc 0.0.0'; echo 'LLVM version: {llvm}'; exit 0; fi\n\
         : > '{args}'\nfor a in \"$@\"; do echo \"$a\" >> '{args}'; done\n",
        args = dir.join("args").display()
    );
    std::fs::write(&path, script).unwrap();
    Command::new("chmod").arg("+x").arg(&path).status().unwrap();
    path
}

/// The arguments the stand-in rustc received when the wrapper ran with `args` and, where
/// given, `HANDSYN_PGO=pgo`.
fn passed(rustc: &Path, args: &[&str], pgo: Option<&str>) -> Vec<String> {
    let mut cmd = Command::new("sh");
    cmd.arg(common::root().join("pgo/rustc-wrapper")).arg(rustc).args(args);
    cmd.env_remove("HANDSYN_PGO");
    if let Some(v) = pgo {
        cmd.env("HANDSYN_PGO", v);
    }
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(rustc.parent().unwrap().join("args")).unwrap();
    text.lines().map(str::to_string).collect()
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn the_profile_reaches_optimised_release_crates_only_with_their_arguments_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let llvm = std::fs::read_to_string(common::root().join("pgo/llvm-version")).unwrap();
    let rustc = fake_rustc(dir.path(), &format!("{}.1.2", llvm.trim()));
    let profile = common::root().join("pgo/handsyn.profdata");
    assert!(profile.is_file(), "the committed profile {} is missing", profile.display());
    let use_flags = [
        format!("-Cprofile-use={}", profile.canonicalize().unwrap().display()),
        "-Cllvm-args=-no-pgo-warn-mismatch".to_string(),
    ];
    // the profile is made on x86-64 Linux and read only there
    let here = Command::new("uname").args(["-s", "-m"]).output().unwrap();
    let on_its_platform = String::from_utf8_lossy(&here.stdout).trim() == "Linux x86_64";

    let release = ["--crate-name", "handsyn", "src/lib.rs", "-C", "opt-level=3", "-C", "embed-bitcode=no"];
    let mut expected = strings(&release);
    if on_its_platform {
        expected.extend(use_flags);
    }
    assert_eq!(passed(&rustc, &release, None), expected);

    // the dev profile builds dependencies at opt-level 3 with debug assertions: no profile
    let dev_dependency = ["--crate-name", "nalgebra", "-C", "opt-level=3", "-C", "debug-assertions=on"];
    assert_eq!(passed(&rustc, &dev_dependency, None), strings(&dev_dependency));
    // our own crate in the dev profile, and release crates built unoptimised (clap_builder)
    let unoptimised = ["--crate-name", "handsyn", "-C", "opt-level=1", "-C", "debug-assertions=on"];
    assert_eq!(passed(&rustc, &unoptimised, None), strings(&unoptimised));
    let opt0 = ["--crate-name", "clap_builder", "-C", "opt-level=0"];
    assert_eq!(passed(&rustc, &opt0, None), strings(&opt0));
    // cargo's queries of the target pass through untouched
    let query = ["-", "--crate-name", "___", "--print=file-names", "--crate-type", "bin"];
    assert_eq!(passed(&rustc, &query, None), strings(&query));

    // switched off, or instrumented for `pgo/refresh`
    assert_eq!(passed(&rustc, &release, Some("off")), strings(&release));
    let mut generate = strings(&release);
    generate.push("-Cprofile-generate=/tmp/counts".to_string());
    assert_eq!(passed(&rustc, &release, Some("generate:/tmp/counts")), generate);
    assert_eq!(passed(&rustc, &dev_dependency, Some("generate:/tmp/counts")), strings(&dev_dependency));

    // a rustc of another LLVM may not read the profile: built without it
    let other_dir = dir.path().join("other-llvm");
    std::fs::create_dir(&other_dir).unwrap();
    let other = fake_rustc(&other_dir, "99.0.0");
    assert_eq!(passed(&other, &release, None), strings(&release));
}
