//! One `[[axis]]`: a path with `values` or a `range`, or a linked axis of
//! `cells`, resolved and checked against the base scenario.

use super::doc::*;
use super::*;
use vdbench_types::portable;

/// An axis's parts before its values are checked.
struct Resolved {
    column: String,
    label: String,
    values: Vec<Value>,
    overrides: Vec<Vec<(String, Value)>>,
    keys: Vec<String>,
}

pub(super) fn resolve_axis(
    src: &SourceDoc,
    i: usize,
    a: &AxisToml,
    base_doc: &DocumentMut,
) -> Result<AxisPlan, SweepError> {
    let here = format!("axis[{i}]");
    let given = [a.values.is_some(), a.range.is_some(), a.cells.is_some()]
        .iter()
        .filter(|&&g| g)
        .count();
    if given != 1 {
        return Err(invalid_at(
            src,
            &here,
            "<a table>",
            "a table with exactly one of `values`, `range` or `cells`",
        ));
    }
    let scale = a.scale.unwrap_or_default();
    let Resolved {
        column,
        label,
        values,
        overrides,
        keys,
    } = match &a.cells {
        Some(cells) => linked_axis(src, &here, a, cells, base_doc)?,
        None => path_axis(src, &here, a, base_doc)?,
    };

    let texts: Vec<String> = values.iter().map(value_text).collect();
    for (j, t) in texts.iter().enumerate() {
        if let Some(k) = texts[..j].iter().position(|o| o == t) {
            return Err(invalid_at(
                src,
                &keys[j],
                t,
                format!("distinct from the other values of the axis (value {k} is the same)"),
            ));
        }
    }
    let numbers: Option<Vec<f64>> = if a.cells.is_some() {
        None
    } else {
        values.iter().map(numeric).collect()
    };
    if scale == AxisScale::Log {
        let ok = numbers.as_ref().is_some_and(|n| n.iter().all(|&x| x > 0.0));
        if !ok {
            return Err(invalid_at(
                src,
                &format!("{here}.scale"),
                "\"log\"",
                "\"linear\" for this axis: a log scale needs numbers > 0",
            ));
        }
    }
    Ok(AxisPlan {
        column,
        label,
        values: texts,
        numeric: numbers,
        scale,
        overrides,
        keys,
    })
}

/// The inclusive range at `key` (see the module docs' Decision).
pub(super) fn range_values(src: &SourceDoc, key: &str) -> Result<Vec<Value>, SweepError> {
    let part = |name: &str| -> Result<&Value, SweepError> {
        value_at(src, &format!("{key}.{name}"))
            .ok_or_else(|| invalid_at(src, key, "<a table>", format!("a table with `{name}`")))
    };
    let (start, stop, step) = (part("start")?, part("stop")?, part("step")?);
    let bad = |what: &str| invalid_at(src, key, "", what.to_string());
    if let (Value::Integer(a), Value::Integer(b), Value::Integer(s)) = (start, stop, step) {
        let (a, b, s) = (*a.value(), *b.value(), *s.value());
        if s <= 0 {
            return Err(invalid_at(
                src,
                &format!("{key}.step"),
                "",
                "an integer > 0",
            ));
        }
        if b < a {
            return Err(invalid_at(
                src,
                &format!("{key}.stop"),
                "",
                format!(">= start ({a})"),
            ));
        }
        let span = b
            .checked_sub(a)
            .ok_or_else(|| bad("a range whose length fits in 64 bits"))?;
        if span % s != 0 {
            return Err(invalid_at(
                src,
                &format!("{key}.stop"),
                "",
                format!("start + a whole number of steps: {a} + k·{s}"),
            ));
        }
        let count = span / s + 1;
        if count as u64 > MAX_RANGE_VALUES as u64 {
            return Err(bad(&format!(
                "at most {MAX_RANGE_VALUES} values (this range has {count})"
            )));
        }
        return Ok((0..count).map(|k| Value::from(a + k * s)).collect());
    }
    let num = |v: &Value, name: &str| -> Result<f64, SweepError> {
        numeric(v).ok_or_else(|| invalid_at(src, &format!("{key}.{name}"), "", "a finite number"))
    };
    let (a, b, s) = (num(start, "start")?, num(stop, "stop")?, num(step, "step")?);
    if s <= 0.0 {
        return Err(invalid_at(src, &format!("{key}.step"), "", "a number > 0"));
    }
    if b < a {
        return Err(invalid_at(
            src,
            &format!("{key}.stop"),
            "",
            format!(">= start ({})", format_f64(a)),
        ));
    }
    // Decimals of the shortest form of each number (Display never uses an
    // exponent for f64).
    let decimals = |x: f64| format!("{x}").split_once('.').map_or(0, |(_, f)| f.len());
    let d = decimals(a).max(decimals(b)).max(decimals(s));
    const MAX_DECIMALS: usize = 12;
    if d > MAX_DECIMALS {
        return Err(bad(&format!(
            "numbers with at most {MAX_DECIMALS} decimals (the values are computed from integers)"
        )));
    }
    let scale = portable::powi(10f64, d as i32);
    let to_int = |x: f64| -> Option<i64> {
        let y = (x * scale).round();
        // Exactly representable integers only (|y| < 2^53).
        (y.abs() < 9.007_199_254_740_992e15).then_some(y as i64)
    };
    let (Some(ai), Some(bi), Some(si)) = (to_int(a), to_int(b), to_int(s)) else {
        return Err(bad("numbers small enough to scale to exact integers"));
    };
    if si == 0 {
        return Err(invalid_at(src, &format!("{key}.step"), "", "a number > 0"));
    }
    if (bi - ai) % si != 0 {
        return Err(invalid_at(
            src,
            &format!("{key}.stop"),
            "",
            format!(
                "start + a whole number of steps: {} + k·{}",
                format_f64(a),
                format_f64(s)
            ),
        ));
    }
    let count = (bi - ai) / si + 1;
    if count as u64 > MAX_RANGE_VALUES as u64 {
        return Err(bad(&format!(
            "at most {MAX_RANGE_VALUES} values (this range has {count})"
        )));
    }
    // Integer numerator / power of ten: the division is correctly rounded,
    // so each value is the double nearest to its decimal.
    Ok((0..count)
        .map(|k| Value::from((ai + k * si) as f64 / scale))
        .collect())
}

/// A linked axis: each cell has a label and sets one or more paths.
fn linked_axis(
    src: &SourceDoc,
    here: &str,
    a: &AxisToml,
    cells: &[LinkedCellToml],
    base_doc: &DocumentMut,
) -> Result<Resolved, SweepError> {
    if a.path.is_some() {
        return Err(invalid_at(
            src,
            &format!("{here}.path"),
            "",
            "absent on a linked axis (each cell's `set` names its paths)",
        ));
    }
    let Some(name) = a.name.clone() else {
        let (line, column, _) = position(src, here);
        return Err(ConfigError::MissingKey {
            file: src.file().to_string(),
            line,
            column,
            key: format!("{here}.name"),
        }
        .into());
    };
    if cells.is_empty() {
        return Err(invalid_at(
            src,
            &format!("{here}.cells"),
            "[]",
            "a non-empty array",
        ));
    }
    let mut labels = Vec::new();
    let mut overrides = Vec::new();
    let mut keys = Vec::new();
    for j in 0..cells.len() {
        let cell_key = format!("{here}.cells[{j}]");
        let label_v = value_at(src, &format!("{cell_key}.label"))
            .and_then(|v| v.as_str())
            .unwrap_or("")
            .to_string();
        if label_v.trim().is_empty() {
            return Err(invalid_at(
                src,
                &format!("{cell_key}.label"),
                "\"\"",
                "a non-empty label",
            ));
        }
        let set = inline_set(src, &[&format!("{cell_key}.set")])?;
        if set.is_empty() {
            return Err(invalid_at(
                src,
                &format!("{cell_key}.set"),
                "{}",
                "a table of at least one \"config.path\" = value",
            ));
        }
        let mut doc = base_doc.clone();
        for (path, value, key) in &set {
            apply_override(&mut doc, path, value.clone()).map_err(|e| positioned(src, key, e))?;
        }
        labels.push(Value::from(label_v.as_str()));
        overrides.push(set.iter().map(|(p, v, _)| (p.clone(), v.clone())).collect());
        keys.push(format!("{cell_key}.label"));
    }
    Ok(Resolved {
        column: name.clone(),
        label: name,
        values: labels,
        overrides,
        keys,
    })
}

/// An axis over one path: `values` or a `range`.
fn path_axis(
    src: &SourceDoc,
    here: &str,
    a: &AxisToml,
    base_doc: &DocumentMut,
) -> Result<Resolved, SweepError> {
    let Some(path) = a.path.clone() else {
        let (line, column, _) = position(src, here);
        return Err(ConfigError::MissingKey {
            file: src.file().to_string(),
            line,
            column,
            key: format!("{here}.path"),
        }
        .into());
    };
    // Path check once per axis (apply_override names the valid paths).
    let valid = scenario_paths();
    if !valid.contains(&template_of(&path)) {
        return Err(positioned(
            src,
            &format!("{here}.path"),
            ConfigError::UnknownPath {
                path: path.clone(),
                valid,
            },
        ));
    }
    let (values, keys) = if a.values.is_some() {
        let arr = value_at(src, &format!("{here}.values")).and_then(|v| v.as_array());
        let values: Vec<Value> = arr
            .map(|a| a.iter().map(clean).collect())
            .unwrap_or_default();
        if values.is_empty() {
            return Err(invalid_at(
                src,
                &format!("{here}.values"),
                "[]",
                "a non-empty array",
            ));
        }
        let keys = (0..values.len())
            .map(|j| format!("{here}.values[{j}]"))
            .collect();
        (values, keys)
    } else {
        let values = range_values(src, &format!("{here}.range"))?;
        let keys = vec![format!("{here}.range"); values.len()];
        (values, keys)
    };
    let mut doc = base_doc.clone();
    apply_override(&mut doc, &path, values[0].clone())
        .map_err(|e| positioned(src, &format!("{here}.path"), e))?;
    let overrides = values
        .iter()
        .map(|v| vec![(path.clone(), v.clone())])
        .collect();
    let label = a.name.clone().unwrap_or_else(|| path.clone());
    Ok(Resolved {
        column: path,
        label,
        values,
        overrides,
        keys,
    })
}
