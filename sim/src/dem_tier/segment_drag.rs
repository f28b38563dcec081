//! What each segment of a swimming DEM body feels: the grains' force on it in the plane, with
//! the segment's velocity and axis, each averaged over the steps between two records. The force
//! is the whole segment's (every face: its ends meet its neighbours', so the grains reach them
//! only where a joint opens) — the share of the body's force that the swim's balance sums. These are the drags an
//! element feels inside a swimming body — in grains the segments ahead have already moved —
//! against which a law measured on one element in a fresh bed can be judged
//! ([`crate::rft::swim_drags`]). Written as `segments.csv` beside a DEM run's `trajectory.csv`.

use sandswim_dem::intruder::Intruder;

/// One segment over one record interval (world frame, SI units): the mean of its centre's
/// velocity, of its axis (unit, along the segment; its sign is the solid's) and of the grains'
/// force on it in the plane, with its length, at the interval's end `t` in the swim's cycle `cycle`
/// (from 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentDrag {
    pub t: f64,
    pub cycle: usize,
    pub segment: usize,
    pub velocity: [f64; 2],
    pub axis: [f64; 2],
    pub force: [f64; 2],
    pub length_m: f64,
}

/// The sums over the steps since the last record, per segment.
#[derive(Clone, Debug)]
pub struct SegmentDragLog {
    lengths: Vec<f64>,
    sums: Vec<[f64; 6]>,
    steps: usize,
    pub records: Vec<SegmentDrag>,
}

impl SegmentDragLog {
    /// A log of the first `lengths.len()` intruders (the segments; joint caps come after them).
    pub fn new(lengths: &[f64]) -> SegmentDragLog {
        SegmentDragLog { lengths: lengths.to_vec(), sums: vec![[0.0; 6]; lengths.len()], steps: 0, records: Vec::new() }
    }

    /// Adds a step: each segment's velocity, axis (the solid's local x, along the segment,
    /// turned into the world) and the grains' force on it at this step.
    pub fn add_step(&mut self, bodies: &[Intruder]) {
        for (sum, b) in self.sums.iter_mut().zip(bodies) {
            let axis = [b.rot[0][0], b.rot[1][0]];
            for (k, v) in [b.vel[0], b.vel[1], axis[0], axis[1], b.force[0], b.force[1]].into_iter().enumerate() {
                sum[k] += v;
            }
        }
        self.steps += 1;
    }

    /// Closes the interval at time `t` of cycle `cycle`: one record per segment, the sums reset.
    pub fn record(&mut self, t: f64, cycle: usize) {
        if self.steps == 0 {
            return;
        }
        let n = self.steps as f64;
        for (i, sum) in self.sums.iter_mut().enumerate() {
            let m = sum.map(|v| v / n);
            let norm = (m[2] * m[2] + m[3] * m[3]).sqrt().max(f64::MIN_POSITIVE);
            self.records.push(SegmentDrag {
                t,
                cycle,
                segment: i,
                velocity: [m[0], m[1]],
                axis: [m[2] / norm, m[3] / norm],
                force: [m[4], m[5]],
                length_m: self.lengths[i],
            });
            *sum = [0.0; 6];
        }
        self.steps = 0;
    }
}

/// The records as CSV text (`t_s, cycle, segment, vx_m_s, vy_m_s, axis_x, axis_y, fx_n, fy_n,
/// length_m`).
pub fn to_csv(records: &[SegmentDrag]) -> String {
    let mut out = String::from("t_s,cycle,segment,vx_m_s,vy_m_s,axis_x,axis_y,fx_n,fy_n,length_m\n");
    for r in records {
        out.push_str(&format!(
            "{:.6},{},{},{:.6e},{:.6e},{:.9},{:.9},{:.6e},{:.6e},{:.6e}\n",
            r.t, r.cycle, r.segment, r.velocity[0], r.velocity[1], r.axis[0], r.axis[1], r.force[0], r.force[1], r.length_m
        ));
    }
    out
}

/// Reads [`to_csv`]'s text (from `path`, named in errors).
pub fn from_csv(text: &str, path: &str) -> Result<Vec<SegmentDrag>, String> {
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| format!("{path}: empty (segments.csv of a DEM run expected)"))?;
    if header.trim() != "t_s,cycle,segment,vx_m_s,vy_m_s,axis_x,axis_y,fx_n,fy_n,length_m" {
        return Err(format!("{path}: not a DEM run's segments.csv (its header is `{header}`)"));
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, line)| {
            let bad = |what: &str| format!("{path}: line {}: {what}", k + 2);
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != 10 {
                return Err(bad(&format!("{} cells, 10 expected", cells.len())));
            }
            let f = |i: usize| cells[i].trim().parse::<f64>().map_err(|_| bad(&format!("`{}` is not a number", cells[i])));
            let u = |i: usize| cells[i].trim().parse::<usize>().map_err(|_| bad(&format!("`{}` is not a count", cells[i])));
            Ok(SegmentDrag {
                t: f(0)?,
                cycle: u(1)?,
                segment: u(2)?,
                velocity: [f(3)?, f(4)?],
                axis: [f(5)?, f(6)?],
                force: [f(7)?, f(8)?],
                length_m: f(9)?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sandswim_dem::contact::ContactLaw;
    use sandswim_dem::intruder::Motion;
    use sandswim_dem::solid::Solid;

    #[test]
    fn a_record_is_the_mean_over_its_steps_and_round_trips() {
        let solid = Solid::cuboid([0.02, 0.01, 0.01]);
        let law = ContactLaw { k: 1.0, g_n: 0.0, mu: 0.1, tangential: Default::default() };
        let mut b = Intruder::new("s", solid, [0.0; 3], sandswim_dem::vec3::about_z(0.5), law, Motion::Prescribed);
        let mut log = SegmentDragLog::new(&[0.02]);
        for v in [1.0, 3.0] {
            b.vel = [v, 0.0, 0.0];
            b.force = [2.0 * v, 1.0, 9.0];
            log.add_step(std::slice::from_ref(&b));
        }
        log.record(0.01, 1);
        log.record(0.02, 1); // no step since: nothing
        assert_eq!(log.records.len(), 1);
        let r = log.records[0];
        assert_eq!((r.velocity, r.force), ([2.0, 0.0], [4.0, 1.0]));
        assert!((r.axis[0] - 0.5f64.cos()).abs() < 1e-12 && (r.axis[1] - 0.5f64.sin()).abs() < 1e-12);
        let back = from_csv(&to_csv(&log.records), "x.csv").unwrap();
        assert_eq!(back.len(), 1);
        assert!((back[0].axis[0] - r.axis[0]).abs() < 1e-8 && back[0].force == r.force && back[0].cycle == 1);
        assert!(from_csv("a,b\n", "y.csv").unwrap_err().contains("y.csv"));
        let broken = to_csv(&log.records).replace("0.010000,1,0,", "0.010000,x,0,");
        assert!(from_csv(&broken, "z.csv").unwrap_err().contains("line 2"));
    }
}
