//! Polylines in the image plane: distances and lengths that tracking and fitting both take.

/// The distance from `q` to the polyline `line` (its nearest segment; the point itself when
/// `line` has one point).
pub fn distance_to_polyline(q: [f64; 2], line: &[[f64; 2]]) -> f64 {
    if line.len() == 1 {
        return (q[0] - line[0][0]).hypot(q[1] - line[0][1]);
    }
    line.windows(2)
        .map(|w| {
            let (d, e) = ([w[1][0] - w[0][0], w[1][1] - w[0][1]], [q[0] - w[0][0], q[1] - w[0][1]]);
            let u = ((d[0] * e[0] + d[1] * e[1]) / (d[0] * d[0] + d[1] * d[1]).max(1e-18)).clamp(0.0, 1.0);
            (e[0] - u * d[0]).hypot(e[1] - u * d[1])
        })
        .fold(f64::INFINITY, f64::min)
}

/// The length of a polyline: the sum of its segments.
pub fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_to_the_nearest_segment() {
        let l = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert!((distance_to_polyline([5.0, 3.0], &l) - 3.0).abs() < 1e-12);
        assert!((distance_to_polyline([13.0, 5.0], &l) - 3.0).abs() < 1e-12);
        assert!((distance_to_polyline([-3.0, -4.0], &l) - 5.0).abs() < 1e-12);
        assert!((polyline_length(&l) - 20.0).abs() < 1e-12);
    }
}
