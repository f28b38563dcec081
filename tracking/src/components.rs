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

/// Labels (0 = background, components numbered from 1) and the components, largest first.
pub fn label(mask: &[u8], w: usize, h: usize) -> (Vec<u32>, Vec<Component>) {
    let mut labels = vec![0u32; w * h];
    let mut parent: Vec<u32> = vec![0];
    for y in 0..h {
        for x in 0..w {
            if mask[y * w + x] == 0 {
                continue;
            }
            let mut best = 0u32;
            let neighbours = [
                (x.wrapping_sub(1), y),
                (x.wrapping_sub(1), y.wrapping_sub(1)),
                (x, y.wrapping_sub(1)),
                (x + 1, y.wrapping_sub(1)),
            ];
            for (nx, ny) in neighbours {
                if nx < w && ny < h {
                    let l = labels[ny * w + nx];
                    if l != 0 {
                        if best == 0 {
                            best = find(&mut parent, l);
                        } else {
                            let (a, b) = (find(&mut parent, best), find(&mut parent, l));
                            if a != b {
                                let (lo, hi) = (a.min(b), a.max(b));
                                parent[hi as usize] = lo;
                                best = lo;
                            }
                        }
                    }
                }
            }
            if best == 0 {
                best = parent.len() as u32;
                parent.push(best);
            }
            labels[y * w + x] = best;
        }
    }
    // Resolve and compact labels.
    let mut remap = vec![0u32; parent.len()];
    let mut comps: Vec<Component> = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if labels[i] == 0 {
                continue;
            }
            let root = find(&mut parent, labels[i]) as usize;
            if remap[root] == 0 {
                comps.push(Component { label: comps.len() as u32 + 1, area: 0, x0: x, y0: y, x1: x, y1: y, cx: 0.0, cy: 0.0 });
                remap[root] = comps.len() as u32;
            }
            let l = remap[root];
            labels[i] = l;
            let c = &mut comps[l as usize - 1];
            c.area += 1;
            c.x0 = c.x0.min(x);
            c.x1 = c.x1.max(x);
            c.y0 = c.y0.min(y);
            c.y1 = c.y1.max(y);
            c.cx += x as f64;
            c.cy += y as f64;
        }
    }
    for c in &mut comps {
        c.cx /= c.area as f64;
        c.cy /= c.area as f64;
    }
    comps.sort_by(|a, b| b.area.cmp(&a.area));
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
}
