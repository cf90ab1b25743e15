//! The page's plots as files: each rendered once as `plots/<stem>.svg` and `.png`; and the
//! report stage's error about its own tables and plots (a bug, not bad input).

use std::sync::mpsc;
use std::thread;

use crate::report::plots::{draw, encode_png, Plot, Raster, RenderError};

/// An error of the report stage about a table's column or a plot: the tables are this
/// version's own outputs (the fingerprint says so), so it is a bug, not bad input.
pub(super) fn bad(what: &str, e: impl Into<crate::Cause>) -> crate::Error {
    crate::Error::internal(format!("stage report: {what}"), e)
}

/// A file of the report: its path relative to the reports folder, and its bytes.
pub type ReportFile = (String, Vec<u8>);

/// PNGs encoded so far: (their place among the files, the bytes or what went wrong).
type Encoded = Vec<(usize, Result<Vec<u8>, RenderError>)>;

/// The plots rendered so far. Each PNG is compressed on a second thread while the page draws
/// the next plots (the compression was a third of the report stage's time); a few pixel
/// buffers wait at most, so memory stays that of a few plots.
pub(super) struct Figures {
    files: Vec<ReportFile>,
    to_encoder: mpsc::SyncSender<(usize, Raster)>,
    encoders: Vec<thread::JoinHandle<Encoded>>,
}

/// Threads compressing PNGs: two, so that the last plots' compression, which the page waits
/// for, is shared (each PNG's bytes are its own, whichever thread makes them).
const ENCODERS: usize = 2;

impl Figures {
    pub(super) fn new() -> crate::Result<Figures> {
        let (tx, rx) = mpsc::sync_channel::<(usize, Raster)>(2);
        let rx = std::sync::Arc::new(std::sync::Mutex::new(rx));
        let mut encoders = Vec::with_capacity(ENCODERS);
        for _ in 0..ENCODERS {
            let rx = std::sync::Arc::clone(&rx);
            let encoder = thread::Builder::new()
                .name("png".into())
                .spawn(move || {
                    let mut done = Vec::new();
                    // the lock is held only to take the next raster
                    while let Some((slot, r)) = rx.lock().ok().and_then(|rx| rx.recv().ok()) {
                        done.push((slot, encode_png(&r)));
                    }
                    done
                })
                .map_err(|e| crate::Error::data("stage report: starting a PNG encoder's thread", crate::Cause::value(e)))?;
            encoders.push(encoder);
        }
        Ok(Figures { files: Vec::new(), to_encoder: tx, encoders })
    }

    /// Renders `plot` as plots/<stem>.svg and .png; returns the SVG's relative path.
    pub(super) fn add(&mut self, stem: &str, plot: &impl Plot) -> crate::Result<String> {
        let rel = format!("plots/{stem}.svg");
        if self.files.iter().any(|(r, _)| *r == rel) {
            return Err(bad(stem, "two plots of this page would share one file name"));
        }
        let (svg, raster) = draw(plot).map_err(|e| bad(stem, crate::Cause::value(e)))?;
        self.files.push((rel.clone(), svg.into_bytes()));
        let slot = self.files.len();
        self.files.push((format!("plots/{stem}.png"), Vec::new()));
        if self.to_encoder.send((slot, raster)).is_err() {
            return Err(bad(stem, "the PNG encoder has stopped"));
        }
        Ok(rel)
    }

    /// Every file rendered, in the order added, once the last PNG is encoded.
    pub(super) fn finish(self) -> crate::Result<Vec<ReportFile>> {
        let Figures { mut files, to_encoder, encoders } = self;
        // the encoders end when the channel closes
        drop(to_encoder);
        for encoder in encoders {
            let encoded = encoder
                .join()
                .map_err(|_| bad("PNG", "a PNG encoder stopped before the last plot"))?;
            for (slot, png) in encoded {
                let path = &files[slot].0;
                files[slot].1 = png.map_err(|e| bad(path, crate::Cause::value(e)))?;
            }
        }
        Ok(files)
    }
}
