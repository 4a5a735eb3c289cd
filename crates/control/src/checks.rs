//! The checks of what enters a controller, as [`ControlError`]s naming the argument: the
//! state's sizes and finiteness, the `Data` against the model, the model against the one the
//! controller was built for, the control period and the gains. A passing check allocates
//! nothing (messages are built only for an error).

use crate::error::ControlError;
use saffron_multibody::{Data, Model};
use saffron_tasks::mptc::all_finite;
use saffron_tasks::{Task, TaskGains, TaskReference};

/// `model` has the `nv` the controller's buffers were sized for, `data` was built for
/// `model`, `q` has `model.nq()` entries and `v` `model.nv()`.
pub(crate) fn check_sizes(
    built_nv: usize,
    model: &Model,
    data: &Data,
    q: &[f64],
    v: &[f64],
) -> Result<(), ControlError> {
    if model.nv() != built_nv {
        return Err(ControlError::ModelMismatch {
            expected: built_nv,
            got: model.nv(),
        });
    }
    data.check_shape(model)?;
    for (what, values, expected) in [("q", q, model.nq()), ("v", v, model.nv())] {
        if values.len() != expected {
            return Err(ControlError::WrongLength {
                what,
                expected,
                got: values.len(),
            });
        }
    }
    Ok(())
}

/// A cycle's state and references must be finite: the allocation would answer NaN with its
/// zero fallback, and the torques would hide why. `task_name(k)` names task `k` in the error.
pub(crate) fn check_finite_inputs(
    q: &[f64],
    v: &[f64],
    references: &[TaskReference],
    task_name: impl Fn(usize) -> String,
) -> Result<(), ControlError> {
    let first_bad = |name: &str, values: &[f64]| {
        if all_finite(values) {
            return None;
        }
        values
            .iter()
            .position(|value| !value.is_finite())
            .map(|i| ControlError::NonFiniteInput(format!("{name}[{i}]")))
    };
    if let Some(error) = first_bad("q", q).or_else(|| first_bad("v", v)) {
        return Err(error);
    }
    match references.iter().position(|r| !r.is_finite()) {
        Some(task) => Err(ControlError::NonFiniteInput(format!(
            "the reference of task {}",
            task_name(task)
        ))),
        None => Ok(()),
    }
}

/// A control period is finite and positive.
pub(crate) fn check_period(dt: f64) -> Result<(), ControlError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(ControlError::BadPeriod { dt })
    }
}

/// A gain `name` is finite.
pub(crate) fn check_gain(name: &str, value: f64) -> Result<(), ControlError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ControlError::NonFiniteGain {
            name: name.to_string(),
            value,
        })
    }
}

/// Each task's stiffness and damping have one finite entry per task row.
pub(crate) fn check_task_gains(
    model: &Model,
    tasks: &[(Task, TaskGains)],
) -> Result<(), ControlError> {
    for (task, gains) in tasks {
        for (what, values) in [("stiffness", &gains.stiffness), ("damping", &gains.damping)] {
            if values.len() != task.dim() {
                return Err(ControlError::GainLength {
                    task: task.describe(model),
                    what,
                    expected: task.dim(),
                    got: values.len(),
                });
            }
            if all_finite(values.as_slice()) {
                continue;
            }
            if let Some(row) = values.iter().position(|g| !g.is_finite()) {
                return Err(ControlError::NonFiniteGain {
                    name: format!("{what}[{row}] of task {}", task.describe(model)),
                    value: values[row],
                });
            }
        }
    }
    Ok(())
}
