//! Grid calibration: scale (mm per pixel) and radial lens / image-intensifier distortion from
//! one image of a chessboard or circle grid, and undistortion of frames.
//!
//! The camera model is OpenCV's pinhole with radial distortion k1, k2 about a principal point
//! fixed at the image centre; the focal length is fixed too (one planar view cannot separate it
//! from the board's distance), so k1, k2 are in units of that nominal focal length.

use crate::error::IngestError;
use crate::frame::{Frame, Pixels};
use crate::image_sequence::decode_image_file;
use crate::table_keys::TableKeys;
use opencv::core::{Mat, Point2f, Point3f, Scalar, Size, TermCriteria, TermCriteria_Type, Vector, BORDER_CONSTANT, CV_16SC2, CV_64F};
use opencv::prelude::*;
use opencv::{calib3d, imgproc};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GridPattern {
    /// Inner corners of a chessboard.
    Chessboard,
    /// A symmetric grid of dots.
    Circles,
    /// An asymmetric grid of dots (OpenCV's convention: pitch is the distance between
    /// neighbouring dots in a row divided by two).
    AsymmetricCircles,
}

/// The `[calibration]` table of `run.toml`.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSpec {
    pub image: PathBuf,
    pub pattern: GridPattern,
    /// Inner corners (chessboard) or dots (circle grids) per row.
    pub columns: u32,
    pub rows: u32,
    /// Distance between neighbouring grid points in mm.
    pub pitch_mm: f64,
    /// Undistort frames before tracking (default true); false keeps only the scale.
    pub undistort: bool,
}

impl CalibrationSpec {
    pub(crate) fn from_table(table: &toml::Table, run_toml: &Path) -> Result<CalibrationSpec, IngestError> {
        let keys = TableKeys { path: run_toml, table, prefix: "calibration." };
        let req = |k: &str| keys.err(k, "missing");
        let undistort = keys.boolean("undistort")?.unwrap_or(true);
        let spec = CalibrationSpec {
            image: keys.path("image")?.ok_or_else(|| req("image"))?,
            pattern: GridPattern::from_key(&keys, "pattern")?,
            columns: keys.count("columns")?.ok_or_else(|| req("columns"))?,
            rows: keys.count("rows")?.ok_or_else(|| req("rows"))?,
            pitch_mm: keys.positive("pitch_mm")?.ok_or_else(|| req("pitch_mm"))?,
            undistort,
        };
        if spec.columns < 3 || spec.rows < 3 {
            return Err(keys.err("columns", "a grid needs at least 3 x 3 points"));
        }
        Ok(spec)
    }
}

/// A computed calibration, ready to undistort frames of the calibrated size.
pub struct Calibration {
    pub spec: CalibrationSpec,
    /// Scale in the undistorted image, from the mean spacing of neighbouring grid points.
    pub mm_per_px: f64,
    /// RMS distance between detected grid points and the fitted model's projections.
    pub reprojection_rms_px: f64,
    /// Radial distortion coefficients (k1, k2) about the image centre.
    pub k1: f64,
    pub k2: f64,
    pub width: u32,
    pub height: u32,
    /// Detected grid points (pixels, before undistortion), row by row.
    pub corners: Vec<[f32; 2]>,
    map1: Mat,
    map2: Mat,
}

impl std::fmt::Debug for Calibration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Calibration")
            .field("mm_per_px", &self.mm_per_px)
            .field("reprojection_rms_px", &self.reprojection_rms_px)
            .field("k1", &self.k1)
            .field("k2", &self.k2)
            .finish()
    }
}

fn cv_err(path: &Path) -> impl Fn(opencv::Error) -> IngestError + '_ {
    move |e| IngestError::Calibration { path: path.to_owned(), message: format!("OpenCV: {}", e.message) }
}

/// An 8-bit Mat copy of grayscale pixels (16-bit scaled down by 256).
fn gray8_mat(width: u32, height: u32, pixels: &Pixels) -> opencv::Result<Mat> {
    let bytes: Vec<u8> = match pixels {
        Pixels::Gray8(p) => p.clone(),
        Pixels::Gray16(p) => p.iter().map(|v| (v >> 8) as u8).collect(),
    };
    Mat::new_rows_cols_with_data(height as i32, width as i32, &bytes)?.try_clone()
}

impl Calibration {
    /// Relative radial displacement k1 r² + k2 r⁴ at `radius_px` from the centre.
    pub fn radial_distortion_at(&self, radius_px: f64) -> f64 {
        let r2 = (radius_px / self.width.max(self.height) as f64).powi(2);
        self.k1 * r2 + self.k2 * r2 * r2
    }

    /// Finds the grid in `spec.image` and fits scale and distortion.
    pub fn compute(spec: &CalibrationSpec) -> Result<Calibration, IngestError> {
        let path = spec.image.as_path();
        let err = cv_err(path);
        let (width, height, pixels) =
            decode_image_file(path).map_err(|m| IngestError::Calibration { path: path.to_owned(), message: m.to_string() })?;
        let img = gray8_mat(width, height, &pixels).map_err(&err)?;
        let pattern_size = Size::new(spec.columns as i32, spec.rows as i32);
        let mut corners = Vector::<Point2f>::new();
        let found = match spec.pattern {
            GridPattern::Chessboard => {
                let flags = calib3d::CALIB_CB_ADAPTIVE_THRESH | calib3d::CALIB_CB_NORMALIZE_IMAGE;
                let ok = calib3d::find_chessboard_corners(&img, pattern_size, &mut corners, flags).map_err(&err)?;
                if ok {
                    let criteria =
                        TermCriteria::new(TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32, 50, 1e-3).map_err(&err)?;
                    imgproc::corner_sub_pix(&img, &mut corners, Size::new(5, 5), Size::new(-1, -1), criteria).map_err(&err)?;
                }
                ok
            }
            GridPattern::Circles | GridPattern::AsymmetricCircles => {
                let flags =
                    if spec.pattern == GridPattern::Circles { calib3d::CALIB_CB_SYMMETRIC_GRID } else { calib3d::CALIB_CB_ASYMMETRIC_GRID };
                // Dark dots on a light ground, found by OpenCV's default blob detector.
                let detector = opencv::core::Ptr::<opencv::features2d::Feature2D>::from(
                    opencv::features2d::SimpleBlobDetector::create_def().map_err(&err)?,
                );
                calib3d::find_circles_grid(&img, pattern_size, &mut corners, flags, Some(&detector)).map_err(&err)?
            }
        };
        if !found || corners.len() != (spec.columns * spec.rows) as usize {
            return Err(IngestError::Calibration {
                path: path.to_owned(),
                message: format!(
                    "no {:?} grid of {}x{} points found (check columns, rows and pattern)",
                    spec.pattern, spec.columns, spec.rows
                ),
            });
        }
        let object = grid_points(spec);
        let f = width.max(height) as f64;
        let mut k = Mat::from_slice_2d(&[[f, 0.0, (width as f64 - 1.0) / 2.0], [0.0, f, (height as f64 - 1.0) / 2.0], [0.0, 0.0, 1.0]])
            .map_err(&err)?;
        let mut dist = Mat::zeros(1, 5, CV_64F).map_err(&err)?.to_mat().map_err(&err)?;
        let (mut rvecs, mut tvecs) = (Vector::<Mat>::new(), Vector::<Mat>::new());
        let flags = calib3d::CALIB_USE_INTRINSIC_GUESS
            | calib3d::CALIB_FIX_FOCAL_LENGTH
            | calib3d::CALIB_FIX_PRINCIPAL_POINT
            | calib3d::CALIB_FIX_ASPECT_RATIO
            | calib3d::CALIB_ZERO_TANGENT_DIST
            | calib3d::CALIB_FIX_K3;
        let criteria = TermCriteria::new(TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32, 100, 1e-10).map_err(&err)?;
        let mut objects = Vector::<Vector<Point3f>>::new();
        objects.push(object);
        let mut images = Vector::<Vector<Point2f>>::new();
        images.push(corners.clone());
        let rms = calib3d::calibrate_camera(
            &objects,
            &images,
            Size::new(width as i32, height as i32),
            &mut k,
            &mut dist,
            &mut rvecs,
            &mut tvecs,
            flags,
            criteria,
        )
        .map_err(&err)?;
        let d: Vec<f64> = dist.data_typed::<f64>().map_err(&err)?.to_vec();

        // Scale: spacing of neighbouring grid points once undistorted, in pixels of the output.
        let mut undistorted = Vector::<Point2f>::new();
        calib3d::undistort_points(&corners, &mut undistorted, &k, &dist, &opencv::core::no_array(), &k).map_err(&err)?;
        let points: Vec<Point2f> = if spec.undistort { undistorted.to_vec() } else { corners.to_vec() };
        let spacing_px = mean_neighbour_spacing(&points, spec);
        let mm_per_px = spec.pitch_mm / spacing_px;

        let (mut map1, mut map2) = (Mat::default(), Mat::default());
        calib3d::init_undistort_rectify_map(
            &k,
            &dist,
            &opencv::core::no_array(),
            &k,
            Size::new(width as i32, height as i32),
            CV_16SC2,
            &mut map1,
            &mut map2,
        )
        .map_err(&err)?;
        let corners = corners.iter().map(|p| [p.x, p.y]).collect();
        Ok(Calibration { spec: spec.clone(), mm_per_px, reprojection_rms_px: rms, k1: d[0], k2: d[1], width, height, corners, map1, map2 })
    }

    /// Undistorts a frame in place (bilinear); a no-op when `undistort = false`.
    pub fn undistort(&self, frame: &mut Frame) -> Result<(), crate::FrameError> {
        if !self.spec.undistort {
            return Ok(());
        }
        if (frame.width, frame.height) != (self.width, self.height) {
            return Err(
                format!("frame is {}x{} but the calibration image is {}x{}", frame.width, frame.height, self.width, self.height).into()
            );
        }
        let (h, w) = (frame.height as i32, frame.width as i32);
        let cv = |e: opencv::Error| e.message;
        let mut dst = Mat::default();
        match &mut frame.pixels {
            Pixels::Gray8(p) => {
                let src = Mat::new_rows_cols_with_data(h, w, p.as_slice()).map_err(cv)?;
                imgproc::remap(&src, &mut dst, &self.map1, &self.map2, imgproc::INTER_LINEAR, BORDER_CONSTANT, Scalar::default())
                    .map_err(cv)?;
                p.copy_from_slice(dst.data_typed::<u8>().map_err(cv)?);
            }
            Pixels::Gray16(p) => {
                let src = Mat::new_rows_cols_with_data(h, w, p.as_slice()).map_err(cv)?;
                imgproc::remap(&src, &mut dst, &self.map1, &self.map2, imgproc::INTER_LINEAR, BORDER_CONSTANT, Scalar::default())
                    .map_err(cv)?;
                p.copy_from_slice(dst.data_typed::<u16>().map_err(cv)?);
            }
        }
        Ok(())
    }
}

/// Board coordinates (mm) of the grid points, in OpenCV's detection order.
fn grid_points(spec: &CalibrationSpec) -> Vector<Point3f> {
    let p = spec.pitch_mm as f32;
    let mut v = Vector::new();
    for r in 0..spec.rows {
        for c in 0..spec.columns {
            let x = match spec.pattern {
                GridPattern::AsymmetricCircles => (2 * c + r % 2) as f32 * p,
                _ => c as f32 * p,
            };
            v.push(Point3f::new(x, r as f32 * p, 0.0));
        }
    }
    v
}

/// Mean distance in pixels between grid neighbours that are one pitch apart on the board.
fn mean_neighbour_spacing(points: &[Point2f], spec: &CalibrationSpec) -> f64 {
    let (cols, rows) = (spec.columns as usize, spec.rows as usize);
    let at = |r: usize, c: usize| points[r * cols + c];
    let dist = |a: Point2f, b: Point2f| (((a.x - b.x) as f64).powi(2) + ((a.y - b.y) as f64).powi(2)).sqrt();
    let (mut sum, mut n) = (0.0, 0usize);
    for r in 0..rows {
        for c in 0..cols {
            match spec.pattern {
                GridPattern::AsymmetricCircles => {
                    // Neighbours one pitch apart are on the next row, half a column step over.
                    if r + 1 < rows {
                        for c2 in [c.wrapping_sub(1), c, c + 1] {
                            if c2 < cols {
                                let (xa, xb) = ((2 * c + r % 2) as i64, (2 * c2 + (r + 1) % 2) as i64);
                                if (xa - xb).abs() == 1 {
                                    sum += dist(at(r, c), at(r + 1, c2)) / 2f64.sqrt();
                                    n += 1;
                                }
                            }
                        }
                    }
                }
                _ => {
                    if c + 1 < cols {
                        sum += dist(at(r, c), at(r, c + 1));
                        n += 1;
                    }
                    if r + 1 < rows {
                        sum += dist(at(r, c), at(r + 1, c));
                        n += 1;
                    }
                }
            }
        }
    }
    sum / n as f64
}

impl GridPattern {
    /// The pattern named by `key` (`chessboard` when the key is absent).
    fn from_key(keys: &TableKeys, key: &str) -> Result<GridPattern, IngestError> {
        match keys.string(key)?.as_deref() {
            None | Some("chessboard") => Ok(GridPattern::Chessboard),
            Some("circles") => Ok(GridPattern::Circles),
            Some("asymmetric-circles") => Ok(GridPattern::AsymmetricCircles),
            Some(s) => Err(keys.err(key, &format!("`{s}` is not one of chessboard, circles, asymmetric-circles"))),
        }
    }
}
