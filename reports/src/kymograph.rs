//! A kymograph: lateral displacement of each body-fixed station (rows: time, columns: station,
//! snout on the left) as a diverging-colour PNG — the thesis' Fig. 23 view of the wave running
//! down the body.

use sandswim_ingest::atomic_file::write_bytes_atomic;
use sandswim_ingest::IngestError;
use std::path::Path;

/// Diverging blue–white–red for v in [−1, 1].
fn colour(v: f64) -> [u8; 3] {
    let v = v.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| (a + (b - a) * u).round() as u8;
    if v < 0.0 {
        let u = -v;
        [lerp(255.0, 33.0, u), lerp(255.0, 102.0, u), lerp(255.0, 172.0, u)]
    } else {
        [lerp(255.0, 178.0, v), lerp(255.0, 24.0, v), lerp(255.0, 43.0, v)]
    }
}

/// Writes the kymograph of `lateral` (frames × stations, row-major, mm; NaN where untracked,
/// drawn grey), each cell `scale` pixels wide.
pub fn write_kymograph(path: &Path, lateral: &[f64], stations: usize, scale: u32) -> Result<(), IngestError> {
    let frames = lateral.len() / stations.max(1);
    let max = lateral.iter().filter(|v| v.is_finite()).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-9);
    let (w, h) = (stations as u32 * scale, frames as u32);
    let mut img = image::RgbImage::new(w.max(1), h.max(1));
    for (y, row) in lateral.chunks(stations).enumerate() {
        for (s, v) in row.iter().enumerate() {
            let c = if v.is_finite() { colour(v / max) } else { [128, 128, 128] };
            for dx in 0..scale {
                img.put_pixel(s as u32 * scale + dx, y as u32, image::Rgb(c));
            }
        }
    }
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(|e| IngestError::Write { path: path.to_path_buf(), message: e.to_string() })?;
    write_bytes_atomic(path, &png)
}

#[cfg(test)]
mod tests {
    #[test]
    fn writes_a_png_of_the_right_size() {
        let tmp = tempfile::tempdir().unwrap();
        let lateral: Vec<f64> = (0..30).flat_map(|t| (0..5).map(move |s| ((t + s) as f64).sin())).collect();
        let p = tmp.path().join("k.png");
        super::write_kymograph(&p, &lateral, 5, 4).unwrap();
        let img = image::open(&p).unwrap();
        assert_eq!((img.width(), img.height()), (20, 30));
    }
}
