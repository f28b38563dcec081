//! Standard errors of a least-squares fit whose residuals are correlated along the body and in
//! time: the sandwich (JᵀJ)⁻¹ Jᵀ Σ J (JᵀJ)⁻¹ with Σ = σ² R_t ⊗ R_s, each R an AR(1)
//! correlation (ρ^|i−j|) estimated from the residuals' lag-one correlation. Unlike one inflation
//! factor for every parameter — the correlation's long-run variance, right for a constant
//! regressor — it weighs each parameter's own regressor: a term that changes sign along the body
//! averages the correlated errors out faster than an offset does.

/// R·v in place for the AR(1) correlation matrix R_ij = ρ^|i−j| (O(n): a forward and a
/// backward recursion, their sum less v).
pub fn apply_correlation(v: &mut [f64], rho: f64) {
    let n = v.len();
    if n < 2 || rho == 0.0 {
        return;
    }
    let mut fwd = v.to_vec();
    for i in 1..n {
        fwd[i] += rho * fwd[i - 1];
    }
    let mut back = 0.0;
    for i in (0..n).rev() {
        back = v[i] + rho * back;
        let own = v[i];
        v[i] = fwd[i] + back - own;
    }
}

/// Σ/σ² applied to a field stored frame by frame (`frames × stations`, station fastest).
pub fn apply_separable(field: &mut [f64], stations: usize, rho_s: f64, rho_t: f64) {
    let frames = field.len() / stations;
    for f in 0..frames {
        apply_correlation(&mut field[f * stations..(f + 1) * stations], rho_s);
    }
    let mut col = vec![0.0; frames];
    for s in 0..stations {
        for f in 0..frames {
            col[f] = field[f * stations + s];
        }
        apply_correlation(&mut col, rho_t);
        for f in 0..frames {
            field[f * stations + s] = col[f];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correlation_matches_the_dense_matrix() {
        let v: Vec<f64> = (0..9).map(|i| (i as f64 * 0.7).sin() + 0.3).collect();
        let rho: f64 = 0.62;
        let dense: Vec<f64> = (0..9).map(|i| (0..9).map(|j| rho.powi((i - j as i32).abs()) * v[j]).sum()).collect();
        let mut fast = v.clone();
        apply_correlation(&mut fast, rho);
        for (a, b) in fast.iter().zip(&dense) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
    }
}
