//! How many harmonics of the undulation a window of frames resolves. The body's recoil (the
//! centroid's wobble about its mean path, the phase and offset of the body's origin) is periodic
//! at the undulation frequency, with harmonics; models fit as many as the sampling supports.

/// Harmonics of ω (up to `max`) that `frames` frames over `span_s` seconds resolve: harmonic h
/// needs more than 2h + 1 frames per cycle (Nyquist, with one to spare), each of the
/// `params_per_harmonic` terms of harmonics 1..h two frames, and the window at least
/// `min_frames` (with fewer, a slow first harmonic trades places with the trend it sits on).
pub fn resolved(frames: usize, span_s: f64, omega: f64, max: usize, params_per_harmonic: usize, min_frames: usize) -> usize {
    let cycles = span_s * omega.abs() / std::f64::consts::TAU;
    let per_cycle = if cycles > 0.0 { frames.saturating_sub(1) as f64 / cycles } else { 0.0 };
    if frames < min_frames {
        return 0;
    }
    (1..=max).take_while(|&h| per_cycle > 2.0 * h as f64 + 1.0 && frames >= 2 * params_per_harmonic * h).last().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn fewer_harmonics_when_sampled_coarsely() {
        let w = std::f64::consts::TAU;
        // 83 frames per cycle, 2 cycles: all four.
        assert_eq!(super::resolved(167, 2.0 / 3.0, 3.0 * w, 4, 4, 16), 4);
        // 8 frames per cycle, 2 cycles: Nyquist allows three, 16 frames carry two.
        assert_eq!(super::resolved(17, 2.0, w, 4, 4, 16), 2);
        // 6 frames per cycle: harmonics 1 and 2 (6 > 2h + 1 for h ≤ 2); none in a short window.
        assert_eq!(super::resolved(13, 2.0, w, 4, 1, 8), 2);
        assert_eq!(super::resolved(13, 2.0, w, 4, 4, 16), 0);
        // 4 frames per cycle: one harmonic at most.
        assert_eq!(super::resolved(17, 4.0, w, 4, 4, 16), 1);
    }
}
