//! Calibration recovers the scale and radial distortion of a synthetic chessboard image.

use sandswim_ingest::calibration::CalibrationSpec;
use sandswim_ingest::{Calibration, GridPattern, RunFolder};

const W: u32 = 640;
const H: u32 = 480;
const SQUARE_PX: f64 = 40.0;

/// A chessboard (10 x 7 squares, so 9 x 6 inner corners) seen through radial distortion k1 about
/// the centre, with focal length max(W, H): each output pixel is mapped back to the board by
/// inverting the distortion, 4 x 4 supersampled.
fn distorted_chessboard(k1: f64) -> image::GrayImage {
    let f = W.max(H) as f64;
    let (cx, cy) = ((W as f64 - 1.0) / 2.0, (H as f64 - 1.0) / 2.0);
    let (x0, y0) = (cx - 5.0 * SQUARE_PX, cy - 3.5 * SQUARE_PX);
    image::GrayImage::from_fn(W, H, |u, v| {
        let mut acc = 0.0f64;
        for sy in 0..4 {
            for sx in 0..4 {
                let xd = (u as f64 + (sx as f64 + 0.5) / 4.0 - 0.5 - cx) / f;
                let yd = (v as f64 + (sy as f64 + 0.5) / 4.0 - 0.5 - cy) / f;
                let (mut xu, mut yu) = (xd, yd);
                for _ in 0..20 {
                    let r2 = xu * xu + yu * yu;
                    xu = xd / (1.0 + k1 * r2);
                    yu = yd / (1.0 + k1 * r2);
                }
                let (bx, by) = ((xu * f + cx - x0) / SQUARE_PX, (yu * f + cy - y0) / SQUARE_PX);
                let inside = (0.0..10.0).contains(&bx) && (0.0..7.0).contains(&by);
                let dark = inside && (bx.floor() as i64 + by.floor() as i64) % 2 == 0;
                acc += if dark { 20.0 } else { 230.0 };
            }
        }
        image::Luma([(acc / 16.0).round() as u8])
    })
}

fn spec(image: std::path::PathBuf) -> CalibrationSpec {
    CalibrationSpec { image, pattern: GridPattern::Chessboard, columns: 9, rows: 6, pitch_mm: 5.0, undistort: true }
}

#[test]
fn recovers_scale_and_pincushion() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("grid.png");
    distorted_chessboard(0.15).save(&path).unwrap();
    let c = Calibration::compute(&spec(path)).unwrap();
    let expect = 5.0 / SQUARE_PX;
    assert!((c.mm_per_px / expect - 1.0).abs() < 0.005, "mm_per_px {} vs {expect}", c.mm_per_px);
    // k1 and k2 trade off over the board's radius: compare the distortion they model at its edge.
    let r = (5.0f64.powi(2) + 3.5f64.powi(2)).sqrt() * SQUARE_PX * 0.9;
    let truth = 0.15 * (r / W as f64).powi(2);
    assert!(
        (c.radial_distortion_at(r) / truth - 1.0).abs() < 0.1,
        "distortion {} vs {truth} (k1 {}, k2 {})",
        c.radial_distortion_at(r),
        c.k1,
        c.k2
    );
    assert!(c.reprojection_rms_px < 0.3, "rms {}", c.reprojection_rms_px);
}

#[test]
fn undistorting_the_grid_image_straightens_it() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("grid.png");
    distorted_chessboard(0.6).save(&path).unwrap();
    let c = Calibration::compute(&spec(path.clone())).unwrap();
    // The undistorted image, calibrated again, shows (almost) no distortion.
    let (w, h, pixels) = sandswim_ingest::image_sequence::decode_image_file(&path).unwrap();
    let mut frame = sandswim_ingest::Frame { index: 0, t_s: 0.0, width: w, height: h, pixels };
    c.undistort(&mut frame).unwrap();
    let sandswim_ingest::Pixels::Gray8(p) = frame.pixels else { panic!() };
    let straight = tmp.path().join("straight.png");
    image::GrayImage::from_raw(w, h, p).unwrap().save(&straight).unwrap();
    let again = Calibration::compute(&spec(straight)).unwrap();
    let before = crookedness(&c.corners);
    let after = crookedness(&again.corners);
    eprintln!("crookedness before {before} after {after}");
    assert!(before > 0.8, "the distorted grid's rows bow by {before} px");
    assert!(after < before / 8.0, "undistorted rows still bow by {after} px (from {before})");
}

/// RMS distance of each grid row's points from their least-squares line.
fn crookedness(corners: &[[f32; 2]]) -> f64 {
    let (mut sum, mut n) = (0.0, 0);
    for row in corners.chunks(9) {
        let m = row.len() as f64;
        let (mx, my) = (row.iter().map(|p| p[0] as f64).sum::<f64>() / m, row.iter().map(|p| p[1] as f64).sum::<f64>() / m);
        let sxy: f64 = row.iter().map(|p| (p[0] as f64 - mx) * (p[1] as f64 - my)).sum();
        let sxx: f64 = row.iter().map(|p| (p[0] as f64 - mx).powi(2)).sum();
        let slope = sxy / sxx;
        for p in row {
            let d = (p[1] as f64 - my - slope * (p[0] as f64 - mx)) / (1.0 + slope * slope).sqrt();
            sum += d * d;
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

#[test]
fn missing_grid_names_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("blank.png");
    image::GrayImage::from_pixel(200, 100, image::Luma([128])).save(&path).unwrap();
    let e = Calibration::compute(&spec(path)).unwrap_err().to_string();
    assert!(e.contains("blank.png") && e.contains("no Chessboard grid"), "{e}");
}

#[test]
fn run_toml_calibration_table() {
    let tmp = tempfile::tempdir().unwrap();
    distorted_chessboard(0.0).save(tmp.path().join("calibration.png")).unwrap();
    std::fs::write(
        tmp.path().join("run.toml"),
        "fps = 100\nview = \"xray-dorsal\"\n[calibration]\nimage = \"calibration.png\"\npattern = \"chessboard\"\ncolumns = 9\nrows = \
            6\npitch_mm = 5.0\n",
    )
    .unwrap();
    std::fs::create_dir(tmp.path().join("frames")).unwrap();
    let run = RunFolder::open(tmp.path()).unwrap();
    let c = run.calibrate().unwrap().unwrap();
    assert!((c.mm_per_px - 0.125).abs() < 0.001, "{}", c.mm_per_px);
    std::fs::write(
        tmp.path().join("run.toml"),
        "fps = 100\nview = \"xray-dorsal\"\n[calibration]\nimage = \"calibration.png\"\ncolumns = 9\nrows = 6\n",
    )
    .unwrap();
    let e = RunFolder::open(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("calibration.pitch_mm") && e.contains("missing"), "{e}");
}

#[test]
fn circle_grid_gives_the_scale() {
    // 7 x 5 dark dots, 30 px apart, radius 8 px, 4 x 4 supersampled.
    let pitch = 30.0;
    let (x0, y0) = (W as f64 / 2.0 - 3.0 * pitch, H as f64 / 2.0 - 2.0 * pitch);
    let img = image::GrayImage::from_fn(W, H, |u, v| {
        let mut acc = 0.0f64;
        for sy in 0..4 {
            for sx in 0..4 {
                let (x, y) = (u as f64 + (sx as f64 + 0.5) / 4.0 - 0.5, v as f64 + (sy as f64 + 0.5) / 4.0 - 0.5);
                let (i, j) = (((x - x0) / pitch).round(), ((y - y0) / pitch).round());
                let inside = (0.0..7.0).contains(&i)
                    && (0.0..5.0).contains(&j)
                    && ((x - x0 - i * pitch).powi(2) + (y - y0 - j * pitch).powi(2)).sqrt() < 8.0;
                acc += if inside { 15.0 } else { 235.0 };
            }
        }
        image::Luma([(acc / 16.0).round() as u8])
    });
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("dots.png");
    img.save(&path).unwrap();
    let spec = CalibrationSpec { image: path, pattern: GridPattern::Circles, columns: 7, rows: 5, pitch_mm: 3.0, undistort: true };
    let c = Calibration::compute(&spec).unwrap();
    assert!((c.mm_per_px / 0.1 - 1.0).abs() < 0.005, "{}", c.mm_per_px);
    assert!(c.reprojection_rms_px < 0.2, "{}", c.reprojection_rms_px);
}
