//! Observed robots (`control = "observed"`): what refuses to act on them, and how it says so.
//!
//! An observed robot has no QP variables, so every task, contact and constraint that would
//! write its accelerations cannot exist. They look robots up through
//! [`QpContext::robot_index`](crate::qp::task::QpContext::robot_index), which only finds
//! controlled robots, and the contact resolution, which does the same: they then fail with
//! their usual `no robot named '…'`. [`explain_observed`] turns that message into one that
//! says why, at load (the manifest's dry update) and in a step alike.

use super::Robot;
use crate::controller::StepError;

/// The error with any `no robot named 'X'` about an observed robot `X` replaced by a message
/// that says `X` is observed and what may name it; other errors unchanged.
pub fn explain_observed(error: StepError, robots: &[Robot]) -> StepError {
    let rewrite = |message: &mut String| {
        if let Some(r) = robots
            .iter()
            .filter(|r| r.is_observed())
            .find(|r| *message == format!("no robot named '{}'", r.name))
        {
            *message = format!(
                "robot '{}' is observed (`control = \"observed\"`): it has no QP variables, \
                 so no task, contact or constraint but a collision constraint can act on it",
                r.name
            );
        }
    };
    match error {
        StepError::Update(mut u) => {
            rewrite(&mut u.message);
            StepError::Update(u)
        }
        StepError::Contact(mut c) => {
            rewrite(&mut c.message);
            StepError::Contact(c)
        }
        other => other,
    }
}
