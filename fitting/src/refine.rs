//! One-dimensional refinement after a grid search: Brent's method (argmin's `BrentOpt`,
//! parabolic steps guarded by golden sections) on the bracket around the grid's best point.

use argmin::core::{CostFunction, Error, Executor, State, TerminationReason, TerminationStatus};
use argmin::solver::brent::BrentOpt;

/// A closure as argmin's cost function.
struct Cost<F>(F);

impl<F: Fn(f64) -> f64> CostFunction for Cost<F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, Error> {
        Ok((self.0)(*x))
    }
}

/// Where the refinement ended: the minimiser, its cost, the iterations taken and whether Brent's
/// tolerance was met (rather than the iteration cap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    pub x: f64,
    pub cost: f64,
    pub iterations: u64,
    pub converged: bool,
}

/// Iterations Brent may take: far more than a smooth minimum needs (15–25).
const MAX_ITERATIONS: u64 = 200;

/// The minimum of `f` in `[lo, hi]` (a bracket holding one minimum), to √ε of the minimiser
/// relative, or 10⁻¹² of the bracket absolute.
pub fn minimum_in(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> Refined {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let solver = BrentOpt::new(lo, hi).set_tolerance(f64::EPSILON.sqrt(), 1e-12 * (hi - lo).max(f64::MIN_POSITIVE));
    let result = Executor::new(Cost(f), solver)
        .configure(|state| state.max_iters(MAX_ITERATIONS))
        .run()
        .expect("a cost that cannot fail gives a run that cannot fail");
    let state = result.state();
    Refined {
        x: *state.get_best_param().expect("Brent evaluates the bracket's first point"),
        cost: state.get_best_cost(),
        iterations: state.get_iter(),
        converged: state.get_termination_status() == &TerminationStatus::Terminated(TerminationReason::SolverConverged),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_smooth_minimum_in_few_steps() {
        let r = minimum_in(|x| (x - 0.3).powi(2) + 0.1 * (x - 0.3).powi(4), -1.0, 2.0);
        assert!((r.x - 0.3).abs() < 1e-7, "{r:?}");
        assert!(r.converged && r.iterations < 30, "{r:?}");
    }

    #[test]
    fn a_minimum_at_the_bracket_edge_is_approached() {
        let r = minimum_in(|x| x, 1.0, 2.0);
        assert!((r.x - 1.0).abs() < 1e-6, "{r:?}");
    }
}
