//! The columns a run records: what each is ([`Column`]), their order and names for one plant and
//! one controller ([`Columns`]).
//!
//! The order is the controller's ([`SimController::layout`]). The default, for any controller,
//! is the common core `t, x1, x2, y, r, y_d (if it has a reference model), u_nc, u`, the
//! controller's own signals, `closed`, then the plant's extras (further states and derived
//! quantities, e.g. the reactor's `v`, `c_bi`). The paper's controller keeps the columns
//! `timeseries.csv` has always had ([`PAPER_COLUMNS`], then the extras).

use crate::controller::SimController;
use crate::plant::Plant;
use crate::record::Row;

/// The columns of a paper-controller run before the plant's extras, in order.
pub const PAPER_COLUMNS: [&str; 21] = [
    "t", "x1", "x2", "x1_hat", "x2_hat", "theta1", "theta2", "y_d", "r", "e1", "e2", "u_nc", "u",
    "T1", "T1f", "x2df", "f_v1", "yd_dot", "delta1", "delta2", "closed",
];

/// One recorded quantity of a [`Row`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Column {
    /// Time, `t`.
    T,
    /// Plant state `x{i+1}`.
    X(usize),
    /// The measured output y = x1, `y`.
    Y,
    /// The command, `r`.
    R,
    /// The reference-model output, `y_d` (NaN for a controller without one).
    YD,
    /// The unsaturated control, `u_nc`.
    UNc,
    /// The applied input, `u`.
    U,
    /// The controller's own signal `i` ([`SimController::signal_names`]).
    Own(usize),
    /// True δ1, `delta1`.
    Delta1,
    /// True δ2, `delta2`.
    Delta2,
    /// 1 when the loop is closed, `closed`.
    Closed,
    /// The plant's extra `i` ([`Plant::extra_names`]).
    Extra(usize),
}

impl Column {
    /// The default layout: `t, x1, x2, y, r, [y_d], u_nc, u`, the `n_own` own signals,
    /// `closed`, the `n_extras` extras.
    #[must_use]
    pub fn default_layout(has_reference: bool, n_own: usize, n_extras: usize) -> Vec<Column> {
        let mut v = vec![Column::T, Column::X(0), Column::X(1), Column::Y, Column::R];
        if has_reference {
            v.push(Column::YD);
        }
        v.extend([Column::UNc, Column::U]);
        v.extend((0..n_own).map(Column::Own));
        v.push(Column::Closed);
        v.extend((0..n_extras).map(Column::Extra));
        v
    }

    /// The value of this column in `row` (NaN for an index the row does not have).
    #[must_use]
    pub fn value(self, row: &Row<'_>) -> f64 {
        let at = |s: &[f64], i: usize| s.get(i).copied().unwrap_or(f64::NAN);
        match self {
            Column::T => row.t,
            Column::X(i) => at(row.x, i),
            Column::Y => at(row.x, 0),
            Column::R => row.r,
            Column::YD => row.core.y_d.unwrap_or(f64::NAN),
            Column::UNc => row.core.u_nc,
            Column::U => row.core.u,
            Column::Own(i) => at(row.own, i),
            Column::Delta1 => row.delta1,
            Column::Delta2 => row.delta2,
            Column::Closed => {
                if row.closed {
                    1.0
                } else {
                    0.0
                }
            }
            Column::Extra(i) => at(row.extras, i),
        }
    }
}

/// The columns of one run: a plant and a controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    names: Vec<String>,
    layout: Vec<Column>,
    own: Vec<&'static str>,
    extras: Vec<&'static str>,
    paper_signals: bool,
}

impl Columns {
    /// The columns of `ctrl` on `plant`.
    #[must_use]
    pub fn new(plant: &dyn Plant, ctrl: &dyn SimController) -> Self {
        let own = ctrl.signal_names().to_vec();
        let extras = plant.extra_names().to_vec();
        let layout = ctrl.layout(extras.len());
        let names = layout
            .iter()
            .map(|c| match *c {
                Column::T => "t".to_string(),
                Column::X(i) => format!("x{}", i + 1),
                Column::Y => "y".into(),
                Column::R => "r".into(),
                Column::YD => "y_d".into(),
                Column::UNc => "u_nc".into(),
                Column::U => "u".into(),
                Column::Own(i) => own.get(i).copied().unwrap_or("own").to_string(),
                Column::Delta1 => "delta1".into(),
                Column::Delta2 => "delta2".into(),
                Column::Closed => "closed".into(),
                Column::Extra(i) => extras.get(i).copied().unwrap_or("extra").to_string(),
            })
            .collect();
        Self {
            names,
            layout,
            own,
            extras,
            paper_signals: ctrl.has_paper_signals(),
        }
    }

    /// Column names, in order.
    #[must_use]
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// What each column is, in order.
    #[must_use]
    pub fn layout(&self) -> &[Column] {
        &self.layout
    }

    /// The controller's own signal names, in the order of [`Row::own`].
    #[must_use]
    pub fn own(&self) -> &[&'static str] {
        &self.own
    }

    /// The plant's extra names, in the order of [`Row::extras`].
    #[must_use]
    pub fn extras(&self) -> &[&'static str] {
        &self.extras
    }

    /// Index of the own signal `name` in [`Row::own`].
    #[must_use]
    pub fn own_index(&self, name: &str) -> Option<usize> {
        self.own.iter().position(|n| *n == name)
    }

    /// True when the controller has the paper's signals (the claims of Theorems 1–2 apply).
    #[must_use]
    pub fn has_paper_signals(&self) -> bool {
        self.paper_signals
    }

    /// The values of `row` in column order, passed to `f` one by one.
    pub fn for_each_value(&self, row: &Row<'_>, mut f: impl FnMut(f64)) {
        for c in &self.layout {
            f(c.value(row));
        }
    }
}
