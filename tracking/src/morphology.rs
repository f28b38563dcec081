//! Binary morphology on 0/1 masks: 3×3 dilation and erosion, and closing.

/// 3×3 dilation of a `w × h` mask.
pub fn dilate(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let mut v = 0;
            'n: for yy in y0..=y1 {
                for xx in x0..=x1 {
                    if m[yy * w + xx] != 0 {
                        v = 1;
                        break 'n;
                    }
                }
            }
            out[y * w + x] = v;
        }
    }
    out
}

/// 3×3 erosion (outside the image counts as set, so borders do not eat the mask).
pub fn erode(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
            let mut v = 1;
            'n: for yy in y0..=y1 {
                for xx in x0..=x1 {
                    if m[yy * w + xx] == 0 {
                        v = 0;
                        break 'n;
                    }
                }
            }
            out[y * w + x] = v;
        }
    }
    out
}

/// Closing: fills one-pixel holes and notches.
pub fn close(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    erode(&dilate(m, w, h), w, h)
}
