//! `OUT/report.html`: one self-contained page a browser opens offline (no network; styles and
//! the table-sorting script inline, figures in `OUT/report/`, overlays linked from the runs'
//! folders). Top: every run with its status, reason and fitted values ± SE (sortable; rejected
//! and failed runs shown with their reasons), the groups' table and η chart. Then one section per
//! run: what tracking decided (background, polarity, method, head), the fit's notes, overlay
//! frames, the kymograph, the wave fitted against the data and the amplitude along the body.

use crate::charts::eta_slope::{eta_slope_svg, EtaGroup};
use crate::charts::flags::flags_svg;
use crate::charts::kymograph::kymograph_svg;
use crate::charts::lines::lines_svg;
use crate::charts::png::{png_missing, write_figure};
use crate::charts::strip::{strip_svg, StripGroup};
use crate::charts::wave_fit::{amplitude_envelope_svg, wave_fit_svg};
use crate::summary::{RunStatus, SummaryRow, Value};
use sandswim_core::atomic_file::write_bytes_atomic;
use sandswim_fitting::MidlineSeries;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One group's line in the report: its label, N, η ± SE and the runs behind its chart.
pub struct ReportGroup {
    pub eta: EtaGroup,
    /// Its runs' (value, SE) of A/λ, f and η, for the strip plot.
    pub runs: [Vec<(f64, f64)>; 3],
    /// Extra columns (name, value) shown in the groups' table.
    pub columns: Vec<(String, String)>,
}

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A file name for a run's figures (its path with separators turned to `__`).
fn slug(run: &str) -> String {
    run.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' { c } else { '_' }).collect()
}

fn value_cell(v: &Value, digits: usize) -> String {
    match (v.value, v.se) {
        (Some(x), Some(se)) if x.is_finite() => format!("<td data-v=\"{x}\">{x:.digits$} <span class=\"se\">± {se:.digits$}</span></td>"),
        (Some(x), _) if x.is_finite() => format!("<td data-v=\"{x}\">{x:.digits$}</td>"),
        _ => "<td data-v=\"\"></td>".into(),
    }
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em;max-width:1200px;color:#222}table{border-collapse:collapse;margin:1em 0;\
    font-size:13px}th,td{border:1px solid #ccc;padding:3px 6px;text-align:right}th{background:#eee;cursor:pointer;user-select:none}td.l,\
    th.l{text-align:left}.se{color:#777}.ok{color:#070}.rejected{color:#a60}.failed{color:#b00}section{border-top:2px solid #ddd;\
    margin-top:2em}img.fig{max-width:100%;border:1px solid #eee}img.ov{max-width:32%;margin:2px;border:1px solid #eee}dl{display:grid;\
    grid-template-columns:max-content auto;gap:2px 12px;font-size:13px}dt{font-weight:bold}dd{margin:0}";

/// Sorts a table by the clicked header's column (numbers by `data-v`, else by text).
const SORT: &str = "document.querySelectorAll('table.sortable th').forEach(function(th,i){th.addEventListener('click',function(){var \
    t=th.closest('table'),b=t.tBodies[0],r=Array.prototype.slice.call(b.rows),d=th.dataset.dir==='a'?-1:1;th.dataset.dir=d>0?'a':'d';\
    r.sort(function(x,y){var a=x.cells[i],c=y.cells[i],p=parseFloat(a.dataset.v),q=parseFloat(c.dataset.v);if(!isNaN(p)&&!isNaN(q))return \
    d*(p-q);return d*a.textContent.localeCompare(c.textContent)});r.forEach(function(x){b.appendChild(x)})})});";

/// What one run's section shows, read from its folder.
struct RunFigures {
    svgs: Vec<(String, PathBuf)>,
    overlays: Vec<String>,
    tracking: Vec<(String, String)>,
    notes: Vec<String>,
    problems: Vec<String>,
}

/// Draws one run's figures into `figures` and gathers its section's facts.
/// The depth-against-time figure of a side view's `side.csv` (None without the file).
fn depth_figure(side_csv: &Path) -> Option<Result<String, crate::ReportError>> {
    let mut reader = csv::Reader::from_path(side_csv).ok()?;
    let header = reader.headers().ok()?.clone();
    let col = |n: &str| header.iter().position(|h| h == n);
    let (t, cols) =
        (col("t_s")?, [("head", col("head_depth_mm")?), ("tail", col("tail_depth_mm")?), ("mid-line mean", col("mean_depth_mm")?)]);
    let records: Vec<csv::StringRecord> = reader.records().flatten().collect();
    let value = |r: &csv::StringRecord, c: usize| r.get(c).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    let series: Vec<(String, Vec<(f64, f64)>)> =
        cols.iter().map(|(name, c)| (name.to_string(), records.iter().map(|r| (value(r, t), value(r, *c))).collect())).collect();
    Some(lines_svg("depth below the sand's surface (the frames with the whole body tracked)", "time (s)", "depth (mm)", &series))
}

fn run_figures(out: &Path, row: &SummaryRow, figures: &Path) -> RunFigures {
    let run_dir = out.join(&row.run);
    let mut r = RunFigures { svgs: Vec::new(), overlays: Vec::new(), tracking: Vec::new(), notes: Vec::new(), problems: Vec::new() };
    // The figures to draw: what each shows, its file, and its SVG (or the problem making it).
    let mut pending: Vec<(&'static str, String, Result<String, String>)> = Vec::new();
    // Overlay frames (the first three, by name).
    if let Ok(dir) = std::fs::read_dir(run_dir.join("overlay")) {
        let mut pngs: Vec<String> =
            dir.flatten().filter_map(|e| e.file_name().into_string().ok()).filter(|n| n.ends_with(".png")).collect();
        pngs.sort();
        r.overlays = pngs.into_iter().take(3).map(|n| format!("{}/overlay/{n}", row.run)).collect();
    }
    // What tracking decided.
    if let Ok(text) = std::fs::read_to_string(run_dir.join("tracking.json")) {
        if let Ok(t) = serde_json::from_str::<serde_json::Value>(&text) {
            let s = |v: &serde_json::Value| v.as_str().map(str::to_string).unwrap_or_else(|| v.to_string());
            for (key, label) in [("method_why", "method"), ("polarity", "polarity"), ("low_threshold", "faint parts' threshold")] {
                if let Some(v) = t.get(key).filter(|v| !v.is_null()) {
                    r.tracking.push((label.into(), s(v)));
                }
            }
            if let Some(b) = t.get("background") {
                r.tracking.push(("background".into(), format!("{}: {}", s(&b["kind"]), s(&b["why"]))));
            }
            if let Some(f) = t.get("flicker").filter(|f| !f.is_null()) {
                r.tracking.push(("lamp".into(), s(&f["why"])));
            }
            if let Some(h) = t.get("head").and_then(|h| h.as_array()) {
                let certain = h.iter().filter(|s| s["certain"].as_bool() == Some(true)).count();
                let why: Vec<String> =
                    h.iter().take(4).map(|seg| format!("frames from {}: {} ({})", seg["first"], seg["frames"], s(&seg["why"]))).collect();
                r.tracking.push((
                    "head".into(),
                    format!(
                        "{} segment{}, {certain} certain; {}{}",
                        h.len(),
                        if h.len() == 1 { "" } else { "s" },
                        why.join("; "),
                        if h.len() > 4 { "; …" } else { "" }
                    ),
                ));
            }
            if let Some(f) = t.get("flag_counts") {
                r.tracking.push(("flags".into(), f.to_string()));
            }
        }
    }
    // The fit's notes, and the frequency and amplitude the figures draw.
    let (mut freq, mut amp) = (row.kinematics.frequency_hz.value, row.kinematics.amplitude_mm.value);
    if let Ok(text) = std::fs::read_to_string(run_dir.join("fit.json")) {
        if let Ok(f) = serde_json::from_str::<serde_json::Value>(&text) {
            if let Some(notes) = f["fit"]["notes"].as_array() {
                r.notes = notes.iter().filter_map(|n| n.as_str().map(str::to_string)).collect();
            }
            freq = freq.or(f["fit"]["frequency_hz"]["value"].as_f64());
            amp = amp.or(f["fit"]["amplitude_mm"]["value"].as_f64());
        }
    }
    let midlines = run_dir.join("midlines.csv");
    if !midlines.is_file() {
        return r;
    }
    let series = match MidlineSeries::read_csv(&midlines) {
        Ok(s) => s,
        Err(e) => {
            r.problems.push(e.to_string());
            return r;
        }
    };
    // Flags over time: each frame's flags (its first station's row).
    if let Ok(mut reader) = csv::Reader::from_path(&midlines) {
        let header = reader.headers().cloned().unwrap_or_default();
        let col = |n: &str| header.iter().position(|h| h == n);
        if let (Some(ct), Some(cs), Some(cf)) = (col("t_s"), col("station"), col("flags")) {
            let frames: Vec<(f64, Vec<String>)> = reader
                .records()
                .flatten()
                .filter(|r| r.get(cs) == Some("0"))
                .filter_map(|r| {
                    Some((
                        r.get(ct)?.parse().ok()?,
                        r.get(cf).unwrap_or("").split([';', '|', ' ']).filter(|f| !f.is_empty()).map(str::to_string).collect(),
                    ))
                })
                .collect();
            match flags_svg("flags over time", &frames) {
                Ok(Some(svg)) => pending.push(("flags", format!("{}-flags.svg", slug(&row.run)), Ok(svg))),
                Ok(None) => {}
                Err(e) => pending.push(("flags", String::new(), Err(e.to_string()))),
            }
        }
    }
    // A side view's depth against time (side.csv: head, tail and mean depth of the mid-line).
    if let Some(svg) = depth_figure(&run_dir.join("side.csv")) {
        pending.push(("depth", format!("{}-depth.svg", slug(&row.run)), svg.map_err(|e| format!("depth: {e}"))));
    }
    let lateral = series.lateral_displacement();
    let length = row.body_length_mm.filter(|l| l.is_finite() && *l > 0.0).unwrap_or((series.k.max(2) - 1) as f64);
    let name = slug(&row.run);
    let mut add = |what: &'static str, file: String, svg: Result<String, crate::ReportError>| {
        pending.push((what, file, svg.map_err(|e| format!("{what}: {e}"))))
    };
    add(
        "kymograph",
        format!("{name}-kymograph.svg"),
        kymograph_svg("lateral displacement along the body", &lateral, series.k, &series.t_s, length, 240),
    );
    if let Some(f) = freq.filter(|f| f.is_finite() && *f > 0.0) {
        let k = series.k;
        let picked: Vec<(usize, String)> = [0.25, 0.5, 0.75]
            .iter()
            .map(|&u| (((k - 1) as f64 * u).round() as usize, format!("station at {:.0} % of the body", 100.0 * u)))
            .collect();
        add(
            "wave fit",
            format!("{name}-wave-fit.svg"),
            wave_fit_svg(&format!("lateral displacement, and the sinusoid at f = {f:.3} Hz"), &lateral, k, &series.t_s, f, &picked),
        );
        add(
            "amplitude",
            format!("{name}-amplitude.svg"),
            amplitude_envelope_svg("amplitude along the body", &lateral, k, &series.t_s, length, f, amp.unwrap_or(f64::NAN)),
        );
    }
    // The figures' files (each an SVG and its PNG, 20-90 ms to draw) written at once, then
    // listed in order.
    use rayon::prelude::*;
    let written: Vec<(&str, Result<PathBuf, String>)> = pending
        .into_par_iter()
        .map(|(what, file, svg)| {
            let path = figures.join(file);
            (what, svg.and_then(|svg| write_figure(&path, &svg).map(|_| path).map_err(|e| e.to_string())))
        })
        .collect();
    for (what, result) in written {
        match result {
            Ok(path) => r.svgs.push((what.to_string(), path)),
            Err(e) => r.problems.push(e),
        }
    }
    r
}

/// The page's head, the study's table of runs, and the groups' table and figures.
fn study_section(title: &str, rows: &[SummaryRow], groups: &[ReportGroup], figures: &Path) -> Result<String, crate::ReportError> {
    let count = |s: RunStatus| rows.iter().filter(|r| r.status == s).count();
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n",
        escape(title)
    );
    let _ = writeln!(
        h,
        "<h1>{}</h1>\n<p>{} runs: <span class=\"ok\">{} ok</span>, <span class=\"rejected\">{} rejected</span>, <span class=\"failed\">{} \
            failed</span>. Tables: <a href=\"summary.csv\">summary.csv</a>, <a href=\"groups.csv\">groups.csv</a>. Click a column's header \
            to sort by it. {}</p>",
        escape(title),
        rows.len(),
        count(RunStatus::Ok),
        count(RunStatus::Rejected),
        count(RunStatus::Failed),
        escape(png_missing().unwrap_or("Each figure in report/ has a PNG copy beside its SVG."))
    );
    // The study's table.
    h.push_str(
        "<h2>Runs</h2>\n<table class=\"sortable\" id=\"runs\"><thead><tr><th class=\"l\">run</th><th class=\"l\">status</th><th \
            class=\"l\">reason</th><th>frames tracked</th><th>A (mm)</th><th>λ (mm)</th><th>A/λ</th><th>f (Hz)</th><th>v_x \
            (mm/s)</th><th>η</th><th>R²</th></tr></thead><tbody>\n",
    );
    for r in rows {
        let k = &r.kinematics;
        let tracked = match (r.frames_tracked, r.frames) {
            (Some(t), Some(f)) => format!("<td data-v=\"{t}\">{t} / {f}</td>"),
            (Some(t), None) => format!("<td data-v=\"{t}\">{t}</td>"),
            _ => "<td data-v=\"\"></td>".into(),
        };
        let r2 = k.r2.map_or("<td data-v=\"\"></td>".into(), |v| format!("<td data-v=\"{v}\">{v:.3}</td>"));
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><a href=\"#run-{}\">{}</a></td><td class=\"l {}\">{}</td><td class=\"l\">{}</td>{tracked}{}{}{}{}{}{}{r2}</tr>",
            slug(&r.run),
            escape(&r.run),
            r.status.name(),
            r.status.name(),
            escape(&r.reason),
            value_cell(&k.amplitude_mm, 3),
            value_cell(&k.wavelength_mm, 2),
            value_cell(&k.amplitude_to_wavelength, 3),
            value_cell(&k.frequency_hz, 3),
            value_cell(&k.forward_speed_mm_s, 2),
            value_cell(&k.wave_efficiency, 3)
        );
    }
    h.push_str("</tbody></table>\n");
    // The groups.
    if !groups.is_empty() {
        h.push_str(
            "<h2>Groups</h2>\n<table class=\"sortable\" id=\"groups\"><thead><tr><th class=\"l\">group</th><th>N</th><th>η (slope of v_x/λ \
                against f)</th>",
        );
        let extra: Vec<&String> = groups[0].columns.iter().map(|(n, _)| n).collect();
        for n in &extra {
            let _ = write!(h, "<th>{}</th>", escape(n));
        }
        h.push_str("</tr></thead><tbody>\n");
        for g in groups {
            let _ = write!(
                h,
                "<tr><td class=\"l\">{}</td><td data-v=\"{}\">{}</td>{}",
                escape(&g.eta.label),
                g.eta.points.len(),
                g.eta.points.len(),
                value_cell(&Value::new(g.eta.slope, g.eta.slope_se), 3)
            );
            for (_, v) in &g.columns {
                let _ = write!(h, "<td>{}</td>", escape(v));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody></table>\n");
        match eta_slope_svg("v_x/λ against f: η is the slope", &groups.iter().map(|g| g.eta.clone()).collect::<Vec<_>>()) {
            Ok(svg) => {
                write_figure(&figures.join("eta.svg"), &svg)?;
                h.push_str("<p><img class=\"fig\" src=\"report/eta.svg\" alt=\"v_x/λ against f per group, η the slope\"></p>\n");
            }
            Err(e) => {
                let _ = writeln!(h, "<p class=\"failed\">{}</p>", escape(&e.to_string()));
            }
        }
        // The strips are labelled by the groups' values alone (`packing = loose` → `loose`).
        let short = |l: &str| l.split(", ").map(|p| p.rsplit(" = ").next().unwrap_or(p)).collect::<Vec<_>>().join(", ");
        let strips: Vec<StripGroup> = groups.iter().map(|g| StripGroup { label: short(&g.eta.label), values: g.runs.to_vec() }).collect();
        match strip_svg("each group's runs (± SE)", &["A/λ", "f (Hz)", "η"], &strips) {
            Ok(svg) => {
                write_figure(&figures.join("groups-strip.svg"), &svg)?;
                h.push_str("<p><img class=\"fig\" src=\"report/groups-strip.svg\" alt=\"A/λ, f and η of each group's runs\"></p>\n");
            }
            Err(e) => {
                let _ = writeln!(h, "<p class=\"failed\">{}</p>", escape(&e.to_string()));
            }
        }
    }
    Ok(h)
}

/// Writes `OUT/report.html` and its figures in `OUT/report/`; returns the page's path.
pub fn write_report(out: &Path, title: &str, rows: &[SummaryRow], groups: &[ReportGroup]) -> Result<PathBuf, crate::ReportError> {
    let figures = out.join("report");
    std::fs::create_dir_all(&figures).map_err(|e| crate::ReportError::io(&figures, e))?;
    // The study's tables and figures, and one section per run, drawn at once (a PNG copy
    // takes 20–90 ms; the runs' figures in parallel too).
    let (head, all_figures) = rayon::join(
        || study_section(title, rows, groups, &figures),
        || {
            use rayon::prelude::*;
            rows.par_iter().map(|r| run_figures(out, r, &figures)).collect::<Vec<RunFigures>>()
        },
    );
    let mut h = head?;
    for (r, fig) in rows.iter().zip(all_figures) {
        let _ = writeln!(
            h,
            "<section id=\"run-{}\"><h2>{}</h2>\n<p class=\"{}\"><b>{}</b>{}</p>",
            slug(&r.run),
            escape(&r.run),
            r.status.name(),
            r.status.name(),
            if r.reason.is_empty() { String::new() } else { format!(": {}", escape(&r.reason)) }
        );
        if !fig.tracking.is_empty() {
            h.push_str("<dl>");
            for (k, v) in &fig.tracking {
                let _ = write!(h, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
            }
            h.push_str("</dl>\n");
        }
        if !fig.notes.is_empty() {
            h.push_str("<p>The fit's notes:</p><ul>");
            for n in &fig.notes {
                let _ = write!(h, "<li>{}</li>", escape(n));
            }
            h.push_str("</ul>\n");
        }
        if !fig.overlays.is_empty() {
            h.push_str("<p>");
            for o in &fig.overlays {
                let _ = write!(h, "<img class=\"ov\" src=\"{}\" alt=\"overlay {}\">", escape(o), escape(o));
            }
            h.push_str("</p>\n");
        }
        for (what, path) in &fig.svgs {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let _ = writeln!(h, "<p><img class=\"fig\" src=\"report/{}\" alt=\"{}\"></p>", escape(&name), escape(what));
        }
        for p in &fig.problems {
            let _ = writeln!(h, "<p class=\"failed\">{}</p>", escape(p));
        }
        h.push_str("</section>\n");
    }
    let _ = write!(h, "<script>{SORT}</script>\n</body></html>\n");
    let page = out.join("report.html");
    write_bytes_atomic(&page, h.as_bytes()).map_err(crate::ReportError::from)?;
    Ok(page)
}

/// Writes a comparison page (`compare`): its table (`header`, `rows` of cells) and the figure
/// `figure` (a file beside the page), at `page`.
pub fn write_table_page(
    page: &Path,
    title: &str,
    intro: &str,
    header: &[String],
    rows: &[Vec<String>],
    figure: Option<&str>,
) -> Result<(), crate::ReportError> {
    let figures: Vec<(String, String)> = figure.map(|f| ("simulated against measured".to_string(), f.to_string())).into_iter().collect();
    write_table_figures_page(page, title, intro, header, rows, &figures)
}

/// [`write_table_page`] with any number of figures (alt text, file beside the page) under the
/// table (`predict`).
pub fn write_table_figures_page(
    page: &Path,
    title: &str,
    intro: &str,
    header: &[String],
    rows: &[Vec<String>],
    figures: &[(String, String)],
) -> Result<(), crate::ReportError> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta \
            charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n<h1>{}</h1>\n<p>{}</p>\n",
        escape(title),
        escape(title),
        escape(intro)
    );
    h.push_str("<table class=\"sortable\" id=\"compare\"><thead><tr>");
    for c in header {
        let _ = write!(h, "<th>{}</th>", escape(c));
    }
    h.push_str("</tr></thead><tbody>\n");
    for r in rows {
        h.push_str("<tr>");
        for c in r {
            let v: f64 = c.parse().unwrap_or(f64::NAN);
            let _ = write!(h, "<td data-v=\"{}\">{}</td>", if v.is_finite() { v.to_string() } else { String::new() }, escape(c));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n");
    for (alt, f) in figures {
        let _ = writeln!(h, "<p><img class=\"fig\" src=\"{}\" alt=\"{}\"></p>", escape(f), escape(alt));
    }
    let _ = write!(h, "<script>{SORT}</script>\n</body></html>\n");
    write_bytes_atomic(page, h.as_bytes()).map_err(crate::ReportError::from)
}

/// Writes a page of figures (`reproduce`): a paragraph of links (name, relative path), then
/// each figure (title, file beside the page).
pub fn write_figure_page(
    page: &Path,
    title: &str,
    intro: &str,
    links: &[(String, String)],
    figures: &[(String, String)],
) -> Result<(), crate::ReportError> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta \
            charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n<h1>{}</h1>\n<p>{}</p>\n<p>",
        escape(title),
        escape(title),
        escape(intro)
    );
    for (i, (name, href)) in links.iter().enumerate() {
        let _ = write!(h, "{}<a href=\"{}\">{}</a>", if i > 0 { " · " } else { "" }, escape(href), escape(name));
    }
    h.push_str("</p>\n");
    for (t, file) in figures {
        let _ = writeln!(h, "<h2>{}</h2>\n<p><img class=\"fig\" src=\"{}\" alt=\"{}\"></p>", escape(t), escape(file), escape(t));
    }
    h.push_str("</body></html>\n");
    write_bytes_atomic(page, h.as_bytes()).map_err(crate::ReportError::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
    }

    /// Every row is in the table, reasons included and escaped; a run folder without files gets
    /// a section without figures.
    #[test]
    fn the_table_holds_every_run() {
        let dir = tempfile::tempdir().unwrap();
        let mut ok = SummaryRow::failed("a/ok", String::new());
        ok.status = RunStatus::Ok;
        ok.kinematics.wave_efficiency = Value::new(0.51, 0.01);
        let bad = SummaryRow::failed("b <broken>", "frames/0003.png: not a PNG".into());
        let page = write_report(dir.path(), "study", &[ok, bad], &[]).unwrap();
        let html = std::fs::read_to_string(page).unwrap();
        assert_eq!(html.matches("<tr><td class=\"l\"><a href=\"#run-").count(), 2);
        assert!(
            html.contains("b &lt;broken&gt;")
                && html.contains("frames/0003.png: not a PNG")
                && html.contains("0.510 <span class=\"se\">± 0.010</span>")
        );
        assert!(html.contains("id=\"run-a_ok\"") && html.contains("id=\"run-b__broken_\""));
    }
}
