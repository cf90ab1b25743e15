//! How the report page names things: a file stem per object (distinct even where names
//! differ only in characters a file name cannot hold), HTML escaping, stiffness-point labels.

/// A file name from an object name: letters, digits, `-` and `_` kept, anything else `_`.
pub(super) fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// One file stem per object, all distinct: [`file_stem`], and where two objects would share
/// one (`a.b` and `a_b`, `ä` and `ö`) each of them gets the first 8 hex digits of its name's
/// SHA-256 appended, so that every object keeps a plot of its own.
pub(super) fn object_stems(objects: &[String]) -> Vec<String> {
    use sha2::Digest;
    let stems: Vec<String> = objects.iter().map(|o| file_stem(o)).collect();
    stems
        .iter()
        .zip(objects)
        .map(|(stem, o)| {
            if stems.iter().filter(|s| *s == stem).count() == 1 {
                stem.clone()
            } else {
                let h = sha2::Sha256::digest(o.as_bytes());
                format!("{stem}-{}", h[..4].iter().map(|b| format!("{b:02x}")).collect::<String>())
            }
        })
        .collect()
}

pub(super) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One stiffness point's label.
pub(super) fn point_label(k_ss: f64, k_stru: f64) -> String {
    format!("k_ss = {k_ss} N·mm/rad, k_stru = {k_stru} N/mm")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_whose_names_sanitise_alike_get_distinct_stems_and_the_others_keep_theirs() {
        let objects: Vec<String> = ["a.b", "a_b", "ä", "ö", "mug"].iter().map(|s| s.to_string()).collect();
        let stems = object_stems(&objects);
        assert_eq!(stems[4], "mug");
        let distinct: std::collections::BTreeSet<&String> = stems.iter().collect();
        assert_eq!(distinct.len(), 5, "{stems:?}");
        for (stem, o) in stems.iter().zip(&objects).take(4) {
            assert!(stem.starts_with(&file_stem(o)), "{stem} from {o}");
            assert!(stem.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'));
        }
    }
}
