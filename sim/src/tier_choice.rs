//! Which tier a scene's `tier = "auto"` runs: the RFT where it has been shown to agree with the
//! DEM, the DEM where it has not — model no more than a scene needs, and no less.
//!
//! The evidence is the tier-agreement table (`media/tier-agreement.csv`, written by
//! `sandswim tiers RFT_OUT DEM_OUT` from a `reproduce` of each tier): one row per scene run in
//! both, with both η and the scene's A/λ and ξ. For a scene the rows that count are those of its
//! body (of its number of segments) in its medium whose kinematics are nearest its own, within
//! a sweep's step (A/λ within [`NEAR_AMPLITUDE_TO_WAVELENGTH`], ξ within [`NEAR_PERIODS`]): its
//! own kinematics where they were run in both tiers. The RFT is chosen when there are some and
//! every one agrees within [`AGREES_WITHIN`] on η; with none, or any disagreeing, the DEM. The
//! sandfish's RFT agrees within 10 % at A/λ 0.1–0.25 and ξ 0.8–1.2 but not where the body folds
//! (A/λ 0.3) or yaws (ξ 0.6, 1.4): a scene there runs the DEM. A robot of
//! 4 segments is not the robot of 7: the RFT misses its η by 13 % where it holds to 5 % on the
//! 7-segment robot's scenes.

use std::path::Path;

/// Fidelity tiers: model no more than a scene needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tier {
    /// Prescribed η, no forces.
    Kinematic,
    /// Resistive force theory: the body moves so the grains' forces on it balance
    /// ([`crate::rft`]), with the medium's force law from DEM drags.
    Rft,
    /// The body's segments in a DEM bed of the medium ([`crate::dem_tier::swimmer`]).
    Dem,
}

/// The RFT agrees when its η is within this fraction of the DEM's.
pub const AGREES_WITHIN: f64 = 0.10;

/// A row's scene is near a scene whose A/λ differs by at most this (the amplitude sweeps' step)
/// and whose ξ differs by at most [`NEAR_PERIODS`] (the periods sweep's).
pub const NEAR_AMPLITUDE_TO_WAVELENGTH: f64 = 0.05;
pub const NEAR_PERIODS: f64 = 0.2;

/// One scene (and sweep point) run in both tiers.
#[derive(Clone, Debug, PartialEq)]
pub struct AgreementRow {
    pub body: String,
    pub segments: usize,
    pub medium: String,
    pub scene: String,
    pub label: String,
    /// The scene's A/λ (its truth's: for a serpenoid chain its fitted sinusoid's) and periods on
    /// the body ξ; NaN in a table written before they were (such a row is near every scene).
    pub amplitude_to_wavelength: f64,
    pub periods_on_body: f64,
    pub eta_rft: f64,
    pub eta_dem: f64,
    pub bl_rft: f64,
    pub bl_dem: f64,
    pub wall_rft_s: f64,
    pub wall_dem_s: f64,
    pub particles_dem: usize,
}

impl AgreementRow {
    pub const COLUMNS: [&'static str; 16] = [
        "body",
        "segments",
        "medium",
        "scene",
        "label",
        "amplitude_to_wavelength",
        "periods_on_body",
        "eta_rft",
        "eta_dem",
        "eta_difference",
        "rft_agrees",
        "bl_per_cycle_rft",
        "bl_per_cycle_dem",
        "wall_rft_s",
        "wall_dem_s",
        "particles_dem",
    ];

    /// The RFT's η relative to the DEM's, minus 1.
    pub fn difference(&self) -> f64 {
        self.eta_rft / self.eta_dem - 1.0
    }

    pub fn agrees(&self) -> bool {
        self.difference().abs() <= AGREES_WITHIN
    }

    /// How far the row's scene is from kinematics (A/λ, ξ), in steps of
    /// [`NEAR_AMPLITUDE_TO_WAVELENGTH`] and [`NEAR_PERIODS`] (the larger of the two; 1 is a
    /// sweep's step): 0 for a row of unknown kinematics.
    pub fn distance(&self, amplitude_to_wavelength: f64, periods_on_body: f64) -> f64 {
        let steps = |row: f64, scene: f64, step: f64| if row.is_nan() { 0.0 } else { (row - scene).abs() / step };
        steps(self.amplitude_to_wavelength, amplitude_to_wavelength, NEAR_AMPLITUDE_TO_WAVELENGTH).max(steps(
            self.periods_on_body,
            periods_on_body,
            NEAR_PERIODS,
        ))
    }

    /// The row's cells, in the order of [`AgreementRow::COLUMNS`].
    pub fn cells(&self) -> Vec<String> {
        vec![
            self.body.clone(),
            self.segments.to_string(),
            self.medium.clone(),
            self.scene.clone(),
            self.label.clone(),
            format!("{:.4}", self.amplitude_to_wavelength),
            format!("{:.4}", self.periods_on_body),
            format!("{:.5}", self.eta_rft),
            format!("{:.5}", self.eta_dem),
            format!("{:.4}", self.difference()),
            self.agrees().to_string(),
            format!("{:.5}", self.bl_rft),
            format!("{:.5}", self.bl_dem),
            format!("{:.4}", self.wall_rft_s),
            format!("{:.1}", self.wall_dem_s),
            self.particles_dem.to_string(),
        ]
    }
}

/// Reads a tier-agreement table.
pub fn read_table(path: &Path) -> Result<Vec<AgreementRow>, crate::SimError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| table_error(path, format!("{e} (a table from `sandswim tiers RFT_OUT DEM_OUT`)")))?;
    parse_table(&text, path)
}

/// The rows of a tier-agreement table's `text` (read from `path`, named in errors), in order,
/// each with its cells as written.
pub fn parse_table_cells(text: &str, path: &Path) -> Result<Vec<(AgreementRow, Vec<String>)>, crate::SimError> {
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| table_error(path, format!("{e}")))?;
    // A table written before the kinematics' columns: the same less those two.
    let old: Vec<&str> =
        AgreementRow::COLUMNS.iter().copied().filter(|c| *c != "amplitude_to_wavelength" && *c != "periods_on_body").collect();
    let kinematics = if header.iter().eq(AgreementRow::COLUMNS) {
        true
    } else if header.iter().eq(old.iter().copied()) {
        false
    } else {
        return Err(table_error(path, format!("expected the header `{}`", AgreementRow::COLUMNS.join(","))));
    };
    let width = if kinematics { AgreementRow::COLUMNS.len() } else { old.len() };
    reader
        .records()
        .map(|record| {
            let record = record.map_err(|e| table_error(path, format!("{e}")))?;
            let line = record.position().map_or(0, |p| p.line());
            let bad = || table_error(path, format!("line {line}: expected {width} fields of numbers where the header has them"));
            let mut f: Vec<&str> = record.iter().collect();
            if f.len() != width {
                return Err(bad());
            }
            if !kinematics {
                f.splice(5..5, ["NaN", "NaN"]);
            }
            let n = |k: usize| f[k].parse::<f64>().map_err(|_| bad());
            let row = AgreementRow {
                body: f[0].into(),
                segments: f[1].parse().map_err(|_| bad())?,
                medium: f[2].into(),
                scene: f[3].into(),
                label: f[4].into(),
                amplitude_to_wavelength: n(5)?,
                periods_on_body: n(6)?,
                eta_rft: n(7)?,
                eta_dem: n(8)?,
                bl_rft: n(11)?,
                bl_dem: n(12)?,
                wall_rft_s: n(13)?,
                wall_dem_s: n(14)?,
                particles_dem: f[15].parse().map_err(|_| bad())?,
            };
            Ok((row, f.iter().map(|c| c.to_string()).collect()))
        })
        .collect()
}

/// The rows of a tier-agreement table's `text` (read from `path`, named in errors), in order.
pub fn parse_table(text: &str, path: &Path) -> Result<Vec<AgreementRow>, crate::SimError> {
    Ok(parse_table_cells(text, path)?.into_iter().map(|(row, _)| row).collect())
}

/// The tier for a scene of a body of `segments` segments in a medium, at A/λ
/// `amplitude_to_wavelength` (its truth's) and ξ `periods_on_body`, and why.
pub fn choose(
    rows: &[AgreementRow],
    body: &str,
    segments: usize,
    medium: &str,
    amplitude_to_wavelength: f64,
    periods_on_body: f64,
) -> (Tier, String) {
    let same: Vec<&AgreementRow> = rows.iter().filter(|r| r.body == body && r.segments == segments && r.medium == medium).collect();
    let body = format!("{segments}-segment {body}");
    if same.is_empty() {
        return (Tier::Dem, format!("no scene of the {body} in {medium} has been run in both tiers: the DEM"));
    }
    let at = format!("A/λ {amplitude_to_wavelength:.3}, ξ {periods_on_body:.2}");
    // The nearest rows within a step: the scene's own kinematics where they were run.
    let d = |r: &AgreementRow| r.distance(amplitude_to_wavelength, periods_on_body);
    let nearest = same.iter().map(|r| d(r)).fold(f64::INFINITY, f64::min);
    let mine: Vec<&AgreementRow> = same.into_iter().filter(|r| nearest <= 1.0 + 1e-9 && d(r) <= nearest + 1e-9).collect();
    if mine.is_empty() {
        return (
            Tier::Dem,
            format!(
                "no scene of the {body} in {medium} near {at} (A/λ within {NEAR_AMPLITUDE_TO_WAVELENGTH}, ξ within {NEAR_PERIODS}) \
                has been run in both tiers: the DEM"
            ),
        );
    }
    let worst = mine.iter().map(|r| r.difference()).fold(0.0f64, |a, d| if d.abs() > a.abs() { d } else { a });
    if mine.iter().all(|r| r.agrees()) {
        let scenes = if mine.len() == 1 { "the one scene".to_string() } else { format!("all {} scenes", mine.len()) };
        (
            Tier::Rft,
            format!(
                "the RFT's η is within {:.0} % of the DEM's on {scenes} of the {body} in {medium} near {at} run in both (worst {:+.1} %): the RFT",
                100.0 * AGREES_WITHIN,
                100.0 * worst
            ),
        )
    } else {
        (
            Tier::Dem,
            format!(
                "the RFT's η differs from the DEM's by up to {:+.0} % for the {body} in {medium} near {at} (more than {:.0} %): the DEM",
                100.0 * worst,
                100.0 * AGREES_WITHIN
            ),
        )
    }
}

fn table_error(path: &Path, message: String) -> crate::SimError {
    crate::SimError::Table { path: path.to_path_buf(), message }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(body: &str, rft: f64, dem: f64) -> AgreementRow {
        AgreementRow {
            body: body.into(),
            segments: 50,
            medium: "glass-3mm".into(),
            scene: "s".into(),
            label: String::new(),
            amplitude_to_wavelength: 0.2,
            periods_on_body: 1.0,
            eta_rft: rft,
            eta_dem: dem,
            bl_rft: 0.3,
            bl_dem: 0.3,
            wall_rft_s: 0.001,
            wall_dem_s: 900.0,
            particles_dem: 70_000,
        }
    }

    #[test]
    fn auto_picks_the_rft_only_where_it_agrees() {
        let rows = vec![row("sandfish", 0.50, 0.48), row("sandfish", 0.41, 0.44), row("robot", 0.60, 0.36)];
        assert_eq!(choose(&rows, "sandfish", 50, "glass-3mm", 0.2, 1.0).0, Tier::Rft);
        let (tier, why) = choose(&rows, "robot", 50, "glass-3mm", 0.2, 1.0);
        assert_eq!(tier, Tier::Dem);
        assert!(why.contains("+67 %"), "{why}");
        assert_eq!(choose(&rows, "sandfish", 50, "plastic-6mm", 0.2, 1.0).0, Tier::Dem, "no evidence: the DEM");
        // Another number of segments is another body: no evidence for it.
        let (tier, why) = choose(&rows, "sandfish", 20, "glass-3mm", 0.2, 1.0);
        assert!(tier == Tier::Dem && why.contains("20-segment sandfish"), "{why}");
        let mut rows = rows;
        rows.push(row("sandfish", 0.30, 0.44));
        assert_eq!(choose(&rows, "sandfish", 50, "glass-3mm", 0.2, 1.0).0, Tier::Dem, "one disagreeing scene is enough");
    }

    /// Only the rows nearest a scene's kinematics count: agreement at A/λ 0.2 says nothing of a
    /// folded body at 0.3, and a disagreement there nothing of 0.2 or 0.25.
    #[test]
    fn auto_weighs_the_rows_near_the_scene_s_kinematics() {
        let at = |a: f64, xi: f64, rft: f64, dem: f64| AgreementRow {
            amplitude_to_wavelength: a,
            periods_on_body: xi,
            ..row("sandfish", rft, dem)
        };
        let rows = vec![at(0.2, 1.0, 0.57, 0.59), at(0.25, 1.0, 0.63, 0.61), at(0.3, 1.0, 0.67, 0.58), at(0.2, 0.6, 0.33, 0.39)];
        let (tier, why) = choose(&rows, "sandfish", 50, "glass-3mm", 0.2, 1.0);
        assert!(tier == Tier::Rft && why.contains("the one scene") && why.contains("A/λ 0.200"), "{why}");
        assert_eq!(choose(&rows, "sandfish", 50, "glass-3mm", 0.25, 1.0).0, Tier::Rft, "its own row, not 0.3's");
        assert_eq!(choose(&rows, "sandfish", 50, "glass-3mm", 0.27, 1.0).0, Tier::Rft, "0.25 is nearer than 0.3");
        let (tier, why) = choose(&rows, "sandfish", 50, "glass-3mm", 0.3, 1.0);
        assert!(tier == Tier::Dem && why.contains("+16 %"), "{why}");
        assert_eq!(choose(&rows, "sandfish", 50, "glass-3mm", 0.2, 0.7).0, Tier::Dem, "ξ 0.6 within 0.2 of 0.7");
        let (tier, why) = choose(&rows, "sandfish", 50, "glass-3mm", 0.45, 1.0);
        assert!(tier == Tier::Dem && why.contains("no scene") && why.contains("near A/λ 0.450"), "{why}");
        // A row of unknown kinematics (an older table) is near every scene.
        let old = AgreementRow { amplitude_to_wavelength: f64::NAN, periods_on_body: f64::NAN, ..row("sandfish", 0.3, 0.44) };
        assert_eq!(old.distance(0.45, 2.0), 0.0);
    }

    #[test]
    fn tables_round_trip_and_bad_ones_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let rows = [row("sandfish", 0.5, 0.48), row("robot", 0.6, 0.36)];
        let text = format!("{}\n{}\n{}\n", AgreementRow::COLUMNS.join(","), rows[0].cells().join(","), rows[1].cells().join(","));
        std::fs::write(&path, &text).unwrap();
        let back = read_table(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert!((back[1].eta_dem - 0.36).abs() < 1e-9 && back[1].body == "robot");
        std::fs::write(&path, text.replace("0.36000", "zero")).unwrap();
        let err = read_table(&path).unwrap_err().to_string();
        assert!(err.contains("line 3"), "{err}");
        assert!(read_table(&dir.path().join("none.csv")).unwrap_err().to_string().contains("sandswim tiers"));
        // A table without the kinematics' columns still reads, its rows of unknown kinematics.
        let old_header =
            AgreementRow::COLUMNS.iter().filter(|c| !c.contains("wavelength") && !c.contains("periods")).copied().collect::<Vec<_>>();
        let old_line = |r: &AgreementRow| {
            let mut c = r.cells();
            c.drain(5..7);
            c.join(",")
        };
        std::fs::write(&path, format!("{}\n{}\n", old_header.join(","), old_line(&rows[1]))).unwrap();
        let back = read_table(&path).unwrap();
        assert!(back[0].amplitude_to_wavelength.is_nan() && (back[0].eta_dem - 0.36).abs() < 1e-9);
    }
}
