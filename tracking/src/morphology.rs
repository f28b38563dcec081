//! Binary morphology on 0/1 masks with square structuring elements, separable: a running count
//! of set pixels along rows then columns, so the cost does not grow with the radius.

/// One pass along rows (`horizontal`) or columns: out = 1 where the window of ±r holds at least
/// `need(window_len)` set pixels. Outside the image counts as `outside`.
fn pass(m: &[u8], w: usize, h: usize, r: usize, horizontal: bool, outside: u8, dilate: bool) -> Vec<u8> {
    if r == 1 && w >= 2 && h >= 2 {
        return pass3(m, w, h, horizontal, outside, dilate);
    }
    if !horizontal {
        return vertical_pass(m, w, h, r, outside, dilate);
    }
    let mut out = vec![0u8; w * h];
    let win = 2 * r + 1;
    let o = outside as usize;
    // Row by row on slices (the hot loop of every segmentation: no per-pixel index closure).
    for (src, dst) in m.chunks_exact(w).zip(out.chunks_exact_mut(w)) {
        // Count over the window [i − r, i + r], outside pixels included as `outside`.
        let mut count: usize = src.iter().take(r + 1).map(|&v| v as usize).sum::<usize>() + (r + 1).saturating_sub(w) * o + r * o;
        for i in 0..w {
            dst[i] = if dilate { (count > 0) as u8 } else { (count == win) as u8 };
            count += src.get(i + r + 1).map_or(o, |&v| v as usize);
            count -= if i >= r { src[i - r] as usize } else { o };
        }
    }
    out
}

/// A pass with r = 1 (every 3×3 closing of every segmentation): each pixel with its two
/// neighbours OR-ed (dilation) or AND-ed (erosion) as bytes, written once (no zeroing), in
/// loops the compiler vectorises.
fn pass3(m: &[u8], w: usize, h: usize, horizontal: bool, outside: u8, dilate: bool) -> Vec<u8> {
    let op = |a: u8, b: u8, c: u8| if dilate { a | b | c } else { a & b & c };
    let mut out = Vec::with_capacity(w * h);
    if horizontal {
        for row in m.chunks_exact(w) {
            out.push(op(outside, row[0], row[1]));
            out.extend(row.windows(3).map(|t| op(t[0], t[1], t[2])));
            out.push(op(row[w - 2], row[w - 1], outside));
        }
    } else {
        let edge = vec![outside; w];
        for y in 0..h {
            let above = if y > 0 { &m[(y - 1) * w..y * w] } else { &edge[..] };
            let below = if y + 1 < h { &m[(y + 1) * w..(y + 2) * w] } else { &edge[..] };
            let cur = &m[y * w..(y + 1) * w];
            out.extend(above.iter().zip(cur).zip(below).map(|((a, b), c)| op(*a, *b, *c)));
        }
    }
    out
}

/// The column pass, done row by row with a count per column (memory order, no strides).
fn vertical_pass(m: &[u8], w: usize, h: usize, r: usize, outside: u8, dilate: bool) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    let win = (2 * r + 1) as u16;
    let o = outside as u16;
    let row = |y: isize| -> Option<&[u8]> { (y >= 0 && (y as usize) < h).then(|| &m[y as usize * w..(y as usize + 1) * w]) };
    let mut count = vec![0u16; w];
    for y in -(r as isize)..=(r as isize) {
        match row(y) {
            Some(rw) => count.iter_mut().zip(rw).for_each(|(c, v)| *c += *v as u16),
            None => count.iter_mut().for_each(|c| *c += o),
        }
    }
    for y in 0..h {
        let dst = &mut out[y * w..(y + 1) * w];
        if dilate {
            dst.iter_mut().zip(&count).for_each(|(d, c)| *d = (*c > 0) as u8);
        } else {
            dst.iter_mut().zip(&count).for_each(|(d, c)| *d = (*c == win) as u8);
        }
        let (enter, leave) = (y as isize + r as isize + 1, y as isize - r as isize);
        match row(enter) {
            Some(rw) => count.iter_mut().zip(rw).for_each(|(c, v)| *c += *v as u16),
            None => count.iter_mut().for_each(|c| *c += o),
        }
        match row(leave) {
            Some(rw) => count.iter_mut().zip(rw).for_each(|(c, v)| *c -= *v as u16),
            None => count.iter_mut().for_each(|c| *c -= o),
        }
    }
    out
}

/// The part of mask `m` (`w` wide) inside `r`, row by row.
pub fn crop(m: &[u8], w: usize, r: crate::gray::Rect) -> Vec<u8> {
    (r.y0..r.y1).flat_map(|y| m[y * w + r.x0..y * w + r.x1].iter().copied()).collect()
}

/// The smallest rectangle holding every set pixel of `m` (`w` wide), or `None` for an empty mask.
pub fn bounding_box(m: &[u8], w: usize, h: usize) -> Option<crate::gray::Rect> {
    let rows = |y: &usize| m[y * w..(y + 1) * w].contains(&1);
    let y0 = (0..h).find(rows)?;
    let y1 = (0..h).rev().find(rows)? + 1;
    let (mut x0, mut x1) = (w, 0);
    for row in m[y0 * w..y1 * w].chunks_exact(w) {
        if let Some(a) = row.iter().position(|&v| v == 1) {
            x0 = x0.min(a);
            x1 = x1.max(row.iter().rposition(|&v| v == 1).unwrap_or(a) + 1);
        }
    }
    Some(crate::gray::Rect { x0, y0, x1, y1 })
}

/// Dilation by a (2r+1)² square.
pub fn dilate_r(m: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    pass(&pass(m, w, h, r, true, 0, true), w, h, r, false, 0, true)
}

/// Erosion by a (2r+1)² square (outside the image counts as set, so borders do not eat the mask).
pub fn erode_r(m: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    pass(&pass(m, w, h, r, true, 1, false), w, h, r, false, 1, false)
}

/// 3×3 dilation.
pub fn dilate(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    dilate_r(m, w, h, 1)
}

/// 3×3 erosion.
pub fn erode(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    erode_r(m, w, h, 1)
}

/// Closing: fills one-pixel holes and notches.
pub fn close(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    erode(&dilate(m, w, h), w, h)
}

/// Closing by a (2r+1)² square: seals gaps and notches up to 2r pixels wide.
pub fn close_r(m: &[u8], w: usize, h: usize, r: usize) -> Vec<u8> {
    erode_r(&dilate_r(m, w, h, r), w, h, r)
}

/// The mask with its holes filled: unset regions not connected (through 4-neighbours) to the
/// image's border are set.
pub fn fill_holes(m: &[u8], w: usize, h: usize) -> Vec<u8> {
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = Vec::new();
    let reach = |i: usize, outside: &mut Vec<bool>, stack: &mut Vec<usize>| {
        if m[i] == 0 && !outside[i] {
            outside[i] = true;
            stack.push(i);
        }
    };
    for x in 0..w {
        reach(x, &mut outside, &mut stack);
        reach((h - 1) * w + x, &mut outside, &mut stack);
    }
    for y in 0..h {
        reach(y * w, &mut outside, &mut stack);
        reach(y * w + w - 1, &mut outside, &mut stack);
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        if x > 0 {
            reach(i - 1, &mut outside, &mut stack);
        }
        if x + 1 < w {
            reach(i + 1, &mut outside, &mut stack);
        }
        if y > 0 {
            reach(i - w, &mut outside, &mut stack);
        }
        if y + 1 < h {
            reach(i + w, &mut outside, &mut stack);
        }
    }
    m.iter().zip(&outside).map(|(&v, &o)| (v == 1 || !o) as u8).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holes_are_filled_and_bays_are_not() {
        // A ring with a hole at (2, 2), and a bay at (4, 1)–(4, 2) open to the top border.
        let rows = ["0000000", "0111010", "0101010", "0111110", "0000000"];
        let m: Vec<u8> = rows.iter().flat_map(|r| r.bytes().map(|b| b - b'0')).collect();
        let f = fill_holes(&m, 7, 5);
        assert_eq!(f[2 * 7 + 2], 1, "the enclosed hole");
        assert_eq!((f[7 + 4], f[2 * 7 + 4]), (0, 0), "the bay open to the top border stays open");
        assert_eq!(f.iter().map(|&v| v as usize).sum::<usize>(), m.iter().map(|&v| v as usize).sum::<usize>() + 1);
    }

    /// Brute-force square dilation and erosion against the separable versions.
    #[test]
    fn separable_matches_brute_force() {
        // A window wider than the image included (3 px wide, r = 4).
        for (w, h) in [(23, 17), (3, 5)] {
            let m: Vec<u8> = (0..w * h).map(|i| ((i * 7919 + i / 5) % 11 < 3) as u8).collect();
            separable_case(&m, w, h);
        }
    }

    fn separable_case(m: &[u8], w: usize, h: usize) {
        for r in [1, 2, 4] {
            let (d, e) = (dilate_r(m, w, h, r), erode_r(m, w, h, r));
            for y in 0..h {
                for x in 0..w {
                    let mut any = false;
                    let mut all = true;
                    for dy in -(r as isize)..=r as isize {
                        for dx in -(r as isize)..=r as isize {
                            let (xx, yy) = (x as isize + dx, y as isize + dy);
                            let v = if xx < 0 || yy < 0 || xx >= w as isize || yy >= h as isize {
                                None
                            } else {
                                Some(m[yy as usize * w + xx as usize] == 1)
                            };
                            any |= v == Some(true);
                            all &= v.unwrap_or(true);
                        }
                    }
                    assert_eq!(d[y * w + x] == 1, any, "dilate r {r} at ({x}, {y})");
                    assert_eq!(e[y * w + x] == 1, all, "erode r {r} at ({x}, {y})");
                }
            }
        }
    }
}
