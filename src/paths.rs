//! Paths and input files: lexical joins, and reading what a user names (regular files only,
//! bounded in size and line length, TOML parsed with the file named in every error).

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

/// Largest text file handsyn reads whole (configuration, synergy CSVs): 64 MiB.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// Opens `path` for reading, refusing what is not a regular file: a device (`/dev/zero`), a
/// FIFO or a folder would never end, or never start.
pub fn open_regular(path: &Path) -> crate::Result<std::fs::File> {
    let file = std::fs::File::open(path).map_err(|e| crate::Error::io(path, "cannot open", e))?;
    let meta = file
        .metadata()
        .map_err(|e| crate::Error::io(path, "cannot read", e))?;
    if !meta.is_file() {
        return Err(crate::Error::NotAFile {
            path: path.to_path_buf(),
            message: "is not a regular file (a device, a pipe or a folder): handsyn reads only files".into(),
        });
    }
    Ok(file)
}

/// A regular file's text, refused past [`MAX_TEXT_BYTES`] or when not UTF-8.
pub fn read_text(path: &Path) -> crate::Result<String> {
    use std::io::Read;
    let file = open_regular(path)?;
    let mut text = String::new();
    let n = file
        .take(MAX_TEXT_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| crate::Error::io(path, "cannot read", e))?;
    if n as u64 > MAX_TEXT_BYTES {
        return Err(crate::Error::NotAFile {
            path: path.to_path_buf(),
            message: format!("is larger than {} MiB: not a configuration file", MAX_TEXT_BYTES >> 20),
        });
    }
    Ok(text)
}

/// A reader that refuses a line longer than `max` bytes (a recording that is one endless
/// line, or binary data, would otherwise be buffered whole).
pub struct LineBounded<R> {
    inner: R,
    max: usize,
    run: usize,
}

impl<R> LineBounded<R> {
    pub fn new(inner: R, max: usize) -> Self {
        LineBounded { inner, max, run: 0 }
    }
}

impl<R: std::io::Read> std::io::Read for LineBounded<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let mut pieces = buf[..n].split(|&b| b == b'\n');
        // the first piece continues the line of the last buffer; every later one starts anew
        if let Some(first) = pieces.next() {
            self.run += first.len();
            let mut longest = self.run;
            for p in pieces {
                longest = longest.max(self.run);
                self.run = p.len();
            }
            if longest.max(self.run) > self.max {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("a line longer than {} bytes: not a text recording", self.max),
                ));
            }
        }
        Ok(n)
    }
}

/// Reads and parses a TOML file into `T`, with the file named in every error.
pub(crate) fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> crate::Result<T> {
    let text = read_text(path)?;
    toml::from_str(&text).map_err(|source| crate::Error::Toml {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn read_all(text: &[u8], max: usize, chunk: usize) -> std::io::Result<usize> {
        // a reader that hands out `chunk` bytes at a time, so that lines span buffers
        struct Chunks<'a>(&'a [u8], usize);
        impl Read for Chunks<'_> {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                let n = self.1.min(buf.len()).min(self.0.len());
                buf[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let mut out = Vec::new();
        LineBounded::new(Chunks(text, chunk), max).read_to_end(&mut out)
    }

    #[test]
    fn lines_up_to_the_bound_pass_and_a_longer_one_is_refused_wherever_the_buffers_cut_it() {
        let ok = b"abcd\nefgh\nij\n";
        let long = b"abcd\nefghi\nij\n";
        for chunk in 1..=16 {
            assert_eq!(read_all(ok, 4, chunk).unwrap(), ok.len(), "chunk {chunk}");
            assert!(read_all(long, 4, chunk).is_err(), "chunk {chunk}");
        }
        assert!(read_all(&[0u8; 100], 64, 7).is_err(), "no newline at all");
    }
}
