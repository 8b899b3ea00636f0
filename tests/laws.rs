//! The table of laws (`udq::laws::LAWS`) is what the experiment file, the tuning cache and
//! the columns read: their keys and formats come from it, and the files written before the
//! table existed read and write the same.

use udq::experiment::{parse_config, Gains};
use udq::laws::{self, Form};
use udq::track::{self, TuneCache};

#[test]
fn the_bundled_tuning_cache_reads_and_writes_back_the_same() {
    let text = include_str!("../tuning/baxter_right.toml");
    let cache: TuneCache = toml::from_str(text).unwrap();
    let c = cache.get(Form::Coupled).unwrap();
    assert_eq!(
        c.gains,
        Gains {
            kp: 674.19,
            kv: 40.0
        }
    );
    assert_eq!(c.cost, 0.021651347259699083);
    assert_eq!(cache.get(Form::Decoupled).unwrap().gains.kp, 750.32);
    assert!(cache.get(Form::DecoupledMatched).is_none());
    // the file minus its comment line is what serialising the cache gives
    let body: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(toml::to_string(&cache).unwrap(), body);
}

#[test]
fn a_tuning_cache_needs_every_tuned_form_and_nothing_else() {
    let text = include_str!("../tuning/baxter_right.toml");
    let missing = text.replace("decoupled_cost = 0.030552479671813564\n", "");
    let e = toml::from_str::<TuneCache>(&missing).unwrap_err();
    assert!(
        e.to_string().contains("missing number `decoupled_cost`"),
        "{e}"
    );
    let extra = format!("{text}\n[decoupled_matched]\nkp = 1.0\nkv = 1.0\n");
    let e = toml::from_str::<TuneCache>(&extra).unwrap_err();
    assert!(
        e.to_string().contains("unknown field `decoupled_matched`"),
        "{e}"
    );
}

#[test]
fn the_experiment_file_sets_the_gains_the_table_names() {
    let c = parse_config("[coupled]\nkp = 100\nkv = 5.0\n", "test").unwrap();
    assert_eq!(c.gains.get("coupled"), Some(Gains { kp: 100.0, kv: 5.0 }));
    // the others keep the table's defaults
    assert_eq!(
        c.gains.get("decoupled_opt"),
        Some(Gains { kp: 270.0, kv: 7.5 })
    );
    let keys: Vec<&str> = c.gains.iter().map(|(k, _)| k).collect();
    assert_eq!(keys, ["coupled", "decoupled_same", "decoupled_opt"]);
    // the columns run with them: decoupled_matched and coupled_bounded take the coupled
    // law's gains
    let mut bounded = c.clone();
    bounded.control.torque_bound = udq::experiment::BoundMode::Bounded;
    let cols = track::columns(&bounded, None);
    let gains = |key: &str| cols.iter().find(|c| c.key == key).unwrap().law.gains();
    assert_eq!(gains("coupled"), (100.0, 5.0));
    assert_eq!(gains("decoupled_matched"), (100.0, 5.0));
    assert_eq!(gains("coupled_bounded"), (100.0, 5.0));
    assert_eq!(gains("decoupled_bounded"), (190.0, 6.0));
    // a law whose gains are not the file's, and a key that is nothing, are refused
    for (text, key) in [
        ("[decoupled_matched]\nkp = 1\nkv = 1\n", "decoupled_matched"),
        ("contol_rate = 100\n", "contol_rate"),
    ] {
        let e = format!("{:#}", parse_config(text, "exp.toml").unwrap_err());
        assert!(
            e.contains(&format!("unknown field `{key}`"))
                && e.contains("`coupled`, `decoupled_same`, `decoupled_opt`"),
            "{e}"
        );
    }
    // a malformed table names itself
    let e = format!(
        "{:#}",
        parse_config("[coupled]\nkp = 1\n", "exp.toml").unwrap_err()
    );
    assert!(e.contains("[coupled]") && e.contains("kv"), "{e}");
}

#[test]
fn the_columns_are_the_table_in_its_order() {
    let cfg = udq::experiment::ExperimentConfig::default();
    let cache: TuneCache = toml::from_str(include_str!("../tuning/baxter_right.toml")).unwrap();
    let cols = track::columns(&cfg, Some(&cache));
    let keys: Vec<&str> = cols.iter().map(|c| c.key).collect();
    let expected: Vec<&str> = laws::LAWS
        .iter()
        .filter(|l| l.bound == udq::experiment::BoundMode::Clip)
        .map(|l| l.key)
        .collect();
    assert_eq!(keys, expected);
    let tuned = cols.iter().find(|c| c.key == "decoupled_tuned").unwrap();
    assert_eq!(tuned.law.gains(), (750.32, 40.0));
    assert_eq!(tuned.title(), "decoupled_tuned*");
    // without a cache, no tuned column
    assert!(track::columns(&cfg, None)
        .iter()
        .all(|c| !c.key.ends_with("_tuned")));
}
