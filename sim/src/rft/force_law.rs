//! Resistive force theory's force law for granular media: an element of the body moving
//! through the grains feels a force per unit length that depends on the angle ψ between its axis
//! and its velocity but not on its speed (granular drag is rate independent over 1–30 cm/s, test
//! 3 of the DEM validation) — a component against the velocity's part across the element,
//! `perp(ψ)`, and one against its part along it, `par(ψ)`. The two are tables over ψ ∈ [0°, 90°],
//! read with linear interpolation; they come from drag tests in the DEM (`calibrate-rft`) for a
//! medium, an element's width and a depth, and are stored as TOML:
//!
//! ```toml
//! medium = "glass-3mm"
//! width_mm = 12.5
//! depth_mm = 25.0
//! source = "sandswim sim calibrate-rft --medium glass-3mm"
//! psi_deg = [0, 15, 30, 45, 60, 75, 90]
//! perp_n_per_m = [...]
//! par_n_per_m = [...]
//! ```

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceLaw {
    pub medium: String,
    pub width_mm: f64,
    pub depth_mm: f64,
    /// The command that made the table.
    pub source: String,
    pub psi_deg: Vec<f64>,
    pub perp_n_per_m: Vec<f64>,
    pub par_n_per_m: Vec<f64>,
}

impl ForceLaw {
    /// Checks the table: angles increasing from 0° to 90°, forces finite and not negative, and
    /// by symmetry no force across an element moving along itself (perp(0°) = 0) nor along one
    /// moving across itself (par(90°) = 0) — which also keeps the force continuous in the
    /// velocity's direction.
    pub fn validate(&self, source: &str) -> Result<(), String> {
        let n = self.psi_deg.len();
        if n < 2 || self.perp_n_per_m.len() != n || self.par_n_per_m.len() != n {
            return Err(format!("{source}: psi_deg, perp_n_per_m and par_n_per_m need the same length (at least 2)"));
        }
        if self.psi_deg[0] != 0.0 || self.psi_deg[n - 1] != 90.0 || self.psi_deg.windows(2).any(|w| w[1] <= w[0]) {
            return Err(format!("{source}: psi_deg must rise from 0 to 90"));
        }
        if self.perp_n_per_m.iter().chain(&self.par_n_per_m).any(|f| !f.is_finite() || *f < 0.0) {
            return Err(format!("{source}: forces must be finite and not negative"));
        }
        if self.perp_n_per_m[0] != 0.0 || self.par_n_per_m[n - 1] != 0.0 {
            return Err(format!("{source}: perp_n_per_m must start at 0 (ψ = 0°) and par_n_per_m end at 0 (ψ = 90°)"));
        }
        Ok(())
    }

    pub fn from_toml(text: &str, source: &str) -> Result<ForceLaw, String> {
        let law: ForceLaw = toml::from_str(text).map_err(|e| format!("{source}: {e}"))?;
        law.validate(source)?;
        Ok(law)
    }

    /// (perp, par) per unit length (N/m) at ψ (radians, folded into [0, π/2]).
    pub fn at(&self, psi: f64) -> (f64, f64) {
        let deg = psi.abs().to_degrees().min(90.0);
        let k = self.psi_deg.partition_point(|&p| p <= deg).clamp(1, self.psi_deg.len() - 1);
        let (a, b) = (self.psi_deg[k - 1], self.psi_deg[k]);
        let u = ((deg - a) / (b - a)).clamp(0.0, 1.0);
        let lerp = |v: &[f64]| v[k - 1] + u * (v[k] - v[k - 1]);
        (lerp(&self.perp_n_per_m), lerp(&self.par_n_per_m))
    }

    /// Force per unit length (N/m) on an element with unit tangent `t` moving at `v` (any unit:
    /// only its direction matters), softened below the speed `v_soft` (same unit) so a body's
    /// force balance is smooth enough to solve: the force scales by |v| / (|v| + v_soft).
    pub fn force(&self, t: [f64; 2], v: [f64; 2], v_soft: f64) -> [f64; 2] {
        let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if speed == 0.0 {
            return [0.0, 0.0];
        }
        let along = v[0] * t[0] + v[1] * t[1];
        let across = [v[0] - along * t[0], v[1] - along * t[1]];
        let across_len = (across[0] * across[0] + across[1] * across[1]).sqrt();
        let psi = across_len.atan2(along.abs());
        let (perp, par) = self.at(psi);
        let soft = speed / (speed + v_soft);
        let sign = along.signum();
        let mut f = [-par * sign * t[0] * soft, -par * sign * t[1] * soft];
        if across_len > 0.0 {
            f[0] -= perp * across[0] / across_len * soft;
            f[1] -= perp * across[1] / across_len * soft;
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ForceLaw {
        ForceLaw { medium: "m".into(), width_mm: 10.0, depth_mm: 20.0, source: "test".into(), psi_deg: vec![0.0, 45.0, 90.0], perp_n_per_m: vec![0.0, 40.0, 60.0], par_n_per_m: vec![20.0, 15.0, 0.0] }
    }

    #[test]
    fn forces_oppose_the_motion_and_follow_the_table() {
        let l = law();
        // Sliding along its axis: only the axial force, against the motion.
        let f = l.force([1.0, 0.0], [2.0, 0.0], 0.0);
        assert!((f[0] + 20.0).abs() < 1e-12 && f[1].abs() < 1e-12);
        // Broadside: only the normal force.
        let f = l.force([1.0, 0.0], [0.0, -3.0], 0.0);
        assert!(f[0].abs() < 1e-12 && (f[1] - 60.0).abs() < 1e-12);
        // At 45°: both, halfway in the table between its points at 22.5°... here exactly 45°.
        let f = l.force([1.0, 0.0], [1.0, 1.0], 0.0);
        assert!((f[0] + 15.0).abs() < 1e-9 && (f[1] + 40.0).abs() < 1e-9, "{f:?}");
        // Speed independent, and a power never positive.
        let g = l.force([0.6, 0.8], [0.3, -0.1], 0.0);
        let h = l.force([0.6, 0.8], [30.0, -10.0], 0.0);
        assert!((g[0] - h[0]).abs() < 1e-9 && (g[1] - h[1]).abs() < 1e-9);
        assert!(g[0] * 0.3 + g[1] * -0.1 < 0.0);
        let (perp, par) = l.at(30f64.to_radians());
        assert!((perp - 40.0 * 30.0 / 45.0).abs() < 1e-12 && (par - (20.0 - 5.0 * 30.0 / 45.0)).abs() < 1e-12);
    }

    #[test]
    fn tables_round_trip_and_bad_ones_are_refused() {
        let l = law();
        let text = toml::to_string(&l).unwrap();
        assert_eq!(ForceLaw::from_toml(&text, "x.toml").unwrap(), l);
        let bad = text.replace("psi_deg = [0.0, 45.0, 90.0]", "psi_deg = [0.0, 45.0, 80.0]");
        let err = ForceLaw::from_toml(&bad, "x.toml").err().unwrap();
        assert!(err.contains("x.toml") && err.contains("0 to 90"), "{err}");
        let asymmetric = ForceLaw { perp_n_per_m: vec![1.0, 40.0, 60.0], ..l };
        assert!(asymmetric.validate("y").err().unwrap().contains("perp_n_per_m must start at 0"));
    }
}
