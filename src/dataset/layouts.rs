//! `objects.toml`: the grasp layout of each object of a dataset (see `datasets/README.md`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Cause, Error, Result};
use crate::paths::read_toml;
use crate::force::check_friction;
use crate::quantity::{LENGTH, POSITIVE_LENGTH};
use crate::grasp::{place, CenterRule, ContactModel, ContactRule, Layout, PlacedGrasp};
use crate::hand::HandPose;

/// One object's layout, fields optional where `[defaults]` supplies them.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LayoutSpec {
    pub center: Option<CenterRule>,
    pub contacts: Option<ContactRule>,
    pub model: Option<ContactModel>,
    pub mu: Option<f64>,
    pub mu_torsion: Option<f64>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LayoutFile {
    #[serde(default)]
    defaults: LayoutSpec,
    #[serde(default)]
    object: BTreeMap<String, LayoutSpec>,
}

/// The layouts of a dataset: `objects.toml` when it exists, else the automatic rules
/// (centre = mean of the fingertips; contacts = the fingertips; PCWF, μ = 1.5).
#[derive(Debug, Clone)]
pub struct Layouts {
    pub path: Option<PathBuf>,
    defaults: LayoutSpec,
    objects: BTreeMap<String, LayoutSpec>,
}

impl Layouts {
    /// Reads `objects.toml` from `path` if it exists.
    pub fn load(path: &Path) -> Result<Layouts> {
        if !path.exists() {
            return Ok(Layouts {
                path: None,
                defaults: LayoutSpec::default(),
                objects: BTreeMap::new(),
            });
        }
        let file: LayoutFile = read_toml(path)?;
        let check = |field: String, spec: &LayoutSpec| -> Result<()> {
            if let Some(mu) = spec.mu {
                check_friction("μ", mu)
                    .map_err(|e| Error::config(path, format!("{field}.mu"), Cause::value(e)))?;
            }
            if let Some(mt) = spec.mu_torsion {
                check_friction("μ_t", mt).map_err(|e| {
                    Error::config(path, format!("{field}.mu_torsion"), Cause::value(e))
                })?;
            }
            if let Some(ContactRule::Within { within_mm }) = spec.contacts {
                POSITIVE_LENGTH.check(within_mm).map_err(|e| {
                    Error::config(path, format!("{field}.contacts.within_mm"), e)
                })?;
            }
            if let Some(CenterRule::At(c)) = spec.center {
                LENGTH.check_all(&c).map_err(|(i, e)| {
                    Error::config(path, format!("{field}.center[{i}]"), e)
                })?;
            }
            Ok(())
        };
        check("defaults".into(), &file.defaults)?;
        for (name, spec) in &file.object {
            check(format!("object.{name}"), spec)?;
        }
        Ok(Layouts {
            path: Some(path.to_path_buf()),
            defaults: file.defaults,
            objects: file.object,
        })
    }

    /// Objects named in the file.
    pub fn named_objects(&self) -> impl Iterator<Item = &str> {
        self.objects.keys().map(String::as_str)
    }

    /// The layout of `object`: its entry, then `[defaults]`, then the automatic rules.
    pub fn layout(&self, object: &str) -> Layout {
        let o = self.objects.get(object);
        let auto = Layout::default();
        fn pick<T>(
            o: Option<&LayoutSpec>,
            d: &LayoutSpec,
            f: fn(&LayoutSpec) -> Option<T>,
        ) -> Option<T> {
            o.and_then(f).or_else(|| f(d))
        }
        Layout {
            center: o
                .and_then(|s| s.center.clone())
                .or_else(|| self.defaults.center.clone())
                .unwrap_or(auto.center),
            contacts: o
                .and_then(|s| s.contacts.clone())
                .or_else(|| self.defaults.contacts.clone())
                .unwrap_or(auto.contacts),
            model: pick(o, &self.defaults, |s| s.model).unwrap_or(auto.model),
            mu: pick(o, &self.defaults, |s| s.mu).unwrap_or(auto.mu),
            mu_torsion: pick(o, &self.defaults, |s| s.mu_torsion).unwrap_or(auto.mu_torsion),
        }
    }

    /// Places `object`'s layout on `pose`; an error names this file, the object and the field.
    pub fn place(&self, object: &str, pose: &HandPose) -> Result<PlacedGrasp> {
        place(&self.layout(object), pose).map_err(|e| {
            let field = if self.objects.contains_key(object) {
                format!("object.{object}")
            } else {
                "defaults".to_string()
            };
            match &self.path {
                Some(p) => Error::config(
                    p,
                    format!("{field}.{}", e.field),
                    format!("object `{object}`: {}", e.message),
                ),
                None => Error::data(format!("object `{object}` (automatic layout)"), Cause::value(e)),
            }
        })
    }
}
