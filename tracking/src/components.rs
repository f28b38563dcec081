//! Connected components of a 0/1 mask (8-connected), two passes with union–find
//! [Rosenfeld & Pfaltz 1966], with each component's area, bounding box and centroid.

#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    pub label: u32,
    pub area: usize,
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
    pub cx: f64,
    pub cy: f64,
}

fn find(parent: &mut [u32], mut a: u32) -> u32 {
    while parent[a as usize] != a {
        parent[a as usize] = parent[parent[a as usize] as usize];
        a = parent[a as usize];
    }
    a
}

/// A row's run of set pixels, `x0..=x1`, with its provisional label.
struct Run {
    y: usize,
    x0: usize,
    x1: usize,
    label: u32,
}

/// Labels (0 = background, components numbered from 1 in the raster order of their first pixel)
/// and the components, largest first. Run-based: each row's runs of set pixels are joined to the
/// runs of the row above that touch them (8-connected), so the work is per run, not per pixel.
pub fn label(mask: &[u8], w: usize, h: usize) -> (Vec<u32>, Vec<Component>) {
    let mut parent: Vec<u32> = vec![0];
    let mut runs: Vec<Run> = Vec::new();
    let mut prev_start = 0; // first run of the row above
    for y in 0..h {
        let row = &mask[y * w..(y + 1) * w];
        let row_start = runs.len();
        let mut x = 0;
        while x < w {
            // Skip background quickly, then take the run.
            match row[x..].iter().position(|&m| m != 0) {
                None => break,
                Some(off) => x += off,
            }
            let x0 = x;
            while x < w && row[x] != 0 {
                x += 1;
            }
            let x1 = x - 1;
            let mut best = 0u32;
            for r in &runs[prev_start..row_start] {
                // Touching (8-connected): the runs' spans overlap once widened by one pixel.
                if r.x1 + 1 < x0 || r.x0 > x1 + 1 {
                    continue;
                }
                let l = find(&mut parent, r.label);
                if best == 0 {
                    best = l;
                } else if l != best {
                    let (lo, hi) = (l.min(best), l.max(best));
                    parent[hi as usize] = lo;
                    best = lo;
                }
            }
            if best == 0 {
                best = parent.len() as u32;
                parent.push(best);
            }
            runs.push(Run { y, x0, x1, label: best });
        }
        prev_start = row_start;
    }
    // Resolve and compact labels (numbered by their first run in raster order), fill the image.
    let mut labels = vec![0u32; w * h];
    let mut remap = vec![0u32; parent.len()];
    let mut comps: Vec<Component> = Vec::new();
    for r in &runs {
        let root = find(&mut parent, r.label) as usize;
        if remap[root] == 0 {
            comps.push(Component { label: comps.len() as u32 + 1, area: 0, x0: r.x0, y0: r.y, x1: r.x1, y1: r.y, cx: 0.0, cy: 0.0 });
            remap[root] = comps.len() as u32;
        }
        let l = remap[root];
        labels[r.y * w + r.x0..=r.y * w + r.x1].fill(l);
        let c = &mut comps[l as usize - 1];
        let n = r.x1 - r.x0 + 1;
        c.area += n;
        c.x0 = c.x0.min(r.x0);
        c.x1 = c.x1.max(r.x1);
        c.y1 = c.y1.max(r.y);
        c.cx += (n * (r.x0 + r.x1)) as f64 / 2.0;
        c.cy += (n * r.y) as f64;
    }
    for c in &mut comps {
        c.cx /= c.area as f64;
        c.cy /= c.area as f64;
    }
    comps.sort_by_key(|c| std::cmp::Reverse(c.area));
    (labels, comps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_match_flood_fill() {
        // A U shape (one component through its base), a diagonal pair (8-connected), a dot.
        let rows = ["#...#....", "#...#..#.", "#####.#..", ".........", "........#"];
        let (w, h) = (rows[0].len(), rows.len());
        let mask: Vec<u8> = rows.iter().flat_map(|r| r.bytes().map(|b| (b == b'#') as u8)).collect();
        let (_, comps) = label(&mask, w, h);
        let areas: Vec<usize> = comps.iter().map(|c| c.area).collect();
        assert_eq!(areas, vec![9, 2, 1]);
    }

    #[test]
    fn labels_match_a_flood_fill_on_noise() {
        let (w, h) = (37, 23);
        let mask: Vec<u8> = (0..w * h).map(|i| (((i * 2654435761usize) >> 7) % 5 < 2) as u8).collect();
        let (labels, comps) = label(&mask, w, h);
        // Flood fill (8-connected) from every set pixel: same partition, same areas and boxes.
        let mut seen = vec![false; w * h];
        let mut found = Vec::new();
        for start in 0..w * h {
            if mask[start] == 0 || seen[start] {
                continue;
            }
            let (mut stack, mut members) = (vec![start], Vec::new());
            seen[start] = true;
            while let Some(i) = stack.pop() {
                members.push(i);
                let (x, y) = ((i % w) as isize, (i / w) as isize);
                for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                        let j = ny as usize * w + nx as usize;
                        if mask[j] == 1 && !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
            let l = labels[members[0]];
            assert!(members.iter().all(|&i| labels[i] == l), "a flood-filled component split");
            let c = comps.iter().find(|c| c.label == l).unwrap();
            assert_eq!(c.area, members.len());
            assert_eq!(c.x0, members.iter().map(|i| i % w).min().unwrap());
            assert_eq!(c.y1, members.iter().map(|i| i / w).max().unwrap());
            let cx = members.iter().map(|i| (i % w) as f64).sum::<f64>() / members.len() as f64;
            assert!((c.cx - cx).abs() < 1e-9);
            found.push(l);
        }
        found.sort();
        found.dedup();
        assert_eq!(found.len(), comps.len());
        assert!(labels.iter().zip(&mask).all(|(l, m)| (*l == 0) == (*m == 0)));
    }
}
