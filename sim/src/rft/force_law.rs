//! Resistive force theory's force law for granular media: an element of the body moving
//! through the grains feels a force per unit length that depends on the angle ψ between its axis
//! and its velocity but not on its speed (granular drag is rate independent over 1–30 cm/s, test
//! 3 of the DEM validation) — a component against the velocity's part across the element,
//! `perp(ψ)`, and one against its part along it, `par(ψ)`. The two are tables over ψ ∈ [0°, 90°],
//! the DEM's drags (`calibrate-rft`) for a medium, an element's width and a depth. A law with a
//! `[fit]` (written by `calibrate-rft`) is read from its smooth fitted form ([`LawFit`]), whose
//! parameters and residuals it carries; one without it, from its table by linear interpolation.
//! Stored as TOML:
//!
//! ```toml
//! medium = "glass-3mm"
//! width_mm = 12.5
//! depth_mm = 25.0
//! source = "sandswim sim calibrate-rft --medium glass-3mm"
//! psi_deg = [0, 15, 30, 45, 60, 75, 90]
//! perp_n_per_m = [...]
//! par_n_per_m = [...]
//!
//! [fit]
//! c_s_n_per_m = 24.9
//! gamma = 3.1
//! ...
//! ```

pub use super::law_fit::LawFit;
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
    /// Drag (N) on one end face of the calibration element moving along its axis: the head's
    /// drag for a body of that cross-section moving head first (the swimmer's `head_drag`
    /// option adds it at the snout).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub head_drag_n: Option<f64>,
    /// The smooth law fitted to the table: when present, what the law gives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<LawFit>,
}

impl ForceLaw {
    /// Checks the table: angles increasing from 0° to 90°, forces finite and not negative, and
    /// by symmetry no force across an element moving along itself (perp(0°) = 0) nor along one
    /// moving across itself (par(90°) = 0) — which also keeps the force continuous in the
    /// velocity's direction.
    pub fn validate(&self, source: &str) -> Result<(), crate::SimError> {
        let n = self.psi_deg.len();
        if n < 2 || self.perp_n_per_m.len() != n || self.par_n_per_m.len() != n {
            return Err(law_error(source, "psi_deg, perp_n_per_m and par_n_per_m need the same length (at least 2)"));
        }
        if self.psi_deg[0] != 0.0 || self.psi_deg[n - 1] != 90.0 || self.psi_deg.windows(2).any(|w| w[1] <= w[0]) {
            return Err(law_error(source, "psi_deg must rise from 0 to 90"));
        }
        if self.perp_n_per_m.iter().chain(&self.par_n_per_m).any(|f| !f.is_finite() || *f < 0.0) {
            return Err(law_error(source, "forces must be finite and not negative"));
        }
        if self.perp_n_per_m[0] != 0.0 || self.par_n_per_m[n - 1] != 0.0 {
            return Err(law_error(source, "perp_n_per_m must start at 0 (ψ = 0°) and par_n_per_m end at 0 (ψ = 90°)"));
        }
        if let Some(f) = &self.fit {
            let p = [f.c_s_n_per_m, f.gamma, f.c_f_n_per_m, f.c_l_n_per_m];
            if p.iter().any(|v| !v.is_finite() || *v < 0.0) || f.gamma == 0.0 {
                return Err(law_error(
                    source,
                    "[fit]: c_s_n_per_m, c_f_n_per_m and c_l_n_per_m must be finite and not negative, gamma positive",
                ));
            }
        }
        Ok(())
    }

    pub fn from_toml(text: &str, source: &str) -> Result<ForceLaw, crate::SimError> {
        let law: ForceLaw = toml::from_str(text).map_err(|e| law_error(source, &e.to_string()))?;
        law.validate(source)?;
        Ok(law)
    }

    /// The law with its smooth form fitted to its table ([`LawFit::fit`]).
    pub fn fitted(mut self) -> Result<ForceLaw, crate::SimError> {
        let fit = LawFit::fit(&self.psi_deg, &self.perp_n_per_m, &self.par_n_per_m).map_err(|e| law_error(&self.source, &e))?;
        self.fit = Some(fit);
        Ok(self)
    }

    /// (perp, par) per unit length (N/m) at ψ (radians, folded into [0, π/2]).
    pub fn at(&self, psi: f64) -> (f64, f64) {
        if let Some(f) = &self.fit {
            return f.at(psi.abs().min(std::f64::consts::FRAC_PI_2));
        }
        self.table_at(psi)
    }

    /// (perp, par) from the table alone, by linear interpolation, as [`ForceLaw::at`] without a fit.
    pub fn table_at(&self, psi: f64) -> (f64, f64) {
        let deg = psi.abs().to_degrees().min(90.0);
        let k = self.psi_deg.partition_point(|&p| p <= deg).clamp(1, self.psi_deg.len() - 1);
        let (a, b) = (self.psi_deg[k - 1], self.psi_deg[k]);
        let u = ((deg - a) / (b - a)).clamp(0.0, 1.0);
        let lerp = |v: &[f64]| v[k - 1] + u * (v[k] - v[k - 1]);
        (lerp(&self.perp_n_per_m), lerp(&self.par_n_per_m))
    }

    /// The table prepared for fast reading: angles in radians, each segment's slopes, and for
    /// each of 256 equal cells of [0, π/2] the segment its start falls in.
    pub fn lookup(&self) -> Lookup {
        let psi: Vec<f64> = self.psi_deg.iter().map(|d| d.to_radians()).collect();
        let n = psi.len();
        let slope = |v: &[f64]| (1..n).map(|k| (v[k] - v[k - 1]) / (psi[k] - psi[k - 1])).collect::<Vec<f64>>();
        let cells = 256;
        let per_cell = cells as f64 / std::f64::consts::FRAC_PI_2;
        let cell_segment = (0..=cells).map(|c| (psi.partition_point(|&p| p <= c as f64 / per_cell).clamp(1, n - 1) - 1) as u16).collect();
        Lookup {
            perp_slope: slope(&self.perp_n_per_m),
            par_slope: slope(&self.par_n_per_m),
            psi,
            perp: self.perp_n_per_m.clone(),
            par: self.par_n_per_m.clone(),
            per_cell,
            cell_segment,
            fit: self.fit,
        }
    }

    /// Force per unit length (N/m) on an element with unit tangent `t` moving at `v` (any unit:
    /// only its direction matters), softened below the speed `v_soft` (same unit) so a body's
    /// force balance is smooth enough to solve: the force scales by |v| / (|v| + v_soft).
    pub fn force(&self, t: [f64; 2], v: [f64; 2], v_soft: f64) -> [f64; 2] {
        element_force(
            |across, along, speed| match &self.fit {
                Some(f) => {
                    let [perp, par, ..] = f.at_sin_cos(across / speed, along / speed);
                    (perp, par)
                }
                None => self.table_at(angle_of(across, along)),
            },
            t,
            v,
            v_soft,
        )
    }
}

/// The force per unit length on an element of unit tangent `t` moving at `v`, softened below
/// `v_soft`, with the law read by `at(|across|, |along|, speed)` (the velocity's components,
/// whose angle is ψ): `par` against the motion along the element, `perp` against the motion
/// across it (towards its normal n = (−t_y, t_x)).
#[inline]
fn element_force(at: impl Fn(f64, f64, f64) -> (f64, f64), t: [f64; 2], v: [f64; 2], v_soft: f64) -> [f64; 2] {
    let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if speed == 0.0 {
        return [0.0, 0.0];
    }
    let along = v[0] * t[0] + v[1] * t[1];
    let across = v[1] * t[0] - v[0] * t[1];
    let (perp, par) = at(across.abs(), along.abs(), speed);
    let soft = speed / (speed + v_soft);
    let (fa, fc) = (-par * along.signum() * soft, if across == 0.0 { 0.0 } else { -perp * across.signum() * soft });
    [fa * t[0] - fc * t[1], fa * t[1] + fc * t[0]]
}

/// A [`ForceLaw`] ready for the force balance's inner loop ([`ForceLaw::lookup`]): the same
/// values, read without a search.
#[derive(Clone, Debug)]
pub struct Lookup {
    psi: Vec<f64>,
    perp: Vec<f64>,
    par: Vec<f64>,
    perp_slope: Vec<f64>,
    par_slope: Vec<f64>,
    per_cell: f64,
    cell_segment: Vec<u16>,
    /// The law's smooth form, read instead of the table when present.
    fit: Option<LawFit>,
}

impl Lookup {
    /// (perp, par) (N/m) at ψ ∈ [0, π/2] (radians), as [`ForceLaw::at`].
    #[inline]
    pub fn at(&self, psi: f64) -> (f64, f64) {
        let psi = psi.clamp(0.0, std::f64::consts::FRAC_PI_2);
        if let Some(f) = &self.fit {
            return f.at(psi);
        }
        let mut k = self.cell_segment[((psi * self.per_cell) as usize).min(self.cell_segment.len() - 1)] as usize;
        // A breakpoint inside the cell: the next segment.
        if k + 2 < self.psi.len() && psi > self.psi[k + 1] {
            k += 1;
        }
        let d = psi - self.psi[k];
        (self.perp[k] + d * self.perp_slope[k], self.par[k] + d * self.par_slope[k])
    }

    /// As [`ForceLaw::force`].
    #[inline]
    pub fn force(&self, t: [f64; 2], v: [f64; 2], v_soft: f64) -> [f64; 2] {
        element_force(
            |across, along, speed| {
                let [perp, par, ..] = self.with_slope(across, along, speed);
                (perp, par)
            },
            t,
            v,
            v_soft,
        )
    }

    /// (perp, par, dperp/dψ, dpar/dψ) at the angle of a velocity with components `across`,
    /// `along` (both ≥ 0) and magnitude `speed`: the fit's, from ψ's sine and cosine, or the
    /// table's.
    #[inline]
    fn with_slope(&self, across: f64, along: f64, speed: f64) -> [f64; 4] {
        match &self.fit {
            Some(f) => f.at_sin_cos(across / speed, along / speed),
            None => self.at_with_slope(angle_of(across, along)),
        }
    }

    /// (perp, par, dperp/dψ, dpar/dψ) at ψ ∈ [0, π/2]: the table's value and its segment's slope.
    #[inline]
    fn at_with_slope(&self, psi: f64) -> [f64; 4] {
        let psi = psi.clamp(0.0, std::f64::consts::FRAC_PI_2);
        let mut k = self.cell_segment[((psi * self.per_cell) as usize).min(self.cell_segment.len() - 1)] as usize;
        if k + 2 < self.psi.len() && psi > self.psi[k + 1] {
            k += 1;
        }
        let d = psi - self.psi[k];
        [self.perp[k] + d * self.perp_slope[k], self.par[k] + d * self.par_slope[k], self.perp_slope[k], self.par_slope[k]]
    }

    /// [`Lookup::force`] and its derivative with respect to the velocity, ∂f_m/∂v_k (N/m per
    /// unit of `v`), for Newton's method on a body's force balance. Along the element (a = v·t)
    /// and across it (c = v·n) the force is f_a = −par(ψ) sgn(a) σ, f_c = −perp(ψ) sgn(c) σ with
    /// ψ = atan2(|c|, |a|) and σ = s / (s + v_soft); ∂ψ/∂a = −|c| sgn(a) / s², ∂ψ/∂c =
    /// |a| sgn(c) / s², ∂σ/∂(a, c) = v_soft (a, c) / (s (s + v_soft)²). The sign switches do not
    /// break the derivative: par vanishes where a does and perp where c does (a valid table).
    #[inline]
    pub fn force_and_jacobian(&self, t: [f64; 2], v: [f64; 2], v_soft: f64) -> ([f64; 2], [[f64; 2]; 2]) {
        let s2 = v[0] * v[0] + v[1] * v[1];
        if s2 == 0.0 {
            return ([0.0; 2], [[0.0; 2]; 2]);
        }
        let s = s2.sqrt();
        let n = [-t[1], t[0]];
        let (a, c) = (v[0] * t[0] + v[1] * t[1], v[0] * n[0] + v[1] * n[1]);
        let (aa, ca) = (a.abs(), c.abs());
        let [perp, par, dperp, dpar] = self.with_slope(ca, aa, s);
        let inv = 1.0 / (s + v_soft);
        let soft = s * inv;
        let dsoft = v_soft * inv * inv / s;
        // The signs: where a (or c) is 0, par (or perp) is too, so either sign serves.
        let (sa, sc) = (a.signum(), c.signum());
        let (fa, fc) = (-par * sa * soft, -perp * sc * soft);
        // ∂(f_a, f_c)/∂(a, c), the signs' squares taken out.
        let k = soft / s2;
        let j_aa = dpar * ca * k - par * dsoft * aa;
        let j_ac = -sa * (sc * dpar * aa * k + par * dsoft * c);
        let j_ca = sc * (sa * dperp * ca * k - perp * dsoft * a);
        let j_cc = -dperp * aa * k - perp * dsoft * ca;
        // Back to x, y: f = f_a t + f_c n, with a = v·t and c = v·n: J = [t n] J_ac [t n]ᵀ.
        let f = [fa * t[0] + fc * n[0], fa * t[1] + fc * n[1]];
        let u = [j_aa * t[0] + j_ac * n[0], j_aa * t[1] + j_ac * n[1]];
        let w = [j_ca * t[0] + j_cc * n[0], j_ca * t[1] + j_cc * n[1]];
        let jac = [[t[0] * u[0] + n[0] * w[0], t[0] * u[1] + n[0] * w[1]], [t[1] * u[0] + n[1] * w[0], t[1] * u[1] + n[1] * w[1]]];
        (f, jac)
    }
}

/// atan2(y, x) for y, x ≥ 0 (not both 0), to 4·10⁻⁸ rad: the polynomial of Abramowitz & Stegun
/// 4.4.49 on [0, 1] and π/2 − atan(x/y) above it — a sixth of libm's cost in the force balance,
/// whose solves call it for every element several times per instant.
#[inline]
fn angle_of(y: f64, x: f64) -> f64 {
    const A: [f64; 8] = [
        0.999_999_332_9,
        -0.333_298_560_5,
        0.199_465_359_9,
        -0.139_085_335_1,
        0.096_420_044_1,
        -0.055_909_886_1,
        0.021_861_228_8,
        -0.004_054_058_0,
    ];
    let (small, big) = if y <= x { (y, x) } else { (x, y) };
    if big == 0.0 {
        return 0.0;
    }
    let r = small / big;
    let r2 = r * r;
    let mut p = A[7];
    for &c in A[..7].iter().rev() {
        p = p * r2 + c;
    }
    let a = p * r;
    if y <= x {
        a
    } else {
        std::f64::consts::FRAC_PI_2 - a
    }
}

fn law_error(source: &str, message: &str) -> crate::SimError {
    crate::SimError::ForceLaw { file: source.to_string(), message: message.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ForceLaw {
        ForceLaw {
            medium: "m".into(),
            width_mm: 10.0,
            depth_mm: 20.0,
            source: "test".into(),
            psi_deg: vec![0.0, 45.0, 90.0],
            perp_n_per_m: vec![0.0, 40.0, 60.0],
            par_n_per_m: vec![20.0, 15.0, 0.0],
            head_drag_n: None,
            fit: None,
        }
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
        // At 45°: both, the table's point (ψ read to 4e-8 rad: ~2e-6 N/m here).
        let f = l.force([1.0, 0.0], [1.0, 1.0], 0.0);
        assert!((f[0] + 15.0).abs() < 1e-5 && (f[1] + 40.0).abs() < 1e-5, "{f:?}");
        // Speed independent, and a power never positive.
        let g = l.force([0.6, 0.8], [0.3, -0.1], 0.0);
        let h = l.force([0.6, 0.8], [30.0, -10.0], 0.0);
        assert!((g[0] - h[0]).abs() < 1e-9 && (g[1] - h[1]).abs() < 1e-9);
        assert!(g[0] * 0.3 + g[1] * -0.1 < 0.0);
        let (perp, par) = l.at(30f64.to_radians());
        assert!((perp - 40.0 * 30.0 / 45.0).abs() < 1e-12 && (par - (20.0 - 5.0 * 30.0 / 45.0)).abs() < 1e-12);
    }

    #[test]
    fn the_fast_angle_is_atan2() {
        let mut worst: f64 = 0.0;
        for k in 0..=20_000 {
            let a = std::f64::consts::FRAC_PI_2 * k as f64 / 20_000.0;
            let (y, x) = (3.0 * a.sin(), 3.0 * a.cos());
            worst = worst.max((angle_of(y.abs(), x.abs()) - y.abs().atan2(x.abs())).abs());
        }
        assert!(worst < 5e-8, "{worst}");
        assert_eq!(angle_of(0.0, 0.0), 0.0);
    }

    /// The lookup gives the table's values, breakpoints off its cells included.
    #[test]
    fn the_lookup_reads_the_table() {
        let mut l = law();
        l.psi_deg = vec![0.0, 13.7, 45.0, 90.0];
        l.perp_n_per_m = vec![0.0, 31.0, 40.0, 60.0];
        l.par_n_per_m = vec![20.0, 19.0, 15.0, 0.0];
        let fast = l.lookup();
        for k in 0..=9000 {
            let psi = (k as f64 / 100.0).to_radians();
            let (a, b) = (l.at(psi), fast.at(psi));
            assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9, "ψ = {psi}: {a:?} vs {b:?}");
        }
        let (t, v) = ([0.6, 0.8], [0.3, -0.1]);
        let (a, b) = (l.force(t, v, 0.01), fast.force(t, v, 0.01));
        assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
    }

    /// The analytic derivative matches central differences of the force, away from the
    /// table's kinks.
    #[test]
    fn the_force_derivative_is_the_force_s_slope() {
        let fast = law().lookup();
        the_jacobian_is_the_slope_of(&fast, |t, v| fast.force(t, v, 0.01), 1e-12);
    }

    /// At a few velocities of an element along (0.6, 0.8): `fast`'s force with its Jacobian is
    /// `force` (to `tol`), and the Jacobian is the central difference of `fast`'s force.
    fn the_jacobian_is_the_slope_of(fast: &Lookup, force: impl Fn([f64; 2], [f64; 2]) -> [f64; 2], tol: f64) {
        let t = [0.6, 0.8];
        for v in [[0.3, -0.1], [-2.0, 0.7], [0.05, 0.9], [1.0, -1.3]] {
            let (f, j) = fast.force_and_jacobian(t, v, 0.01);
            let plain = force(t, v);
            assert!((f[0] - plain[0]).abs() < tol && (f[1] - plain[1]).abs() < tol, "{f:?} {plain:?}");
            for k in 0..2 {
                let h = 1e-6;
                let (mut up, mut down) = (v, v);
                up[k] += h;
                down[k] -= h;
                let (fu, fd) = (fast.force(t, up, 0.01), fast.force(t, down, 0.01));
                for m in 0..2 {
                    let slope = (fu[m] - fd[m]) / (2.0 * h);
                    assert!((j[m][k] - slope).abs() < 1e-4 * (1.0 + slope.abs()), "v {v:?}: ∂f{m}/∂v{k} {} vs {slope}", j[m][k]);
                }
            }
        }
    }

    /// A law with its fit is read from the fit — by [`ForceLaw::at`], the lookup and the force
    /// balance's derivative alike — and keeps it through TOML.
    #[test]
    fn a_fitted_law_is_read_from_its_smooth_form() {
        let l = law().fitted().unwrap();
        let f = l.fit.unwrap();
        let fast = l.lookup();
        for k in 0..=90 {
            let psi = (k as f64).to_radians();
            let (a, b, c) = (l.at(psi), fast.at(psi), f.at(psi));
            assert!((a.0 - c.0).abs() < 1e-12 && (a.1 - c.1).abs() < 1e-12 && (b.0 - c.0).abs() < 1e-12 && (b.1 - c.1).abs() < 1e-12);
        }
        // Off the nodes it is the fit, not the table's straight line.
        let (fit_22, table_22) = (l.at(22.5f64.to_radians()), l.table_at(22.5f64.to_radians()));
        assert!((fit_22.0 - table_22.0).abs() > 1.0, "{fit_22:?} {table_22:?}");
        the_jacobian_is_the_slope_of(&fast, |t, v| l.force(t, v, 0.01), 1e-9);
        let text = toml::to_string(&l).unwrap();
        assert!(text.contains("[fit]"), "{text}");
        assert_eq!(ForceLaw::from_toml(&text, "x.toml").unwrap(), l);
        let bad = text.replace(&format!("gamma = {}", f.gamma), "gamma = -1.0");
        assert!(ForceLaw::from_toml(&bad, "x.toml").err().unwrap().to_string().contains("[fit]"));
    }

    #[test]
    fn tables_round_trip_and_bad_ones_are_refused() {
        let l = law();
        let text = toml::to_string(&l).unwrap();
        assert_eq!(ForceLaw::from_toml(&text, "x.toml").unwrap(), l);
        let bad = text.replace("psi_deg = [0.0, 45.0, 90.0]", "psi_deg = [0.0, 45.0, 80.0]");
        let err = ForceLaw::from_toml(&bad, "x.toml").err().unwrap().to_string();
        assert!(err.contains("x.toml") && err.contains("0 to 90"), "{err}");
        let asymmetric = ForceLaw { perp_n_per_m: vec![1.0, 40.0, 60.0], ..l };
        assert!(asymmetric.validate("y").err().unwrap().to_string().contains("perp_n_per_m must start at 0"));
    }
}
