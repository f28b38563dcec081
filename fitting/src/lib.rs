//! Fitting: mid-lines to the numbers the thesis reports — A, λ, f, v_w, v_x, η, ξ, A/λ — with
//! standard errors, the thesis' acceptance rules, and cross-run statistics.
//!
//! Modules: [`midline_series`] (a run's mid-lines as read from `midlines.csv`), [`sinusoid`]
//! (one frame's fit), [`traveling_wave`] (the joint spatiotemporal fit), [`centroid_path`]
//! (forward speed and straightness), [`bouts`] (stretches of undulation between rests), [`beat`] (whether the beat is steady), [`c_bend`] (C-starts, flagged and left out),
//! [`groups`] (cross-run statistics), [`run_fit`] (a run's whole fit and acceptance),
//! [`marker_fit`] (marker-only runs), [`side_view`] (depth, pitch and entry from a side view).

pub mod ar1_sandwich;
pub mod beat;
pub mod bouts;
pub mod c_bend;
pub mod centroid_path;
pub mod error;
pub mod groups;
pub mod harmonics;
pub mod marker_fit;
pub mod midline_series;
pub mod periodogram;
pub mod refine;
pub mod run_fit;
pub mod side_view;
pub mod sinusoid;
pub mod traveling_wave;

pub use error::FitError;
pub use marker_fit::{fit_markers, MarkerFit, MarkerSeries};
pub use midline_series::MidlineSeries;
pub use run_fit::{fit_run, fit_run_in_medium, Acceptance, Estimate, RunFit, WindowFit};
