//! `handsyn check`: what can be known about a dataset without running a stage. Every file
//! parses and agrees (dataset, hand, profile, layouts, the recordings' headers — the same
//! readers as ingest, so the same errors), then one pass over the recordings looks at every
//! channel, used by the profile or not, and every joint angle against the hand's limits.
//!
//! Findings, each with a count and its worst sample (file, line, trial, value):
//! - `beyond-limits`: a joint angle (rad, on every sample) outside the hand's limits;
//! - `units`: values that look like degrees where radians are declared, or the reverse;
//! - `spike`: a sample more than [`SPIKE_JUMP_RAD`] from both neighbours, which agree (and
//!   each of the first [`SPIKES_LISTED`] per channel as a `spike-sample` note);
//! - `spikes-dropped`: under `drop_spikes = true`, the rows ingest drops (a spike on a channel
//!   the profile reads), which are then not held against the hand's limits;
//! - `constant-channel`, `duplicate-channel`: a dead sensor, a column written twice;
//! - `unused-channel`: a channel the profile does not read (its range is shown), a warning
//!   when no joint could take such a value;
//! - `short-trial`: a trial shorter than the final-window rule's window;
//! - `degenerate`: fewer independent postures than joints;
//! - `layout-without-trials`: an object of objects.toml the recordings never show;
//!   `layout-default`: an object of the recordings objects.toml does not name.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::path::PathBuf;

use nalgebra::DMatrix as Mat;

use super::config::{Dataset, PostureRule};
use super::ingest::ingest;
use super::calibration::{apply, Calibrator};
use super::recording::{spike, FileLayout, SPIKE_JUMP_RAD};
use super::rows::open;
use super::trials::Ingested;
use super::profile::OnLimit;
use crate::error::Result;

/// Spikes listed one by one per channel (as `spike-sample` notes) after the first of them.
pub const SPIKES_LISTED: usize = 20;

/// Largest angle, rad (about 155°), that any joint of a human hand reaches.
pub const PLAUSIBLE_JOINT_RAD: f64 = 2.7;

/// Share of a channel's samples beyond a full turn (2π rad) above which its values are taken
/// for degrees: a degrees file has most of its flexions there, a radians file only glitches.
const DEGREES_SHARE: f64 = 0.25;

/// How bad a finding is: errors make `check` (and `status`) exit non-zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Error,
    Warning,
    Note,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Note => "note",
        }
    }
}

/// Where a finding's worst sample is.
#[derive(Debug, Clone, PartialEq)]
pub struct Location {
    pub path: PathBuf,
    pub line: u64,
    pub subject: Option<String>,
    pub object: String,
    pub trial: String,
    /// The sample's value, in the unit the finding states.
    pub value: f64,
}

impl Location {
    /// "(subject S1, object cup, trial 2)" or "(object cup, trial 2)".
    pub fn trial_label(&self) -> String {
        match &self.subject {
            Some(s) => format!("(subject {s}, object {}, trial {})", self.object, self.trial),
            None => format!("(object {}, trial {})", self.object, self.trial),
        }
    }
}

/// One thing `check` found.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub severity: Severity,
    /// `beyond-limits`, `units`, `spike`, … (module doc).
    pub kind: &'static str,
    /// The channel or joint it is about, if one.
    pub subject: Option<String>,
    /// Samples (or trials, or channels) concerned.
    pub count: u64,
    pub worst: Option<Location>,
    pub message: String,
}

/// One recording channel over the whole dataset, in the dataset's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub name: String,
    /// The joints whose map reads it.
    pub joints: Vec<String>,
    pub samples: u64,
    pub min: f64,
    pub max: f64,
    /// Cells that are not numbers (unused channels only; a used one is an error).
    pub not_numeric: u64,
}

/// What `check` saw and found.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    pub dataset: String,
    pub units: &'static str,
    pub files: usize,
    pub rows: u64,
    pub trials: usize,
    pub objects: usize,
    pub subjects: usize,
    pub channels: Vec<Channel>,
    pub findings: Vec<Finding>,
}

impl CheckReport {
    pub fn errors(&self) -> usize {
        self.findings
            .iter()
            .filter(|f| f.severity == Severity::Error)
            .count()
    }
}

/// Per-channel running state.
struct ChannelScan {
    col: usize,
    channel: Channel,
    beyond_turn: u64,
    min_at: Option<Location>,
    max_at: Option<Location>,
    /// The last two samples of the current trial run: (value, line).
    prev: [Option<(f64, u64)>; 2],
    spikes: u64,
    worst_spike: Option<(f64, Location)>,
    /// The first [`SPIKES_LISTED`] spikes.
    spike_samples: Vec<Location>,
}

/// Per-joint count of samples outside the hand's limits, with the worst.
#[derive(Default)]
struct Beyond {
    count: u64,
    worst: Option<(f64, Location)>,
}

fn keep_worst(slot: &mut Option<(f64, Location)>, how_bad: f64, at: impl FnOnce() -> Location) {
    if slot.as_ref().is_none_or(|(w, _)| how_bad > *w) {
        *slot = Some((how_bad, at()));
    }
}

/// Checks `dataset` (already loaded: its files parse and agree). An `Err` is a file that
/// cannot be read as the run would read it; everything else is a finding. `ingested`: the
/// dataset's ingest when the caller has it (the ingest stage), so that the postures are not
/// read a second time; without it, check ingests for the degeneracy test.
pub fn check(dataset: &Dataset, ingested: Option<&Ingested>) -> Result<CheckReport> {
    let hand = &dataset.hand;
    let joints: Vec<&crate::hand::DhJoint> = hand.joints().collect();
    let mut findings = Vec::new();
    // under drop_spikes, the rows ingest drops are not held against the hand's limits
    let own_ingest = match ingested {
        None if dataset.drop_spikes => ingest(dataset, &mut |_| {}).ok(),
        _ => None,
    };
    let ingested = ingested.or(own_ingest.as_ref());
    let dropped: HashSet<(usize, u64)> = ingested.map(|i| i.dropped.iter().copied().collect()).unwrap_or_default();
    let Scan { channels, beyond, trials, rows, twins, first_dropped } = scan(dataset, &joints, &dropped)?;
    if let Some(first) = first_dropped {
        findings.push(Finding {
            severity: Severity::Note,
            kind: "spikes-dropped",
            subject: None,
            count: dropped.len() as u64,
            worst: Some(first),
            message: format!("{} row(s) with a spike on a channel the profile reads dropped before the posture rule (drop_spikes = true in dataset.toml); the first is located here", dropped.len()),
        });
    }
    let severity = match dataset.profile.on_limit {
        OnLimit::Error => Severity::Error,
        OnLimit::Warn => Severity::Warning,
    };
    for (j, b) in beyond.into_iter().enumerate() {
        if b.count > 0 {
            let [lo, hi] = joints[j].limits;
            findings.push(Finding {
                severity,
                kind: "beyond-limits",
                subject: Some(joints[j].name.clone()),
                count: b.count,
                worst: b.worst.map(|w| w.1),
                message: format!("{} sample(s) of joint {} outside the hand's limits [{lo}, {hi}] rad", b.count, joints[j].name),
            });
        }
    }
    findings.extend(channel_findings(&channels, dataset));
    for (a, b) in twins {
        let (a, b) = (&channels[a].channel, &channels[b].channel);
        if a.min < a.max {
            findings.push(Finding {
                severity: Severity::Warning,
                kind: "duplicate-channel",
                subject: Some(b.name.clone()),
                count: a.samples,
                worst: None,
                message: format!("channels {} and {} are equal on every sample (one column written twice?)", a.name, b.name),
            });
        }
    }
    findings.extend(trial_findings(&trials, dataset));
    findings.extend(layout_findings(&trials, dataset));
    // (a dataset without recordings, for an `import` pipeline, has no postures to look at)
    if !dataset.recordings.is_empty() && findings.iter().all(|f| f.severity != Severity::Error) {
        let own;
        let ing = match ingested {
            Some(ing) => ing,
            None => {
                own = ingest(dataset, &mut |_| {})?;
                &own
            }
        };
        findings.extend(degenerate(ing));
    }
    findings.sort_by(|a, b| a.severity.cmp(&b.severity).then(a.kind.cmp(b.kind)).then(a.subject.cmp(&b.subject)));
    let objects: BTreeSet<&String> = trials.keys().map(|k| &k.1).collect();
    let subjects: BTreeSet<&String> = trials.keys().map(|k| &k.0).filter(|s| !s.is_empty()).collect();
    Ok(CheckReport {
        dataset: dataset.name.clone(),
        units: dataset.units.as_str(),
        files: dataset.recordings.len(),
        rows,
        trials: trials.len(),
        objects: objects.len(),
        subjects: subjects.len(),
        channels: channels.into_iter().map(|c| c.channel).collect(),
        findings,
    })
}

/// What one pass over the recordings saw.
struct Scan {
    channels: Vec<ChannelScan>,
    beyond: Vec<Beyond>,
    /// Per trial (subject, object, trial): samples, first and last time, first sample.
    trials: HashMap<(String, String, String), (u64, f64, f64, Location)>,
    rows: u64,
    /// Pairs of channels (indices into `channels`) equal on every row.
    twins: Vec<(usize, usize)>,
    /// The first row ingest drops as a spike.
    first_dropped: Option<Location>,
}

/// One pass over every recording: each channel's range, spikes and twins; each joint angle
/// (rad) against the hand's limits; each trial's length.
fn scan(dataset: &Dataset, joints: &[&crate::hand::DhJoint], dropped: &HashSet<(usize, u64)>) -> Result<Scan> {
    let to_rad = dataset.units.to_rad();
    let profile_to_rad = dataset.profile.units.to_rad();
    let mut channels: Vec<ChannelScan> = Vec::new();
    let mut beyond: Vec<Beyond> = (0..joints.len()).map(|_| Beyond::default()).collect();
    let mut trials: HashMap<(String, String, String), (u64, f64, f64, Location)> = HashMap::new();
    let mut n_rows = 0u64;
    // pairs of channels (indices into `channels`) equal on every row so far
    let mut twins: Option<Vec<(usize, usize)>> = None;
    let mut row_values: Vec<f64> = Vec::new();
    let mut first_dropped = None;
    for (file_idx, path) in dataset.recordings.iter().enumerate() {
        let (mut rows, layout, _) = open(dataset, file_idx, &dataset.hand.joint_names_owned())?;
        let keys: BTreeSet<usize> = [Some(layout.object_col), Some(layout.trial_col), layout.subject_col, layout.time_col]
            .into_iter()
            .flatten()
            .chain(layout.group_cols.iter().copied())
            .collect();
        let slots = channel_slots(&mut channels, &layout, &keys, joints);
        let twins = twins.get_or_insert_with(|| {
            let slots = &slots;
            (0..slots.len()).flat_map(|a| (a + 1..slots.len()).map(move |b| (slots[a], slots[b]))).collect()
        });
        row_values.resize(channels.len(), f64::NAN);
        let mut values = vec![0.0; layout.sensor_cols.len()];
        let mut last_key: Option<(String, String, String)> = None;
        // the calibration of every channel it names (the profile's and unused ones alike)
        let slot_names: Vec<&str> = slots.iter().map(|&i| layout.names[channels[i].col].as_str()).collect();
        let mut sensor_cal = dataset.calibration.as_ref().map(|c| Calibrator::new(c, layout.sensor_cols.iter().map(|&c| layout.names[c].as_str()).collect()));
        let mut channel_cal = dataset.calibration.as_ref().map(|c| Calibrator::new(c, slot_names));
        while rows.advance(path)? {
            n_rows += 1;
            let line = rows.line();
            let text = |c: Option<usize>| c.map(|c| String::from_utf8_lossy(&rows.text(c)).into_owned()).unwrap_or_default();
            let key = (text(layout.subject_col), text(Some(layout.object_col)), text(Some(layout.trial_col)));
            let at = |value: f64| Location {
                path: path.clone(),
                line,
                subject: (!key.0.is_empty()).then(|| key.0.clone()),
                object: key.1.clone(),
                trial: key.2.clone(),
                value,
            };
            let new_run = last_key.as_ref() != Some(&key);
            if new_run {
                last_key = Some(key.clone());
            }
            let t = match layout.time_col {
                Some(c) => rows.number(path, &layout, c)?,
                None => f64::NAN,
            };
            let e = trials.entry(key.clone()).or_insert_with(|| (0, t, t, at(t)));
            e.0 += 1;
            e.2 = t;
            for (v, &col) in values.iter_mut().zip(&layout.sensor_cols) {
                *v = rows.number(path, &layout, col)?;
            }
            let subject = layout.subject_col.map(|_| key.0.as_str());
            let calibration_error = |m: String| layout.error(path, line, layout.subject_col.map(|c| layout.names[c].as_str()), m);
            if let Some(cal) = sensor_cal.as_mut() {
                apply(&mut values, &cal.of(subject).map_err(calibration_error)?);
            }
            let channel_gains = match channel_cal.as_mut() {
                Some(cal) => Some(cal.of(subject).map_err(calibration_error)?),
                None => None,
            };
            for (k, &i) in slots.iter().enumerate() {
                let ch = &mut channels[i];
                if new_run {
                    ch.prev = [None, None];
                }
                row_values[i] = f64::NAN;
                let Some(mut v) = rows.try_number(ch.col) else {
                    ch.channel.not_numeric += 1;
                    continue;
                };
                if let Some(g) = &channel_gains {
                    v = g[k].0 * v + g[k].1;
                }
                row_values[i] = v;
                scan_value(ch, v, to_rad, line, &at);
            }
            twins.retain(|&(a, b)| row_values[a] == row_values[b]);
            if dropped.contains(&(file_idx, line)) {
                first_dropped.get_or_insert_with(|| at(f64::NAN));
                continue;
            }
            for (j, r) in layout.resolved.iter().enumerate() {
                let q = r.angle(&values) * profile_to_rad;
                let [lo, hi] = joints[j].limits;
                let out = (lo - q).max(q - hi);
                if out > 0.0 {
                    beyond[j].count += 1;
                    keep_worst(&mut beyond[j].worst, out, || at(q));
                }
            }
        }
    }
    Ok(Scan {
        channels,
        beyond,
        trials,
        rows: n_rows,
        twins: twins.unwrap_or_default(),
        first_dropped,
    })
}

/// This file's channels (every column but the key columns) as indices into the dataset-wide
/// list (first file's order, then new ones), each marked with the joints whose map reads it.
fn channel_slots(
    channels: &mut Vec<ChannelScan>,
    layout: &FileLayout,
    keys: &BTreeSet<usize>,
    joints: &[&crate::hand::DhJoint],
) -> Vec<usize> {
    let slots: Vec<usize> = (0..layout.names.len())
        .filter(|c| !keys.contains(c))
        .map(|c| {
            let name = &layout.names[c];
            match channels.iter().position(|s| &s.channel.name == name) {
                Some(i) => {
                    channels[i].col = c;
                    i
                }
                None => {
                    channels.push(ChannelScan {
                        col: c,
                        channel: Channel {
                            name: name.clone(),
                            joints: Vec::new(),
                            samples: 0,
                            min: f64::INFINITY,
                            max: f64::NEG_INFINITY,
                            not_numeric: 0,
                        },
                        beyond_turn: 0,
                        min_at: None,
                        max_at: None,
                        prev: [None, None],
                        spikes: 0,
                        worst_spike: None,
                        spike_samples: Vec::new(),
                    });
                    channels.len() - 1
                }
            }
        })
        .collect();
    for (j, r) in layout.resolved.iter().enumerate() {
        for &(s, _) in &r.terms {
            let name = &layout.names[layout.sensor_cols[s]];
            if let Some(ch) = channels.iter_mut().find(|c| &c.channel.name == name) {
                if !ch.channel.joints.contains(&joints[j].name) {
                    ch.channel.joints.push(joints[j].name.clone());
                }
            }
        }
    }
    slots
}

/// One numeric sample of a channel: range, share beyond a turn, spikes.
fn scan_value(ch: &mut ChannelScan, v: f64, to_rad: f64, line: u64, at: &dyn Fn(f64) -> Location) {
    let c = &mut ch.channel;
    c.samples += 1;
    if v < c.min {
        c.min = v;
        ch.min_at = Some(at(v));
    }
    if v > c.max {
        c.max = v;
        ch.max_at = Some(at(v));
    }
    if (v * to_rad).abs() > std::f64::consts::TAU {
        ch.beyond_turn += 1;
    }
    // the previous sample a spike if it stands far from both of its neighbours, which agree
    if let [Some((a, _)), Some((b, b_line))] = ch.prev {
        if let Some(jump) = spike(a, b, v, to_rad) {
            ch.spikes += 1;
            let mut loc = at(b);
            loc.line = b_line;
            if ch.spike_samples.len() < SPIKES_LISTED {
                ch.spike_samples.push(loc.clone());
            }
            keep_worst(&mut ch.worst_spike, jump, || loc);
        }
    }
    ch.prev = [ch.prev[1], Some((v, line))];
}

fn channel_findings(channels: &[ChannelScan], dataset: &Dataset) -> Vec<Finding> {
    let units = dataset.units.as_str();
    let to_rad = dataset.units.to_rad();
    let mut out = Vec::new();
    let used: Vec<&ChannelScan> = channels.iter().filter(|c| !c.channel.joints.is_empty()).collect();
    // units: degrees declared as radians shows as many samples beyond a full turn; radians
    // declared as degrees as a dataset whose every used angle stays within 2π degrees
    let degrees_like: Vec<&ChannelScan> = used
        .iter()
        .copied()
        .filter(|c| c.channel.samples > 0 && c.beyond_turn as f64 > DEGREES_SHARE * c.channel.samples as f64)
        .collect();
    if units == "rad" && !degrees_like.is_empty() {
        let worst = degrees_like.iter().max_by(|a, b| a.beyond_turn.cmp(&b.beyond_turn)).copied();
        out.push(Finding {
            severity: Severity::Error,
            kind: "units",
            subject: worst.map(|c| c.channel.name.clone()),
            count: degrees_like.len() as u64,
            worst: worst.and_then(|c| c.max_at.clone()),
            message: format!(
                "{} channel(s) ({}) hold values beyond a full turn (2π) in more than {:.0} % of their samples: they look like degrees, but the dataset declares rad (set `units = \"deg\"` in {})",
                degrees_like.len(),
                degrees_like.iter().map(|c| c.channel.name.as_str()).collect::<Vec<_>>().join(" "),
                100.0 * DEGREES_SHARE,
                dataset.config_path.display()
            ),
        });
    }
    let largest = used.iter().map(|c| c.channel.max.abs().max(c.channel.min.abs())).fold(0.0, f64::max);
    if units == "deg" && !used.is_empty() && largest <= std::f64::consts::TAU {
        out.push(Finding {
            severity: Severity::Error,
            kind: "units",
            subject: None,
            count: used.len() as u64,
            worst: None,
            message: format!(
                "no used channel goes beyond ±{largest:.3} over the whole dataset: the values look like radians, but the dataset declares deg (set `units = \"rad\"` in {})",
                dataset.config_path.display()
            ),
        });
    }
    for c in channels {
        let ch = &c.channel;
        let name = Some(ch.name.clone());
        if c.spikes > 0 {
            out.push(Finding {
                severity: Severity::Warning,
                kind: "spike",
                subject: name.clone(),
                count: c.spikes,
                worst: c.worst_spike.as_ref().map(|w| w.1.clone()),
                message: format!("{} sample(s) of channel {} jump more than {SPIKE_JUMP_RAD} rad from both neighbours and back (a glitch?)", c.spikes, ch.name),
            });
            let listed = c.spike_samples.len();
            out.extend(c.spike_samples.iter().enumerate().map(|(k, at)| Finding {
                severity: Severity::Note,
                kind: "spike-sample",
                subject: name.clone(),
                count: 1,
                worst: Some(at.clone()),
                message: format!("spike {} of {} on channel {} (the first {listed} are listed)", k + 1, c.spikes, ch.name),
            }));
        }
        if ch.samples > 1 && ch.min == ch.max {
            out.push(Finding {
                severity: Severity::Warning,
                kind: "constant-channel",
                subject: name.clone(),
                count: ch.samples,
                worst: None,
                message: format!("channel {} holds {} on every sample (a dead sensor?)", ch.name, ch.min),
            });
        }
        if ch.joints.is_empty() {
            let implausible = ch.samples > 0 && ch.max.abs().max(ch.min.abs()) * to_rad > PLAUSIBLE_JOINT_RAD;
            let range = if ch.samples > 0 { format!("range [{}, {}] {units}", ch.min, ch.max) } else { "no numeric values".into() };
            out.push(Finding {
                severity: if implausible { Severity::Warning } else { Severity::Note },
                kind: "unused-channel",
                subject: name.clone(),
                count: ch.samples,
                worst: if implausible {
                    if ch.max.abs() >= ch.min.abs() { c.max_at.clone() } else { c.min_at.clone() }
                } else {
                    None
                },
                message: if implausible {
                    format!("channel {} is not used by the profile; {range}, beyond what any joint reaches ({PLAUSIBLE_JOINT_RAD} rad)", ch.name)
                } else {
                    format!("channel {} is not used by the profile; {range}", ch.name)
                },
            });
        }
    }
    out
}

fn trial_findings(trials: &HashMap<(String, String, String), (u64, f64, f64, Location)>, dataset: &Dataset) -> Vec<Finding> {
    let PostureRule::FinalWindow { window_s } = dataset.posture else { return Vec::new() };
    let short: Vec<(f64, &Location)> = trials
        .values()
        .filter(|(_, t0, t1, _)| t1 - t0 < window_s)
        .map(|(_, t0, t1, at)| (t1 - t0, at))
        .collect();
    let Some(&(d, at)) = short.iter().min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.line.cmp(&b.1.line))) else { return Vec::new() };
    vec![Finding {
        severity: Severity::Warning,
        kind: "short-trial",
        subject: None,
        count: short.len() as u64,
        worst: Some(Location { value: d, ..at.clone() }),
        message: format!("{} trial(s) last less than the posture window of {window_s} s: their posture is a mean over the whole trial (shortest: {d} s)", short.len()),
    }]
}

fn layout_findings(trials: &HashMap<(String, String, String), (u64, f64, f64, Location)>, dataset: &Dataset) -> Vec<Finding> {
    let seen: BTreeSet<&str> = trials.keys().map(|k| k.1.as_str()).collect();
    let Some(path) = dataset.layouts.path.as_ref().filter(|_| !dataset.recordings.is_empty()) else { return Vec::new() };
    let named: BTreeSet<&str> = dataset.layouts.named_objects().collect();
    let stray = named.iter().filter(|o| !seen.contains(*o)).map(|o| Finding {
        severity: Severity::Warning,
        kind: "layout-without-trials",
        subject: Some(o.to_string()),
        count: 0,
        worst: None,
        message: format!("{} lays out object `{o}`, which the recordings never show (a misspelt name?)", path.display()),
    });
    let defaulted = seen.iter().filter(|o| !named.contains(*o)).map(|o| Finding {
        severity: Severity::Note,
        kind: "layout-default",
        subject: Some(o.to_string()),
        count: 0,
        worst: None,
        message: format!("object `{o}` has no entry in {}: its `[defaults]` and the automatic rules place its grasp", path.display()),
    });
    stray.chain(defaulted).collect()
}

/// Fewer independent postures than joints: PCA then leaves directions no posture visits.
fn degenerate(ing: &Ingested) -> Vec<Finding> {
    let n = ing.joint_names.len();
    let x = ing.pca_postures();
    let m = x.len() / n.max(1);
    if m == 0 {
        return Vec::new();
    }
    let mean: Vec<f64> = (0..n).map(|j| (0..m).map(|i| x[i * n + j]).sum::<f64>() / m as f64).collect();
    let centred = Mat::from_fn(m, n, |i, j| x[i * n + j] - mean[j]);
    // rank of the n × n R of a QR, which has the centred matrix's singular values: an SVD of
    // the tall m × n matrix itself would form its m × m U (1.5 GB for 14,000 postures)
    let r = if m > n { centred.qr().r() } else { centred };
    let rank = crate::linalg::rank(&r, 1e-9);
    if rank >= n {
        return Vec::new();
    }
    vec![Finding {
        severity: Severity::Warning,
        kind: "degenerate",
        subject: None,
        count: m as u64,
        worst: None,
        message: format!("the {m} postures that enter PCA span {rank} of the hand's {n} joint directions: S{}–S{n} would be arbitrary", rank + 1),
    }]
}

impl std::fmt::Display for CheckReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{}: {} recording file(s), {} rows, {} trials, {} objects{}; units {}",
            self.dataset,
            self.files,
            self.rows,
            self.trials,
            self.objects,
            if self.subjects > 0 { format!(", {} subjects", self.subjects) } else { String::new() },
            self.units
        )?;
        writeln!(f, "channels:")?;
        for c in &self.channels {
            let used = if c.joints.is_empty() { "unused".to_string() } else { format!("→ {}", c.joints.join(" ")) };
            if c.samples > 0 {
                writeln!(f, "  {:<12} {:<16} [{:>9.4}, {:>9.4}] {}", c.name, used, c.min, c.max, self.units)?;
            } else {
                writeln!(f, "  {:<12} {:<16} no numeric values", c.name, used)?;
            }
        }
        let errors = self.errors();
        let warnings = self.findings.iter().filter(|x| x.severity == Severity::Warning).count();
        writeln!(f, "findings: {errors} error(s), {warnings} warning(s)")?;
        for x in &self.findings {
            write!(f, "  {:<7} {:<21} {}", x.severity.as_str(), x.kind, x.message)?;
            if let Some(w) = &x.worst {
                write!(f, "; worst at {}:{} {} ({})", w.path.display(), w.line, w.trial_label(), w.value)?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}
