//! When a grain pressed by a body counts as crushed. A body pushing through a bed presses its
//! grains with what the bed's force chains push back, loads that scale with the grains' own
//! weight; a grain caught between surfaces closing on it (a body bent tighter than its width
//! folds its inside onto itself, [`crate::bend`]; a bare joint's wedge closes,
//! [`super::joint_cap`]) takes whatever load the closing needs, without bound, and its reaction
//! kicks the body.
//!
//! The mark was set on the thesis' 3 mm glass: an overlap of [`GLASS_MARK`] of a radius, over ten
//! times the < 0.4 % the thesis keeps its glass to (§3.2). Here it is the load that overlap
//! carries, counted in the grain's weight (3 800 weights), and a grain of any medium counts as
//! crushed past the overlap at which it carries as many of its own weights (contact law eq. 2,
//! F = k δ^{3/2}). In the glass that is the 5 % mark unchanged; in the thesis' 6 mm plastic, ten
//! times softer, 26 %. A fixed fraction called the plastic's pressed grains crushed: the robot's
//! block head presses grains 5–8 % steadily and 10.7 % at most — at most ~1 000 of their weights,
//! as the sandfish's sound runs in glass press theirs (2 % of a radius: ~1 100 weights).

use sandswim_dem::media::Medium;

/// The overlap (fraction of a radius) past which a grain of the thesis' 3 mm glass counts as
/// crushed.
pub const GLASS_MARK: f64 = 0.05;

const G: f64 = 9.81;

/// A grain's weight (N) in a medium (its nominal diameter).
fn weight(m: &Medium) -> f64 {
    m.density_kg_m3 * std::f64::consts::PI / 6.0 * m.diameter_m.powi(3) * G
}

/// The load on a grain (N) at an overlap of `fraction` of its radius against a body.
fn load(m: &Medium, fraction: f64) -> f64 {
    m.particle_body.k * (fraction * 0.5 * m.diameter_m).powf(1.5)
}

/// The crushing load in grain weights: what [`GLASS_MARK`] carries in the thesis' glass.
pub fn crushing_load_in_weights() -> f64 {
    let glass = Medium::glass_3mm();
    load(&glass, GLASS_MARK) / weight(&glass)
}

/// The grain–body overlap (a fraction of the grain's radius) that carries the crushing load in
/// a grain of `medium`.
pub fn crushing_overlap(medium: &Medium) -> f64 {
    let f = crushing_load_in_weights() * weight(medium);
    (f / medium.particle_body.k).powf(2.0 / 3.0) / (0.5 * medium.diameter_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The glass keeps its 5 %; the plastic, ten times softer and less than half as dense but
    /// twice the size (8.4 times the weight), marks at 26 %; a harder plastic marks shallower.
    #[test]
    fn the_mark_is_one_load_in_grain_weights() {
        let w = crushing_load_in_weights();
        assert!((w - 3792.0).abs() < 5.0, "{w} weights");
        assert!((crushing_overlap(&Medium::glass_3mm()) - GLASS_MARK).abs() < 1e-12);
        let plastic = Medium::plastic_6mm();
        let mark = crushing_overlap(&plastic);
        assert!((mark - 0.259).abs() < 0.002, "plastic {mark}");
        assert!((load(&plastic, mark) / weight(&plastic) - w).abs() < 1e-6 * w);
        let mut hard = plastic.clone();
        hard.particle_body.k *= 8.0;
        assert!((crushing_overlap(&hard) - mark / 4.0).abs() < 1e-12);
    }
}
