//! Path helpers.

use std::path::{Component, Path, PathBuf};

/// `base/rel`, with `.` and `name/..` removed lexically (no file-system access), so that
/// messages show `datasets/hands/x.toml` rather than `datasets/foo/../hands/x.toml`.
/// Leading `..` that cannot be resolved lexically are kept.
pub fn join_normalized(base: &Path, rel: &Path) -> PathBuf {
    let joined = base.join(rel);
    let mut out: Vec<Component> = Vec::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) | Some(Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}
