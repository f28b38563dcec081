//! PNG copies of the SVG charts, rendered with resvg. Text needs a sans-serif font on the system
//! (Debian's fonts-dejavu-core, which `make` installs): where none is found, no PNG is written
//! and the caller says so.

use resvg::usvg::{fontdb, Options, Tree};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// The fonts found once per process, and the sans-serif family charts are drawn in (`None`
/// when the system has none of the usual ones).
fn fonts() -> &'static (Arc<fontdb::Database>, Option<String>) {
    static FONTS: OnceLock<(Arc<fontdb::Database>, Option<String>)> = OnceLock::new();
    FONTS.get_or_init(|| {
        let mut db = fontdb::Database::new();
        db.load_system_fonts();
        let families: Vec<String> = db.faces().flat_map(|f| f.families.iter().map(|(n, _)| n.clone())).collect();
        let sans = ["DejaVu Sans", "Liberation Sans", "Noto Sans", "FreeSans", "Arial", "Helvetica"]
            .iter()
            .find(|f| families.iter().any(|g| g == *f))
            .map(|f| f.to_string());
        if let Some(f) = &sans {
            db.set_sans_serif_family(f.clone());
            hold_in_memory(&mut db, f);
        }
        (Arc::new(db), sans)
    })
}

/// Reads the files of `family`'s faces into memory, once. fontdb (built without memory maps)
/// otherwise reads a face's whole file at every use, and text layout uses it per span and per
/// glyph: a run's report read DejaVu Sans (0.7 MB) 4644 times, half a second of system time.
/// The other families stay on disk, for the rare glyph the chosen one lacks.
fn hold_in_memory(db: &mut fontdb::Database, family: &str) {
    let files: Vec<PathBuf> = db
        .faces()
        .filter(|f| f.families.iter().any(|(n, _)| n == family))
        .filter_map(|f| match &f.source {
            fontdb::Source::File(path) => Some(path.clone()),
            _ => None,
        })
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    for path in files {
        let Ok(data) = std::fs::read(&path) else { continue };
        let on_disk: Vec<fontdb::ID> =
            db.faces().filter(|f| matches!(&f.source, fontdb::Source::File(p) if *p == path)).map(|f| f.id).collect();
        on_disk.into_iter().for_each(|id| db.remove_face(id));
        db.load_font_data(data);
    }
}

/// Loads the system's fonts for the PNG copies now (tens of milliseconds, once a process), so
/// a caller can do it on a spare thread while other work runs, not when the first figure waits.
pub fn load_fonts() {
    fonts();
}

/// The PNG of `svg`, or `None` where the system has no sans-serif font to draw its text in.
pub fn svg_to_png(svg: &str) -> Result<Option<Vec<u8>>, crate::ReportError> {
    let (db, sans) = fonts();
    if sans.is_none() {
        return Ok(None);
    }
    let opt = Options { fontdb: db.clone(), ..Options::default() };
    let tree = Tree::from_str(svg, &opt).map_err(|e| png_error(format!("rendering it: {e}")))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| png_error("an empty chart".into()))?;
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map(Some).map_err(|e| png_error(format!("encoding it: {e}")))
}

/// Writes `svg` to `path` (an `.svg`) and its PNG beside it (same name, `.png`) where fonts
/// allow; returns the files written.
pub fn write_figure(path: &Path, svg: &str) -> Result<Vec<PathBuf>, crate::ReportError> {
    sandswim_core::atomic_file::write_bytes_atomic(path, svg.as_bytes()).map_err(crate::ReportError::from)?;
    let mut written = vec![path.to_path_buf()];
    if let Some(png) = svg_to_png(svg)? {
        let p = path.with_extension("png");
        sandswim_core::atomic_file::write_bytes_atomic(&p, &png).map_err(crate::ReportError::from)?;
        written.push(p);
    }
    Ok(written)
}

/// Why a chart has no PNG, when it has none (for the report to say).
pub fn png_missing() -> Option<&'static str> {
    fonts().1.is_none().then_some(
        "no PNG copies of the figures: no sans-serif font found (DejaVu Sans, Liberation Sans, Noto Sans, \
        FreeSans; Debian: fonts-dejavu-core)",
    )
}

fn png_error(message: String) -> crate::ReportError {
    crate::ReportError::Chart { chart: "PNG copy".into(), message }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chart's PNG has the chart's size and, where a font is found, its text drawn (the
    /// image holds dark pixels where the title is).
    #[test]
    fn a_chart_becomes_a_png_of_its_size() {
        let svg =
            crate::charts::lines::lines_svg("a title", "x (mm)", "y (s)", &[("a".to_string(), vec![(0.0, 1.0), (1.0, 2.0)])]).unwrap();
        match svg_to_png(&svg).unwrap() {
            Some(png) => {
                let img = image::load_from_memory(&png).unwrap().to_rgb8();
                assert_eq!((img.width(), img.height()), (760, 460));
                let dark = (300..460).flat_map(|x| (5..30).map(move |y| (x, y))).filter(|&(x, y)| img.get_pixel(x, y).0[0] < 128).count();
                assert!(dark > 20, "the title is drawn: {dark} dark pixels");
            }
            None => assert!(png_missing().is_some()),
        }
    }

    /// The family charts are drawn in is held in memory (read once): a face left on disk is
    /// read whole at every use.
    #[test]
    fn the_chart_family_is_held_in_memory() {
        let (db, sans) = fonts();
        let Some(sans) = sans else { return assert!(png_missing().is_some()) };
        let in_memory = |f: &fontdb::FaceInfo| matches!(f.source, fontdb::Source::Binary(_));
        let ours: Vec<&fontdb::FaceInfo> = db.faces().filter(|f| f.families.iter().any(|(n, _)| n == sans)).collect();
        assert!(!ours.is_empty() && ours.iter().all(|f| in_memory(f)), "{sans}'s faces are all in memory");
    }
}
