//! Dotted-path edits of a scenario document before validation: `vdbench run
//! --set gnss.rate_hz=2` and the axes of a sweep (SPEC §7) both use them.
//!
//! The list of valid paths is not written by hand: [`scenario_paths`]
//! serialises a scenario with every optional table present and walks the
//! result, so it always matches the serde structs of [`super::schema`].

use super::error::ConfigError;
use super::schema::{ImuBiasTable, ScenarioFile};
use super::spans::{parse_path, template_of, Segment};
use std::str::FromStr;
use toml_edit::{DocumentMut, InlineTable, Item, Table, TableLike, Value};
use vdbench_sim::{ForceNoiseParams, ForcingSegment, GaussMarkovParams, Outage, OutlierParams};

/// A scenario with every optional table and one entry in every array, so
/// that serialising it mentions every key of the schema.
fn full_example() -> ScenarioFile {
    let mut f = ScenarioFile {
        name: "example".into(),
        description: String::new(),
        vehicle: Default::default(),
        forcing: vec![ForcingSegment {
            t_start_s: 0.0,
            t_end_s: 1.0,
            fx_n: 0.0,
            fy_n: 0.0,
            mz_nm: 0.0,
        }],
        initial: Default::default(),
        sim: Default::default(),
        gnss: Default::default(),
        imu: Default::default(),
        metrics: Default::default(),
        estimators: super::estimators::EstimatorsTable::full_example(),
        replay: crate::replay_table::ReplayTable::full_example(),
    };
    f.gnss.gauss_markov = Some(GaussMarkovParams {
        sigma_m: 1.0,
        tau_s: 1.0,
    });
    f.gnss.outages = vec![Outage {
        t_start_s: 0.0,
        t_end_s: 1.0,
    }];
    f.gnss.outliers = Some(OutlierParams {
        probability: 0.0,
        magnitude_m: 0.0,
    });
    f.imu.bias = Some(ImuBiasTable::default());
    f.vehicle.force_noise = Some(ForceNoiseParams::default());
    f.metrics.steady_state_window_s = Some(vec![0.0, 1.0]);
    f
}

/// Every valid dotted path of a scenario file, tables included, with array
/// indices written `[]` (`forcing[].t_end_s`), sorted.
pub fn scenario_paths() -> Vec<String> {
    // Serialising our own plain structs cannot fail (no maps with non-string
    // keys, no top-level None); an empty list would only make every override
    // "unknown", never wrong.
    let doc = toml_edit::ser::to_document(&full_example()).unwrap_or_default();
    let mut out = Vec::new();
    collect(doc.as_item(), String::new(), &mut out);
    out.sort();
    out.dedup();
    out
}

fn collect(item: &Item, prefix: String, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match item {
        Item::Table(t) => {
            for (k, v) in t.iter() {
                let p = join(k);
                out.push(p.clone());
                collect(v, p, out);
            }
        }
        Item::ArrayOfTables(a) => {
            for t in a.iter() {
                let p = format!("{prefix}[]");
                out.push(p.clone());
                for (k, v) in t.iter() {
                    let kp = format!("{p}.{k}");
                    out.push(kp.clone());
                    collect(v, kp, out);
                }
            }
        }
        Item::Value(v) => collect_value(v, prefix, out),
        Item::None => {}
    }
}

fn collect_value(v: &Value, prefix: String, out: &mut Vec<String>) {
    match v {
        Value::InlineTable(t) => {
            for (k, v) in t.iter() {
                let p = format!("{prefix}.{k}");
                out.push(p.clone());
                collect_value(v, p, out);
            }
        }
        Value::Array(a) => {
            let p = format!("{prefix}[]");
            for v in a.iter() {
                out.push(p.clone());
                collect_value(v, p.clone(), out);
            }
        }
        _ => {}
    }
}

/// Parses one `KEY=VALUE` assignment (as given to `--set`). The value is
/// TOML (`2`, `1.35`, `"inverse_variance"`, `[8.0, 15.0]`, `inf`); a bare
/// word that is not TOML (`inverse_variance`) is taken as a string.
pub fn parse_override(assignment: &str) -> Result<(String, Value), ConfigError> {
    let Some((key, value)) = assignment.split_once('=') else {
        return Err(ConfigError::BadOverride {
            path: assignment.to_string(),
            message: "expected KEY=VALUE, e.g. gnss.rate_hz=2".into(),
        });
    };
    let key = key.trim();
    let value = value.trim();
    if let Some(message) = super::source::too_large_number(value) {
        return Err(ConfigError::BadOverride {
            path: assignment.to_string(),
            message,
        });
    }
    let parsed = match Value::from_str(value) {
        Ok(v) => v,
        Err(_)
            if !value.is_empty()
                && value
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)) =>
        {
            Value::from(value)
        }
        Err(e) => {
            return Err(ConfigError::BadOverride {
                path: assignment.to_string(),
                message: format!("the value is not TOML: {}", e.message().trim()),
            })
        }
    };
    Ok((key.to_string(), parsed))
}

/// Sets `dotted_path` (e.g. `gnss.rate_hz`, `forcing[1].t_end_s`,
/// `estimators.cascade.beta`) to `value` in `doc`, creating missing tables
/// (`gnss.gauss_markov.sigma_m` adds `[gnss.gauss_markov]`) and keeping the
/// key's comments. Refuses a path the schema lacks, naming the valid ones,
/// and an array index past the end. The value's type and range are checked
/// later, by [`super::load_scenario_doc`].
pub fn apply_override(
    doc: &mut DocumentMut,
    dotted_path: &str,
    value: Value,
) -> Result<(), ConfigError> {
    let valid = scenario_paths();
    let segs = parse_path(dotted_path).filter(|_| valid.contains(&template_of(dotted_path)));
    let Some(segs) = segs else {
        return Err(ConfigError::UnknownPath {
            path: dotted_path.to_string(),
            valid,
        });
    };
    let mut walked = String::new();
    set(Target::Item(doc.as_item_mut()), &segs, value, &mut walked).map_err(|message| {
        ConfigError::BadOverride {
            path: dotted_path.to_string(),
            message,
        }
    })
}

/// The value at `dotted_path` in `doc` (the path syntax of
/// [`apply_override`]), `None` where the document does not spell it out.
/// `vdbench tune` reads its starting values with it. Entries of arrays of
/// tables (`forcing[1].fx_n`) are not looked into.
pub fn get_value<'d>(doc: &'d DocumentMut, dotted_path: &str) -> Option<&'d Value> {
    let segs = parse_path(dotted_path)?;
    let mut item: &Item = doc.as_item();
    let mut value: Option<&Value> = None;
    for seg in &segs {
        match (value, seg) {
            (None, Segment::Key(k)) => match item.as_table_like()?.get(k)? {
                Item::Value(v) => value = Some(v),
                other => item = other,
            },
            (None, Segment::Index(i)) => match item {
                Item::Value(Value::Array(a)) => value = Some(a.get(*i)?),
                // Arrays of tables ([[forcing]]) hold no tunable number.
                _ => return None,
            },
            (Some(v), Segment::Key(k)) => value = Some(v.as_inline_table()?.get(k)?),
            (Some(v), Segment::Index(i)) => value = Some(v.as_array()?.get(*i)?),
        }
    }
    value
}

/// A place in a document being edited: `toml_edit` has different types for
/// items, array-of-tables entries and values inside arrays or inline tables.
enum Target<'a> {
    Item(&'a mut Item),
    Table(&'a mut Table),
    Value(&'a mut Value),
}

fn set(
    target: Target<'_>,
    segs: &[Segment],
    value: Value,
    walked: &mut String,
) -> Result<(), String> {
    match segs {
        [] => match target {
            Target::Item(item) => {
                replace_keeping_decor(item, value);
                Ok(())
            }
            Target::Value(v) => {
                let mut value = value;
                *value.decor_mut() = v.decor().clone();
                *v = value;
                Ok(())
            }
            Target::Table(_) => Err(format!(
                "`{walked}` is an array-of-tables entry; set its keys one by one"
            )),
        },
        [Segment::Key(k), rest @ ..] => {
            let inline = matches!(target, Target::Value(_) | Target::Item(Item::Value(_)));
            let table: &mut dyn TableLike = match target {
                Target::Item(item) => item.as_table_like_mut(),
                Target::Table(t) => Some(t as &mut dyn TableLike),
                Target::Value(v) => v.as_inline_table_mut().map(|t| t as &mut dyn TableLike),
            }
            .ok_or_else(|| format!("`{walked}` is not a table"))?;
            if rest.is_empty() && table.get(k).is_none() {
                table.insert(k, Item::Value(value));
                return Ok(());
            }
            if table.get(k).is_none() {
                let fresh = if inline {
                    Item::Value(Value::InlineTable(InlineTable::new()))
                } else {
                    let mut t = Table::new();
                    t.set_implicit(true);
                    Item::Table(t)
                };
                table.insert(k, fresh);
            }
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(k);
            let child = table
                .get_mut(k)
                .ok_or_else(|| format!("cannot create `{walked}`"))?;
            set(Target::Item(child), rest, value, walked)
        }
        [Segment::Index(i), rest @ ..] => {
            let (child, len) = match target {
                Target::Item(Item::ArrayOfTables(a)) => {
                    let len = a.len();
                    (a.get_mut(*i).map(Target::Table), len)
                }
                Target::Item(Item::Value(Value::Array(a))) | Target::Value(Value::Array(a)) => {
                    let len = a.len();
                    (a.get_mut(*i).map(Target::Value), len)
                }
                _ => return Err(format!("`{walked}` is not an array")),
            };
            let Some(child) = child else {
                return Err(format!(
                    "index {i} is out of range: `{walked}` has {len} entries"
                ));
            };
            walked.push_str(&format!("[{i}]"));
            set(child, rest, value, walked)
        }
    }
}

/// Replaces an item by `value`, keeping the old value's surrounding
/// whitespace and trailing comment.
fn replace_keeping_decor(target: &mut Item, mut value: Value) {
    if let Item::Value(old) = target {
        *value.decor_mut() = old.decor().clone();
    }
    *target = Item::Value(value);
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"t\"\n[gnss]\nrate_hz = 1 # per second\n\n[[forcing]]\nt_start_s = 0\nt_end_s = 10\nfx_n = 20\n\n[[forcing]]\nt_start_s = 10\nt_end_s = 20\n\n[metrics]\nsteady_state_window_s = [20.0, 60.0]\n";

    fn doc() -> DocumentMut {
        TEXT.parse().unwrap()
    }

    #[test]
    fn valid_paths_cover_the_schema() {
        let p = scenario_paths();
        for must in [
            "name",
            "vehicle.mass_kg",
            "vehicle.coriolis",
            "forcing[]",
            "forcing[].t_end_s",
            "initial.psi_deg",
            "sim.dt_s",
            "gnss.rate_hz",
            "gnss.gauss_markov.tau_s",
            "gnss.outages[].t_start_s",
            "gnss.outliers.magnitude_m",
            "imu.bias.gyro_rw_dps_per_sqrt_s",
            "metrics.steady_state_window_s",
            "metrics.steady_state_window_s[]",
            "estimators.run",
        ] {
            assert!(p.contains(&must.to_string()), "{must} missing from {p:?}");
        }
        assert!(!p.contains(&"vehicle.mass".to_string()));
    }

    #[test]
    fn overrides_edit_in_place_and_keep_comments() {
        let mut d = doc();
        apply_override(&mut d, "gnss.rate_hz", Value::from(2)).unwrap();
        assert!(d.to_string().contains("rate_hz = 2 # per second\n"), "{d}");
        apply_override(&mut d, "forcing[1].t_end_s", Value::from(30.0)).unwrap();
        assert!(
            d.to_string().contains("t_start_s = 10\nt_end_s = 30.0\n"),
            "{d}"
        );
        apply_override(
            &mut d,
            "metrics.steady_state_window_s[1]",
            Value::from(15.0),
        )
        .unwrap();
        assert!(d.to_string().contains("[20.0, 15.0]"), "{d}");
        // A missing table is created.
        apply_override(&mut d, "gnss.gauss_markov.sigma_m", Value::from(1.5)).unwrap();
        let back: toml_edit::ImDocument<String> =
            toml_edit::ImDocument::parse(d.to_string()).unwrap();
        assert_eq!(
            back["gnss"]["gauss_markov"]["sigma_m"].as_float(),
            Some(1.5)
        );
        // The rest of the text is untouched (line numbers stay meaningful).
        assert!(d.to_string().starts_with("name = \"t\"\n[gnss]\n"));
    }

    #[test]
    fn values_are_read_back_at_their_paths() {
        let mut d = doc();
        apply_override(
            &mut d,
            "estimators.cascade.body_q.jerk_psd",
            Value::from_str("[0.003, 0.003, 1e-6]").unwrap(),
        )
        .unwrap();
        let at = |p: &str| get_value(&d, p).and_then(Value::as_float);
        assert_eq!(at("estimators.cascade.body_q.jerk_psd[2]"), Some(1e-6));
        assert_eq!(at("metrics.steady_state_window_s[1]"), Some(60.0));
        assert_eq!(
            get_value(&d, "gnss.rate_hz").and_then(Value::as_integer),
            Some(1)
        );
        assert!(get_value(&d, "gnss.sigma_m").is_none());
        assert!(get_value(&d, "estimators.cascade.body_q.jerk_psd[3]").is_none());
        assert!(get_value(&d, "forcing[0].fx_n").is_none());
    }

    #[test]
    fn unknown_paths_name_the_valid_ones() {
        let mut d = doc();
        let e = apply_override(&mut d, "gnss.rate", Value::from(2)).unwrap_err();
        match &e {
            ConfigError::UnknownPath { path, valid } => {
                assert_eq!(path, "gnss.rate");
                assert!(valid.contains(&"gnss.rate_hz".to_string()));
            }
            other => panic!("wrong error {other:?}"),
        }
        assert!(e.to_string().contains("unknown config path `gnss.rate`"));
        assert!(e.to_string().contains("gnss.rate_hz"));
        assert!(apply_override(&mut d, "a..b", Value::from(1)).is_err());
        let e = apply_override(&mut d, "forcing[5].fx_n", Value::from(1)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "override `forcing[5].fx_n`: index 5 is out of range: `forcing` has 2 entries"
        );
    }

    #[test]
    fn assignments_parse_as_toml_or_bare_words() {
        let (k, v) = parse_override("gnss.rate_hz=2").unwrap();
        assert_eq!(k, "gnss.rate_hz");
        assert_eq!(v.as_integer(), Some(2));
        let (_, v) = parse_override("estimators.cascade.combination = inverse_variance").unwrap();
        assert_eq!(v.as_str(), Some("inverse_variance"));
        let (_, v) = parse_override("x = \"inf\"").unwrap();
        assert_eq!(v.as_str(), Some("inf"));
        let (_, v) = parse_override("x=inf").unwrap();
        assert_eq!(v.as_float(), Some(f64::INFINITY));
        let (_, v) = parse_override("metrics.steady_state_window_s=[8.0, 15.0]").unwrap();
        assert_eq!(v.as_array().map(|a| a.len()), Some(2));
        assert!(parse_override("no_equals_sign").is_err());
        assert!(parse_override("x=[1,").is_err());
    }
}
