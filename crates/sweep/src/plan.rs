//! A sweep as planned: what the sweep file says of its runs and outputs,
//! with its axes and cells. Generic in what an axis and a cell carry, so
//! that it is written once for both sides: the sweep file's loader
//! (`vdbench_config::sweepfile`) keeps each axis's overrides and each
//! cell's scenario; the report (`vdbench_study::sweep_report`), which may
//! not depend on config, reads a plain view of the same plan
//! ([`SweepPlan::view`]).

use std::path::PathBuf;

use crate::engine::{Cell, Grid};

/// What a plan needs of an axis.
pub trait PlanAxis {
    /// The number of values on the axis.
    fn n_values(&self) -> usize;
}

/// What a plan needs of a cell to make the engine's grid.
pub trait PlanCell {
    /// What one run of the cell does ([`Cell::spec`]).
    type Spec;
    /// The cell in the engine's grid.
    fn grid_cell(&self) -> Cell<Self::Spec>;
}

/// A validated sweep: its runs, outputs, axes and cells.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPlan<A, C> {
    /// Sweep name (a safe directory name).
    pub name: String,
    /// Free-text description.
    pub description: String,
    /// The sweep file as named in messages.
    pub file: String,
    /// The base scenario file (resolved against the sweep file's folder).
    pub base: PathBuf,
    /// Runs per cell.
    pub runs: usize,
    /// Seed of run 0 (run i uses `seed + i`).
    pub seed: u64,
    /// Estimator names, in output order.
    pub estimators: Vec<String>,
    /// Metrics of the tables, in column order.
    pub metrics: Vec<String>,
    /// Reference estimators of the paired differences (may be empty).
    pub references: Vec<String>,
    /// Axis whose first value every other value is compared with, per seed.
    pub paired_axis: Option<usize>,
    /// Estimators drawn on the plots (all by default).
    pub plot_estimators: Vec<String>,
    /// The axes, outermost first.
    pub axes: Vec<A>,
    /// The cells, first axis outermost.
    pub cells: Vec<C>,
}

impl<A, C> SweepPlan<A, C> {
    /// The same plan with each axis seen through `axis` and each cell
    /// through `cell` (the report's view of a loaded sweep file).
    pub fn view<'a, A2, C2>(
        &'a self,
        axis: impl FnMut(&'a A) -> A2,
        cell: impl FnMut(&'a C) -> C2,
    ) -> SweepPlan<A2, C2> {
        SweepPlan {
            name: self.name.clone(),
            description: self.description.clone(),
            file: self.file.clone(),
            base: self.base.clone(),
            runs: self.runs,
            seed: self.seed,
            estimators: self.estimators.clone(),
            metrics: self.metrics.clone(),
            references: self.references.clone(),
            paired_axis: self.paired_axis,
            plot_estimators: self.plot_estimators.clone(),
            axes: self.axes.iter().map(axis).collect(),
            cells: self.cells.iter().map(cell).collect(),
        }
    }
}

impl<A: PlanAxis, C> SweepPlan<A, C> {
    /// The index of the cell at `coords` (first axis outermost).
    pub fn cell_index(&self, coords: &[usize]) -> usize {
        coords
            .iter()
            .zip(&self.axes)
            .fold(0, |acc, (&c, a)| acc * a.n_values() + c)
    }
}

impl<A, C: PlanCell> SweepPlan<A, C> {
    /// The engine's grid: one [`Cell`] per cell.
    pub fn grid(&self) -> Grid<C::Spec> {
        Grid {
            cells: self.cells.iter().map(PlanCell::grid_cell).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Axis(usize);
    impl PlanAxis for Axis {
        fn n_values(&self) -> usize {
            self.0
        }
    }

    #[test]
    fn cells_count_first_axis_outermost_and_views_keep_the_rest() {
        let plan = SweepPlan {
            name: "s".into(),
            description: String::new(),
            file: "s.toml".into(),
            base: PathBuf::from("base.toml"),
            runs: 2,
            seed: 7,
            estimators: vec!["cascade".into()],
            metrics: vec![],
            references: vec![],
            paired_axis: None,
            plot_estimators: vec![],
            axes: vec![Axis(2), Axis(3)],
            cells: vec![(); 6],
        };
        // (1, 2) → 1·3 + 2.
        assert_eq!(plan.cell_index(&[1, 2]), 5);
        let view = plan.view(|a| a.0 * 10, |_| "c");
        assert_eq!(view.axes, [20, 30]);
        assert_eq!((view.runs, view.seed, view.cells.len()), (2, 7, 6));
    }
}
