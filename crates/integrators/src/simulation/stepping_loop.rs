//! The one stepping loop both schedules run: propose a step, take it against the work
//! bounds, try it, accept or reject it. What differs between a fixed dt and error control is
//! the [`Controller`]: a fixed dt proposes `dt` (the last step landing on `t_end`) and always
//! accepts; an embedded pair proposes from its error estimate and may reject.
use crate::StepError;

/// What became of a tried step.
pub(crate) enum Tried {
    /// Accepted: the run is at `t_new`.
    Accepted {
        /// Time after the step (s).
        t_new: f64,
    },
    /// Rejected: try again from the same time.
    Rejected,
    /// The run stops here (a failure or a non-finite state, recorded by the controller).
    Stopped,
}

/// One schedule's steps as the loop drives them.
pub(crate) trait Controller {
    /// The step to try from `t` and whether it lands on `t_end`; `None`: the run is over.
    fn propose(&mut self, t: f64) -> Option<(f64, bool)>;
    /// Take one attempt of `h` from `t` against the work bounds.
    fn bound(&mut self, t: f64, h: f64) -> Result<(), StepError>;
    /// Record why the run stopped before `t_end`.
    fn fail(&mut self, failure: StepError);
    /// Try the step of `h` from `t` (`last`: it lands on `t_end`) and accept or reject it:
    /// the divergence watch and the observer see every accepted state.
    fn try_step(&mut self, t: f64, h: f64, last: bool) -> Tried;
    /// After the last step, the run at `t`: close what is still open.
    fn finish(&mut self, t: f64);
}

/// Run `controller` from `t0` to its end; returns the time reached.
pub(crate) fn step_loop(controller: &mut impl Controller, t0: f64) -> f64 {
    let mut t = t0;
    while let Some((h, last)) = controller.propose(t) {
        if let Err(failure) = controller.bound(t, h) {
            controller.fail(failure);
            break;
        }
        match controller.try_step(t, h, last) {
            Tried::Accepted { t_new } => t = t_new,
            Tried::Rejected => {}
            Tried::Stopped => break,
        }
    }
    controller.finish(t);
    t
}
