//! `run.toml`: a run's metadata, parsed and validated, unknown keys kept as metadata.

use crate::calibration::CalibrationSpec;
use crate::error::IngestError;
pub use crate::table_keys::TableKeys;
pub use sandswim_frames::View;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Contrast of the body against the background.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Polarity {
    Auto,
    LightOnDark,
    DarkOnLight,
}

impl Polarity {
    fn parse(s: &str) -> Option<Polarity> {
        match s {
            "auto" => Some(Polarity::Auto),
            "light-on-dark" => Some(Polarity::LightOnDark),
            "dark-on-light" => Some(Polarity::DarkOnLight),
            _ => None,
        }
    }
}

/// Where the tracker's background (the field without the body) comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BackgroundChoice {
    /// Measured per run: temporal where the body moves enough over the run, spatial where it
    /// holds station, none where the field is flat and the body's contrast high.
    Auto,
    /// Each pixel's median over frames sampled across the run, the body masked out.
    Temporal,
    /// A smooth large-scale estimate that a body narrower than its scale cannot enter.
    Spatial,
    /// A flat field at its median level (backlit footage).
    None,
    /// A frame of the empty field (path resolved against the run folder).
    File(PathBuf),
}

/// A validated `run.toml`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// Frames per second of the recording (not of the container's playback).
    pub fps: f64,
    /// Scale; `None` when a `[calibration]` table supplies it.
    pub mm_per_px: Option<f64>,
    pub calibration: Option<CalibrationSpec>,
    pub view: View,
    pub polarity: Polarity,
    pub background: BackgroundChoice,
    /// Speed of the medium past the camera's frame (a flow tank's water, mm/s), added to the
    /// body's own forward speed.
    pub flow_speed_mm_s: Option<f64>,
    /// Speed of a treadmill's belt (mm/s), added to the body's own forward speed.
    pub belt_speed_mm_s: Option<f64>,
    pub body_length_mm: Option<f64>,
    pub wavelength_mm: Option<f64>,
    pub start_s: Option<f64>,
    pub end_s: Option<f64>,
    /// MCAP topic to read when the file has several image channels.
    pub topic: Option<String>,
    /// Marker description, interpreted by tracking.
    pub markers: Option<toml::Value>,
    /// Every key not listed above, and every key of a `[metadata]` table, carried into every
    /// output row.
    pub metadata: BTreeMap<String, String>,
    /// What the file holds that looks like a mistake but does not stop the run: a key that is
    /// not known and is one or two letters from a known one (`polarty`), kept as metadata.
    pub warnings: Vec<String>,
}

const KNOWN_KEYS: &[&str] = &[
    "fps",
    "mm_per_px",
    "calibration",
    "view",
    "polarity",
    "background",
    "flow_speed_mm_s",
    "belt_speed_mm_s",
    "body_length_mm",
    "wavelength_mm",
    "start_s",
    "end_s",
    "topic",
    "markers",
    "metadata",
];

/// The edit distance between `a` and `b` (insertions, deletions, substitutions and swaps of
/// neighbouring letters, one each).
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for j in 0..=b.len() {
        d[0][j] = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            d[i][j] = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d[i][j] = d[i][j].min(d[i - 2][j - 2] + 1);
            }
        }
    }
    d[a.len()][b.len()]
}

/// The known key `key` is likely a typo of, if any: within two edits (one for short keys).
fn nearest_known_key(key: &str) -> Option<&'static str> {
    let most = if key.chars().count() <= 4 { 1 } else { 2 };
    KNOWN_KEYS.iter().map(|k| (edit_distance(key, k), *k)).filter(|(d, _)| *d > 0 && *d <= most).min().map(|(_, k)| k)
}

impl RunConfig {
    /// Reads and validates `path` (a `run.toml`).
    pub fn load(path: &Path) -> Result<RunConfig, IngestError> {
        let bytes = std::fs::read(path).map_err(|e| IngestError::io(path, e))?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|e| IngestError::RunToml { path: path.to_owned(), message: format!("not UTF-8 text ({e})") })?;
        RunConfig::parse(text, path)
    }

    /// Parses `text`; `path` is only used to name the file in errors and to resolve the
    /// calibration image.
    pub fn parse(text: &str, path: &Path) -> Result<RunConfig, IngestError> {
        let table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| IngestError::RunToml { path: path.to_owned(), message: e.message().to_string() })?;
        let keys = TableKeys::new(path, &table);

        let fps = keys.positive("fps")?.ok_or_else(|| keys.err("fps", "missing (frames per second of the recording, e.g. fps = 250)"))?;
        let mm_per_px = keys.positive("mm_per_px")?;
        let calibration = match table.get("calibration") {
            None => None,
            Some(toml::Value::Table(t)) => Some(CalibrationSpec::from_table(t, path)?),
            Some(_) => return Err(keys.err("calibration", "must be a table ([calibration] with image, pattern, columns, rows, pitch_mm)")),
        };
        if mm_per_px.is_none() && calibration.is_none() {
            return Err(keys.err("mm_per_px", "missing: give mm_per_px or a [calibration] table"));
        }
        let view_names: Vec<&str> = View::ALL.iter().map(|v| v.name()).collect();
        let view = match keys.string("view")? {
            None => return Err(keys.err("view", &format!("missing: one of {}", view_names.join(", ")))),
            Some(s) => View::parse(&s).ok_or_else(|| keys.err("view", &format!("`{s}` is not one of {}", view_names.join(", "))))?,
        };
        let polarity = match keys.string("polarity")? {
            None => Polarity::Auto,
            Some(s) => Polarity::parse(&s)
                .ok_or_else(|| keys.err("polarity", &format!("`{s}` is not one of auto, light-on-dark, dark-on-light")))?,
        };
        let background = match keys.string("background")?.as_deref() {
            None | Some("auto") => BackgroundChoice::Auto,
            Some("temporal") => BackgroundChoice::Temporal,
            Some("spatial") => BackgroundChoice::Spatial,
            Some("none") => BackgroundChoice::None,
            Some("") => return Err(keys.err("background", "empty: one of auto, temporal, spatial, none, or an image of the empty field")),
            Some(_) => {
                let file = keys.path("background")?.expect("the key is present");
                if !crate::image_sequence::is_image_file(&file) {
                    return Err(keys.err(
                        "background",
                        &format!(
                            "`{}` is not one of auto, temporal, spatial, none, nor an image file (png, tif, bmp, jpg) of the empty field",
                            file.display()
                        ),
                    ));
                }
                BackgroundChoice::File(file)
            }
        };
        let (flow_speed_mm_s, belt_speed_mm_s) = (keys.number("flow_speed_mm_s")?, keys.number("belt_speed_mm_s")?);
        if flow_speed_mm_s.is_some() && belt_speed_mm_s.is_some() {
            return Err(keys.err("belt_speed_mm_s", "give flow_speed_mm_s (a flow tank) or belt_speed_mm_s (a treadmill), not both"));
        }
        let start_s = keys.non_negative("start_s")?;
        let end_s = keys.non_negative("end_s")?;
        if let (Some(a), Some(b)) = (start_s, end_s) {
            if b <= a {
                return Err(keys.err("end_s", &format!("{b} is not after start_s = {a}")));
            }
        }
        let mut metadata: BTreeMap<String, String> =
            table.iter().filter(|(k, _)| !KNOWN_KEYS.contains(&k.as_str())).map(|(k, v)| (k.clone(), metadata_text(v))).collect();
        let warnings: Vec<String> = metadata
            .keys()
            .filter_map(|k| {
                nearest_known_key(k)
                    .map(|near| format!("{}: key `{k}` is not known; did you mean `{near}`? It is kept as metadata", path.display()))
            })
            .collect();
        match table.get("metadata") {
            None => {}
            Some(toml::Value::Table(t)) => {
                for (k, v) in t {
                    if metadata.insert(k.clone(), metadata_text(v)).is_some() {
                        return Err(keys.err(&format!("metadata.{k}"), "given both at the top level and in [metadata]"));
                    }
                }
            }
            Some(_) => return Err(keys.err("metadata", "must be a table ([metadata] with key = value lines)")),
        }
        Ok(RunConfig {
            fps,
            mm_per_px,
            calibration,
            view,
            polarity,
            background,
            flow_speed_mm_s,
            belt_speed_mm_s,
            body_length_mm: keys.positive("body_length_mm")?,
            wavelength_mm: keys.positive("wavelength_mm")?,
            start_s,
            end_s,
            topic: keys.string("topic")?,
            markers: table.get("markers").cloned(),
            metadata,
            warnings,
        })
    }

    /// The medium's speed past the frame (flow or belt), if any: what the body's forward speed
    /// in the frame is added to.
    pub fn medium_speed_mm_s(&self) -> Option<f64> {
        self.flow_speed_mm_s.or(self.belt_speed_mm_s)
    }

    /// Whether time `t_s` lies in the `start_s`/`end_s` window.
    pub fn in_window(&self, t_s: f64) -> bool {
        self.start_s.is_none_or(|a| t_s >= a - 1e-9) && self.end_s.is_none_or(|b| t_s <= b + 1e-9)
    }
}

/// Metadata as text for table cells: strings unquoted, everything else in TOML syntax.
fn metadata_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<RunConfig, IngestError> {
        RunConfig::parse(text, Path::new("/data/run1/run.toml"))
    }

    #[test]
    fn minimal_run_toml_with_metadata() {
        let c = parse("fps = 250\nmm_per_px = 0.2\nview = \"xray-dorsal\"\nmedium = \"glass-3mm\"\npacking = 0.58\n").unwrap();
        assert_eq!(c.fps, 250.0);
        assert_eq!(c.mm_per_px, Some(0.2));
        assert_eq!(c.view, View::XrayDorsal);
        assert_eq!(c.polarity, Polarity::Auto);
        assert_eq!(c.metadata.get("medium").map(String::as_str), Some("glass-3mm"));
        assert_eq!(c.metadata.get("packing").map(String::as_str), Some("0.58"));
    }

    #[test]
    fn errors_name_file_and_key() {
        let e = parse("mm_per_px = 0.2\nview = \"overhead\"\n").unwrap_err().to_string();
        assert!(e.contains("/data/run1/run.toml") && e.contains("`fps`") && e.contains("missing"), "{e}");
        let e = parse("fps = -3\nmm_per_px = 0.2\nview = \"overhead\"\n").unwrap_err().to_string();
        assert!(e.contains("`fps`") && e.contains("> 0"), "{e}");
        let e = parse("fps = 100\nmm_per_px = \"big\"\nview = \"overhead\"\n").unwrap_err().to_string();
        assert!(e.contains("`mm_per_px`"), "{e}");
        let e = parse("fps = 100\nmm_per_px = 1\nview = \"top\"\n").unwrap_err().to_string();
        assert!(e.contains("`view`") && e.contains("xray-dorsal"), "{e}");
        let e = parse("fps = 100\nview = \"overhead\"\n").unwrap_err().to_string();
        assert!(e.contains("mm_per_px or a [calibration]"), "{e}");
        let e = parse("fps = 100\nmm_per_px = 1\nview = \"overhead\"\nstart_s = 2\nend_s = 1\n").unwrap_err().to_string();
        assert!(e.contains("`end_s`"), "{e}");
        let e = parse("fps = = 1").unwrap_err().to_string();
        assert!(e.contains("not a valid run.toml"), "{e}");
    }

    #[test]
    fn window_selects_times() {
        let c = parse("fps = 100\nmm_per_px = 1\nview = \"visible\"\nstart_s = 0.5\nend_s = 1.0\n").unwrap();
        assert!(!c.in_window(0.49));
        assert!(c.in_window(0.5) && c.in_window(1.0));
        assert!(!c.in_window(1.01));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        /// Random bytes never panic the parser: they parse or give an error naming the file.
        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            if let Err(e) = parse(&text) {
                proptest::prop_assert!(e.to_string().contains("/data/run1/run.toml"));
            }
        }

        /// Near-valid files (valid keys, random values) never panic either.
        #[test]
        fn random_values_never_panic(fps in "[-0-9.e+a-z\"]{0,8}", mm in "[-0-9.e+\"]{0,6}", view in "[a-z-]{0,14}") {
            let text = format!("fps = {fps}\nmm_per_px = {mm}\nview = \"{view}\"\n");
            let _ = parse(&text);
        }
    }

    #[test]
    fn a_key_like_a_known_one_is_a_warning_and_metadata_may_be_a_table() {
        let c = parse(
            "fps = 250\nmm_per_px = 0.1\nview = \"overhead\"\npolarty = \"dark-on-light\"\nmedium = \"glass\"\n\
                       [metadata]\nsubject = \"S3\"\ntrial = 2\n",
        )
        .unwrap();
        assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
        assert!(c.warnings[0].contains("`polarty`") && c.warnings[0].contains("`polarity`"), "{}", c.warnings[0]);
        assert_eq!(c.polarity, Polarity::Auto, "a typo is not read as the key");
        for (k, v) in [("polarty", "dark-on-light"), ("medium", "glass"), ("subject", "S3"), ("trial", "2")] {
            assert_eq!(c.metadata.get(k).map(String::as_str), Some(v), "{k}");
        }
        assert!(!c.metadata.contains_key("metadata"));
        let twice = parse("fps = 250\nmm_per_px = 0.1\nview = \"overhead\"\nmedium = \"a\"\n[metadata]\nmedium = \"b\"\n").unwrap_err();
        assert!(twice.to_string().contains("metadata.medium"), "{twice}");
        assert_eq!(nearest_known_key("packing"), None);
        assert_eq!(nearest_known_key("fish"), None, "short keys: one edit at most");
        assert_eq!(nearest_known_key("fsp"), Some("fps"), "a swap is one edit");
        assert_eq!(nearest_known_key("fp"), Some("fps"));
        assert_eq!(edit_distance("polarity", "polariyt"), 1);
    }
}
