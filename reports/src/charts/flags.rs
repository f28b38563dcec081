//! Flags over time: for each flag a run's frames raised, a row marking those frames' times —
//! where the body was lost, cut, faint or uncertain, at a glance.

use super::{drawn, PALETTE};
use plotters::prelude::*;

/// The SVG of `frames`: (time s, flags) per frame; `None` when no frame holds a flag.
pub fn flags_svg(title: &str, frames: &[(f64, Vec<String>)]) -> Result<Option<String>, crate::ReportError> {
    let mut names: Vec<String> = frames.iter().flat_map(|f| f.1.iter().cloned()).collect();
    names.sort();
    names.dedup();
    if names.is_empty() || frames.is_empty() {
        return Ok(None);
    }
    let (t0, t1) = (frames[0].0, frames[frames.len() - 1].0.max(frames[0].0 + 1e-6));
    let dt = (t1 - t0) / frames.len().max(1) as f64;
    let rows = names.len() as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 90 + 28 * names.len() as u32)).into_drawing_area();
        drawn("flags", root.fill(&WHITE))?;
        let mut chart = drawn(
            "flags",
            ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(120)
                .build_cartesian_2d(t0..t1 + dt, -0.5..rows - 0.5),
        )?;
        drawn(
            "flags",
            chart
                .configure_mesh()
                .disable_y_mesh()
                .y_labels(names.len())
                .y_label_formatter(&|y| names.get(y.round() as usize).filter(|_| (y - y.round()).abs() < 1e-6).cloned().unwrap_or_default())
                .x_desc("time (s)")
                .draw(),
        )?;
        for (i, name) in names.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let y = i as f64;
            drawn(
                "flags",
                chart.draw_series(
                    frames
                        .iter()
                        .filter(|f| f.1.contains(name))
                        .map(|f| Rectangle::new([(f.0, y - 0.35), (f.0 + dt, y + 0.35)], c.filled())),
                ),
            )?;
        }
        drawn("flags", root.present())?;
    }
    Ok(Some(svg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_per_flag_and_a_mark_per_flagged_frame() {
        let frames: Vec<(f64, Vec<String>)> = (0..10)
            .map(|i| {
                (
                    i as f64 * 0.01,
                    if i % 3 == 0 {
                        vec!["at-edge".into()]
                    } else if i == 5 {
                        vec!["length-jump".into(), "at-edge".into()]
                    } else {
                        vec![]
                    },
                )
            })
            .collect();
        let svg = flags_svg("flags", &frames).unwrap().unwrap();
        assert!(svg.contains("at-edge") && svg.contains("length-jump") && svg.contains("time (s)"));
        // 5 at-edge frames, 1 length-jump: marks, plus the background.
        assert_eq!(svg.matches("<rect").count(), 6 + 1);
        assert!(flags_svg("none", &[(0.0, vec![])]).unwrap().is_none());
    }
}
