//! The plot of one sweep metric against the last axis: 95 % CI bars, one
//! line per estimator (and per value of the other axes), the `ins-ekf`
//! model steady state as a reference line for the RMSEs.

use std::path::Path;

use anyhow::Result;
use vdbench_plot::{sweep_figure, SweepAxis, SweepLine, SWEEP_SIZE_PX};
use vdbench_sweep::Table;

use super::SweepLayout;

/// Which bound column belongs on a metric's plot.
fn bound_column(metric: &str) -> Option<usize> {
    match metric {
        "pos_rmse_m" => Some(0),
        "dr_rmse_m" => Some(1),
        "vel_rmse_mps" => Some(2),
        _ => None,
    }
}

/// `(x, mean, ci_low, ci_high)` of a sweep plot.
type PlotPoint = (f64, f64, f64, f64);
/// `(estimator, coordinates of the other axes, points)`.
type PlotLine = (String, Vec<usize>, Vec<PlotPoint>);

/// One plot: the metric against the last axis; one line per estimator and
/// per combination of the other axes (an estimator the other axes do not
/// change gets one line).
pub fn plot_metric(
    plan: &SweepLayout<'_>,
    table: &Table,
    metric: &str,
    bounds: &[[f64; 4]],
    base: &Path,
) -> Result<vdbench_plot::FigureFiles> {
    let last = plan.axes.len() - 1;
    let x_axis = &plan.axes[last];
    let x_of = |coord: usize| -> f64 {
        match &x_axis.numeric {
            Some(n) => n[coord],
            None => coord as f64,
        }
    };
    let axis = match (&x_axis.numeric, x_axis.log_scale) {
        (Some(_), true) => SweepAxis::Log10,
        (Some(_), false) => SweepAxis::Linear,
        (None, _) => SweepAxis::Categorical(
            x_axis
                .values
                .iter()
                .enumerate()
                .map(|(i, v)| (i as f64, v.clone()))
                .collect(),
        ),
    };
    let group_label = |coords: &[usize]| -> String {
        plan.axes[..last]
            .iter()
            .zip(coords)
            .map(|(a, &c)| format!("{} = {}", a.label, a.values[c]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // (estimator, group coords) → points in x order.
    let mut lines: Vec<PlotLine> = Vec::new();
    for r in table
        .rows
        .iter()
        .filter(|r| r.metric == metric && plan.plot_estimators.contains(&r.estimator))
    {
        let coords = &plan.cells[r.cell].coords;
        let group = coords[..last].to_vec();
        let point = (
            x_of(coords[last]),
            r.summary.mean,
            r.summary.ci_low,
            r.summary.ci_high,
        );
        match lines
            .iter_mut()
            .find(|(e, g, _)| e == &r.estimator && g == &group)
        {
            Some((_, _, pts)) => pts.push(point),
            None => lines.push((r.estimator.clone(), group, vec![point])),
        }
    }
    let mut out = estimator_lines(plan, lines, &group_label);
    let reference = bound_lines(plan, metric, bounds, &x_of, &group_label, &mut out);
    let caption = format!(
        "sweep {}: {} vs {} — base {}, {} runs per cell (same seeds), mean and 95 % CI",
        plan.name,
        metric,
        x_axis.label,
        plan.base.display(),
        plan.runs
    );
    Ok(sweep_figure(
        base,
        &caption,
        &x_axis.label,
        metric,
        &out,
        reference,
        &axis,
        SWEEP_SIZE_PX,
    )?)
}

/// The bits of a line's points (lines are equal when their bits are).
fn bits(pts: &[PlotPoint]) -> Vec<[u64; 4]> {
    pts.iter()
        .map(|p| [p.0.to_bits(), p.1.to_bits(), p.2.to_bits(), p.3.to_bits()])
        .collect()
}

/// One line per estimator where the other axes do not change it, else
/// one per combination of the other axes.
fn estimator_lines(
    plan: &SweepLayout<'_>,
    lines: Vec<PlotLine>,
    group_label: &dyn Fn(&[usize]) -> String,
) -> Vec<SweepLine> {
    let mut out: Vec<SweepLine> = Vec::new();
    let mut estimators: Vec<&String> = Vec::new();
    for (e, _, _) in &lines {
        if !estimators.contains(&e) {
            estimators.push(e);
        }
    }
    for est in estimators {
        let mine: Vec<&PlotLine> = lines.iter().filter(|(e, _, _)| e == est).collect();
        let same = mine.windows(2).all(|w| bits(&w[0].2) == bits(&w[1].2));
        if same {
            out.push(SweepLine {
                label: est.clone(),
                points: mine[0].2.clone(),
            });
        } else {
            for (e, g, pts) in mine {
                // With one estimator on the plot, the other axes name the line.
                let label = if plan.plot_estimators.len() == 1 {
                    group_label(g)
                } else {
                    format!("{e} ({})", group_label(g))
                };
                out.push(SweepLine {
                    label,
                    points: pts.clone(),
                });
            }
        }
    }
    out
}

/// The bound on a metric's plot: a reference line when every cell has the
/// same one (returned), else lines of their own (pushed onto `out`, without
/// CI bars).
fn bound_lines(
    plan: &SweepLayout<'_>,
    metric: &str,
    bounds: &[[f64; 4]],
    x_of: &dyn Fn(usize) -> f64,
    group_label: &dyn Fn(&[usize]) -> String,
    out: &mut Vec<SweepLine>,
) -> Option<(&'static str, f64)> {
    let last = plan.axes.len() - 1;
    // The bound: a reference line when every cell has the same one, else a
    // line of its own (without CI bars).
    let mut reference = None;
    if let Some(col) = bound_column(metric) {
        let vals: Vec<f64> = bounds.iter().map(|b| b[col]).collect();
        let finite = vals.iter().all(|v| v.is_finite());
        if finite && vals.windows(2).all(|w| w[0] == w[1]) {
            reference = vals.first().map(|&v| ("ins-ekf model steady state", v));
        } else if finite {
            let mut groups: Vec<(Vec<usize>, Vec<PlotPoint>)> = Vec::new();
            for (c, v) in plan.cells.iter().zip(&vals) {
                let g = c.coords[..last].to_vec();
                let p = (x_of(c.coords[last]), *v, f64::NAN, f64::NAN);
                match groups.iter_mut().find(|(gg, _)| gg == &g) {
                    Some((_, pts)) => pts.push(p),
                    None => groups.push((g, vec![p])),
                }
            }
            let same = groups.windows(2).all(|w| bits(&w[0].1) == bits(&w[1].1));
            if same {
                out.push(SweepLine {
                    label: "ins-ekf model steady state".into(),
                    points: groups[0].1.clone(),
                });
            } else {
                for (g, pts) in groups {
                    out.push(SweepLine {
                        label: format!("ins-ekf model steady state ({})", group_label(&g)),
                        points: pts,
                    });
                }
            }
        }
    }
    reference
}
