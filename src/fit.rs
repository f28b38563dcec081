//! From a tracked run's `midlines.csv` (or `markers.csv`) to its fitted kinematics, the summary
//! row's columns and `fit.json`.

use sandswim_fitting::{fit_markers, fit_run_in_medium, Acceptance, Estimate, MarkerFit, MarkerSeries, MidlineSeries, RunFit};
use sandswim_ingest::RunFolder;
use sandswim_reports::{Kinematics, SummaryRow, Value};
use serde::Serialize;
use std::path::Path;

/// Bumped when fitting changes what it reports, so `process` refits older outputs.
pub const FIT_VERSION: u32 = 3;

pub enum Fitted {
    Midline(Box<RunFit>),
    Markers(MarkerFit),
}

fn value(e: &Estimate) -> Value {
    Value::new(e.value, e.se)
}

impl Fitted {
    pub fn rejected(&self) -> Option<String> {
        match self {
            Fitted::Midline(f) => f.rejected.clone(),
            Fitted::Markers(f) => f.rejected.clone(),
        }
    }

    /// Why η is left empty, where it is (the run is still fitted).
    pub fn eta_missing(&self) -> Option<String> {
        match self {
            Fitted::Midline(f) => f.eta_missing.clone(),
            Fitted::Markers(_) => None,
        }
    }

    pub fn midline_length_mm(&self) -> Option<f64> {
        match self {
            Fitted::Midline(f) => Some(f.midline_length_mm),
            Fitted::Markers(_) => None,
        }
    }

    pub fn kinematics(&self) -> Kinematics {
        match self {
            Fitted::Midline(f) => Kinematics {
                cycles: Some(f.cycles),
                amplitude_mm: value(&f.amplitude_mm),
                wavelength_mm: value(&f.wavelength_mm),
                amplitude_to_wavelength: value(&f.amplitude_to_wavelength),
                frequency_hz: value(&f.frequency_hz),
                wave_speed_mm_s: value(&f.wave_speed_mm_s),
                forward_speed_mm_s: value(&f.forward_speed_mm_s),
                wave_efficiency: value(&f.wave_efficiency),
                periods_on_body: value(&f.periods_on_body),
                r2: Some(f.r2),
            },
            Fitted::Markers(f) => Kinematics {
                cycles: Some(f.cycles),
                wavelength_mm: Value { value: f.wavelength_mm, se: None },
                frequency_hz: value(&f.frequency_hz),
                wave_speed_mm_s: f.wave_speed_mm_s.as_ref().map(value).unwrap_or_default(),
                forward_speed_mm_s: value(&f.forward_speed_mm_s),
                wave_efficiency: f.wave_efficiency.as_ref().map(value).unwrap_or_default(),
                r2: Some(f.r2),
                ..Default::default()
            },
        }
    }
}

/// The acceptance rules of a run: the defaults, `max_turn_deg` from `run.toml` if given.
pub fn acceptance(folder: &RunFolder) -> anyhow::Result<Acceptance> {
    let mut rules = Acceptance::default();
    if let Some(v) = folder.config.metadata.get("max_turn_deg") {
        rules.max_turn_deg = v.parse::<f64>().ok().filter(|d| *d > 0.0).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: key `max_turn_deg`: expected a positive number of degrees, found `{v}`",
                folder.dir.join("run.toml").display()
            )
        })?;
    }
    Ok(rules)
}

/// Fits what tracking wrote for the run (`mode` is the tracking summary's).
pub fn fit_tracked(folder: &RunFolder, run_out: &Path, mode: &str) -> anyhow::Result<Fitted> {
    let rules = acceptance(folder)?;
    if mode == "markers" {
        let series = MarkerSeries::read_csv(&run_out.join("markers.csv")).map_err(anyhow::Error::msg)?;
        Ok(Fitted::Markers(fit_markers(&series, folder.config.wavelength_mm, &rules).map_err(anyhow::Error::msg)?))
    } else {
        let series = MidlineSeries::read_csv(&run_out.join("midlines.csv")).map_err(anyhow::Error::msg)?;
        Ok(Fitted::Midline(Box::new(fit_run_in_medium(&series, &rules, folder.config.medium_speed_mm_s()).map_err(anyhow::Error::msg)?)))
    }
}

#[derive(Serialize)]
struct FitJson<'a> {
    summary: &'a SummaryRow,
    #[serde(skip_serializing_if = "Option::is_none")]
    fit: Option<&'a RunFit>,
    #[serde(skip_serializing_if = "Option::is_none")]
    markers: Option<&'a MarkerFit>,
}

/// `fit.json`: the summary row, then the fit's per-window results and diagnostics.
pub fn write_fit_json(path: &Path, row: &SummaryRow, fitted: &Fitted) -> anyhow::Result<()> {
    let (fit, markers) = match fitted {
        Fitted::Midline(f) => (Some(f.as_ref()), None),
        Fitted::Markers(m) => (None, Some(m)),
    };
    let json = serde_json::to_vec_pretty(&FitJson { summary: row, fit, markers })?;
    sandswim_core::atomic_file::write_bytes_atomic(path, &json)?;
    Ok(())
}
