//! The table of control laws: every law the experiment commands run, one entry each, as
//! `FUNCTIONS` is for the functions. `udq track`'s columns, `udq sweep`'s curves,
//! `udq bound-sweep`'s laws, `udq tune`'s searches, the tuning cache's entries and the
//! experiment file's gain tables are all read from [`LAWS`]: a new law is one entry.

use anyhow::{anyhow, Result};
use serde::{Deserialize, Serialize};
use udq_runtime::control::TaskLaw;

/// Proportional and derivative gains (scalar times identity).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    pub kp: f64,
    pub kv: f64,
}

/// How a run keeps its torques within the effort limits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BoundMode {
    /// The unbounded command, clipped per joint (the paper's way).
    #[default]
    Clip,
    /// The torque-bounded law (`udq_runtime::control::bounded`).
    Bounded,
}

impl BoundMode {
    pub fn name(self) -> &'static str {
        match self {
            BoundMode::Clip => "clip",
            BoundMode::Bounded => "bounded",
        }
    }
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "clip" => Ok(BoundMode::Clip),
            "bounded" => Ok(BoundMode::Bounded),
            _ => Err(anyhow!("torque bound '{s}': expected clip or bounded")),
        }
    }
}

/// How a pair of gains `(Kp, Kv)` makes a runtime law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// The coupled UDQ law (eq 35).
    Coupled,
    /// Eq 39 with the same gains for position and orientation, as in the paper.
    Decoupled,
    /// Eq 39 with the orientation gain doubled (`Kp_o = 2 Kp`, `Kv_o = Kv`), whose
    /// small-error stiffness equals the coupled law's.
    DecoupledMatched,
}

impl Form {
    /// Its name where the gains are not fixed (`udq sweep`'s curves, `udq bound-sweep`'s
    /// laws, `udq tune`'s searches and the tuning cache's tables).
    pub fn key(self) -> &'static str {
        match self {
            Form::Coupled => "coupled",
            Form::Decoupled => "decoupled",
            Form::DecoupledMatched => "decoupled_matched",
        }
    }

    /// The law with stiffness `kp` and damping `kv`.
    pub fn law(self, kp: f64, kv: f64) -> TaskLaw {
        match self {
            Form::Coupled => TaskLaw::Coupled { kp, kv },
            Form::Decoupled => TaskLaw::Decoupled { kp, kv },
            Form::DecoupledMatched => TaskLaw::DecoupledSeparate {
                kp,
                kv,
                kp_orient: 2.0 * kp,
                kv_orient: kv,
            },
        }
    }
}

/// Where a law's gains come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GainsFrom {
    /// The experiment file's table named after the law (`[coupled] kp = .. kv = ..`),
    /// with this default.
    Config(Gains),
    /// The gains of the law with this key.
    SameAs(&'static str),
    /// What `udq tune` found for this form (the tuning cache's table of its key): the law
    /// is a column only when there is a cache.
    Tuned(Form),
}

/// One law of the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Law {
    /// Its name everywhere it runs with its own gains: `udq track`'s heading (with `*`
    /// for tuned gains), its key in `table.json`, its CSV log's file name, its line in the
    /// figures and its key in an experiment's `[logs]`.
    pub key: &'static str,
    pub form: Form,
    pub gains: GainsFrom,
    /// Clipped, or torque-bounded: a bounded law is a column only when the experiment
    /// asks for it (`[control] torque_bound = "bounded"`, `--torque-bound bounded`).
    pub bound: BoundMode,
    /// `udq sweep` draws this form's curve (its gains swept).
    pub sweep: bool,
    /// `udq bound-sweep` runs this law (with its gains), clipped and bounded.
    pub bound_sweep: bool,
    /// `udq tune` searches this form's gains, and the tuning cache keeps them.
    pub tune: bool,
    /// What it is, in a line.
    pub doc: &'static str,
}

const PAPER: Gains = Gains { kp: 190.0, kv: 6.0 };

/// Every law, in the order of `udq track`'s columns.
pub const LAWS: &[Law] = &[
    Law {
        key: "coupled",
        form: Form::Coupled,
        gains: GainsFrom::Config(PAPER),
        bound: BoundMode::Clip,
        sweep: true,
        bound_sweep: true,
        tune: true,
        doc: "the coupled UDQ law (eq 35) with the paper's gains (the paper's Coupled)",
    },
    Law {
        key: "decoupled_same",
        form: Form::Decoupled,
        gains: GainsFrom::Config(PAPER),
        bound: BoundMode::Clip,
        sweep: true,
        bound_sweep: true,
        tune: true,
        doc: "the decoupled law (eq 39) with the coupled law's gains (the paper's Decoup_same)",
    },
    Law {
        key: "decoupled_opt",
        form: Form::Decoupled,
        gains: GainsFrom::Config(Gains { kp: 270.0, kv: 7.5 }),
        bound: BoundMode::Clip,
        sweep: false,
        bound_sweep: false,
        tune: false,
        doc: "the decoupled law with the paper's tuned gains (the paper's Decoup_opt)",
    },
    Law {
        key: "decoupled_matched",
        form: Form::DecoupledMatched,
        gains: GainsFrom::SameAs("coupled"),
        bound: BoundMode::Clip,
        sweep: true,
        bound_sweep: false,
        tune: false,
        doc: "eq 39 with the orientation gain doubled: the coupled law's small-error stiffness",
    },
    Law {
        key: "coupled_bounded",
        form: Form::Coupled,
        gains: GainsFrom::SameAs("coupled"),
        bound: BoundMode::Bounded,
        sweep: false,
        bound_sweep: false,
        tune: false,
        doc: "the coupled law, torque-bounded",
    },
    Law {
        key: "decoupled_bounded",
        form: Form::Decoupled,
        gains: GainsFrom::SameAs("decoupled_same"),
        bound: BoundMode::Bounded,
        sweep: false,
        bound_sweep: false,
        tune: false,
        doc: "the decoupled law with the coupled gains, torque-bounded",
    },
    Law {
        key: "coupled_tuned",
        form: Form::Coupled,
        gains: GainsFrom::Tuned(Form::Coupled),
        bound: BoundMode::Clip,
        sweep: false,
        bound_sweep: false,
        tune: false,
        doc: "the coupled law with the gains `udq tune` found",
    },
    Law {
        key: "decoupled_tuned",
        form: Form::Decoupled,
        gains: GainsFrom::Tuned(Form::Decoupled),
        bound: BoundMode::Clip,
        sweep: false,
        bound_sweep: false,
        tune: false,
        doc: "the decoupled law with the gains `udq tune` found",
    },
];

/// The law named `key`.
pub fn law(key: &str) -> Option<&'static Law> {
    LAWS.iter().find(|l| l.key == key)
}

/// The laws whose gains the experiment file sets (`[coupled]`, `[decoupled_same]`, ...),
/// with their defaults.
pub fn config_gains() -> impl Iterator<Item = (&'static str, Gains)> {
    LAWS.iter().filter_map(|l| match l.gains {
        GainsFrom::Config(g) => Some((l.key, g)),
        _ => None,
    })
}

/// The forms `udq sweep` draws, in table order.
pub fn swept() -> impl Iterator<Item = &'static Law> {
    LAWS.iter().filter(|l| l.sweep)
}

/// The laws `udq bound-sweep` runs, in table order.
pub fn bound_swept() -> impl Iterator<Item = &'static Law> {
    LAWS.iter().filter(|l| l.bound_sweep)
}

/// The forms `udq tune` searches (and the tuning cache keeps), in table order.
pub fn tuned_forms() -> impl Iterator<Item = Form> {
    LAWS.iter().filter(|l| l.tune).map(|l| l.form)
}

/// The experiment file's gain tables (`[coupled] kp = 190.0 kv = 6.0`, ...): one per law
/// whose gains the file sets ([`config_gains`]), at its default when the file leaves it
/// out. In the file they sit beside its other keys (`#[serde(flatten)]`), so a key that is
/// neither a setting nor a law's table comes here and is refused, naming the tables.
#[derive(Clone, Debug, PartialEq)]
pub struct GainTables(Vec<(&'static str, Gains)>);

impl Default for GainTables {
    fn default() -> Self {
        Self(config_gains().collect())
    }
}

impl GainTables {
    /// The gains of the law `key`, if the file sets them.
    pub fn get(&self, key: &str) -> Option<Gains> {
        self.0.iter().find(|(k, _)| *k == key).map(|e| e.1)
    }

    /// The gains a law runs with (`None` for a tuned law: they are the tuning cache's).
    pub fn of(&self, law: &Law) -> Option<Gains> {
        match law.gains {
            GainsFrom::Config(_) => self.get(law.key),
            GainsFrom::SameAs(k) => self.get(k),
            GainsFrom::Tuned(_) => None,
        }
    }

    /// Sets the gains of `key`, a law whose gains the file sets.
    pub(crate) fn set(&mut self, key: &str, gains: Gains) -> Result<(), String> {
        match self.0.iter_mut().find(|(k, _)| *k == key) {
            Some(e) => {
                e.1 = gains;
                Ok(())
            }
            None => Err(unknown_key(key)),
        }
    }

    /// `(key, gains)` in the table's order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, Gains)> + '_ {
        self.0.iter().copied()
    }
}

fn unknown_key(key: &str) -> String {
    let keys: Vec<String> = config_gains().map(|(k, _)| format!("`{k}`")).collect();
    format!(
        "unknown field `{key}`: neither a setting nor the gains of a law ({})",
        keys.join(", ")
    )
}

impl serde::Serialize for GainTables {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, g)| (k, g)))
    }
}

impl<'de> serde::Deserialize<'de> for GainTables {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = GainTables;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("tables of gains by law")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<GainTables, A::Error> {
                use serde::de::Error;
                let mut t = GainTables::default();
                while let Some(key) = map.next_key::<String>()? {
                    if t.get(&key).is_none() {
                        return Err(A::Error::custom(unknown_key(&key)));
                    }
                    let gains: Gains = map
                        .next_value()
                        .map_err(|e| A::Error::custom(format!("[{key}]: {e}")))?;
                    t.set(&key, gains).map_err(A::Error::custom)?;
                }
                Ok(t)
            }
        }
        d.deserialize_map(Visit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_consistent() {
        for (i, l) in LAWS.iter().enumerate() {
            assert!(LAWS[..i].iter().all(|o| o.key != l.key), "{} twice", l.key);
            match l.gains {
                GainsFrom::SameAs(k) => {
                    let o = law(k).unwrap_or_else(|| panic!("{}: no law {k}", l.key));
                    assert!(matches!(o.gains, GainsFrom::Config(_)), "{}", l.key);
                }
                GainsFrom::Tuned(f) => {
                    assert_eq!(f, l.form, "{}", l.key);
                    assert!(tuned_forms().any(|t| t == f), "{}: {f:?} not tuned", l.key);
                }
                GainsFrom::Config(g) => assert!(g.kp > 0.0 && g.kv > 0.0),
            }
            // the bound sweep runs a law with its experiment gains, so it needs some
            if l.bound_sweep {
                assert!(!matches!(l.gains, GainsFrom::Tuned(_)), "{}", l.key);
            }
        }
        // one searched law per form, and every swept form once: their names are the forms'
        let mut forms: Vec<_> = tuned_forms().collect();
        forms.dedup();
        assert_eq!(forms.len(), tuned_forms().count());
        let swept: Vec<_> = swept().map(|l| l.form).collect();
        assert!(swept
            .iter()
            .enumerate()
            .all(|(i, f)| !swept[..i].contains(f)));
    }
}
