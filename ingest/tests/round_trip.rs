//! Every source gives back exactly the pixels and times that were written.

use sandswim_ingest::sample_runs::sample_frame;
use sandswim_ingest::{Frame, FrameFormat, Pixels, RunFolder, RunWriter};
use std::path::Path;

const FPS: f64 = 500.0;

fn toml() -> String {
    format!("fps = {FPS}\nmm_per_px = 0.1\nview = \"xray-dorsal\"\n")
}

fn frames(n: usize, size: u32, sixteen: bool) -> Vec<Frame> {
    (0..n).map(|i| sample_frame(i, i as f64 / FPS, size, size + 8, sixteen, 3)).collect()
}

fn write(dir: &Path, format: FrameFormat, frames: &[Frame]) {
    let mut w = RunWriter::create(dir, format, FPS, &toml()).unwrap().with_video(Some(&sandswim_ingest::OpenCvVideo));
    for f in frames {
        w.write(f).unwrap();
    }
    w.finish().unwrap();
}

fn read(dir: &Path) -> Vec<Frame> {
    let run = RunFolder::open(dir).unwrap();
    let mut it = run.frames(None).unwrap();
    let out: Vec<Frame> = it.by_ref().collect();
    assert!(it.faults.is_empty(), "{:?}", it.faults);
    out
}

fn assert_identical(written: &[Frame], read: &[Frame], what: &str) {
    assert_eq!(written.len(), read.len(), "{what}: frame count");
    for (a, b) in written.iter().zip(read) {
        assert_eq!((a.index, a.width, a.height), (b.index, b.width, b.height), "{what}: frame {}", a.index);
        assert!((a.t_s - b.t_s).abs() < 1e-9, "{what}: frame {} time {} vs {}", a.index, a.t_s, b.t_s);
        assert!(a.pixels == b.pixels, "{what}: frame {} pixels differ", a.index);
    }
}

#[test]
fn lossless_formats_round_trip_8_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let written = frames(6, 40, false);
    for format in FrameFormat::ALL.into_iter().filter(|f| f.lossless()) {
        let dir = tmp.path().join(format.name());
        write(&dir, format, &written);
        assert_identical(&written, &read(&dir), format.name());
    }
}

#[test]
fn sixteen_bit_formats_round_trip() {
    let tmp = tempfile::tempdir().unwrap();
    let written = frames(4, 32, true);
    for format in [FrameFormat::Png, FrameFormat::Tiff, FrameFormat::McapRaw, FrameFormat::McapPng] {
        let dir = tmp.path().join(format.name());
        write(&dir, format, &written);
        let back = read(&dir);
        assert!(matches!(back[0].pixels, Pixels::Gray16(_)), "{}: not 16-bit", format.name());
        assert_identical(&written, &back, format.name());
    }
}

#[test]
fn lossy_formats_stay_close() {
    let tmp = tempfile::tempdir().unwrap();
    let written = frames(4, 48, false);
    for format in [FrameFormat::Jpeg, FrameFormat::AviMjpg] {
        let dir = tmp.path().join(format.name());
        write(&dir, format, &written);
        let back = read(&dir);
        assert_eq!(back.len(), written.len(), "{}", format.name());
        for (a, b) in written.iter().zip(&back) {
            let (Pixels::Gray8(p), Pixels::Gray8(q)) = (&a.pixels, &b.pixels) else { panic!("8-bit expected") };
            let mae = p.iter().zip(q).map(|(x, y)| (*x as f64 - *y as f64).abs()).sum::<f64>() / p.len() as f64;
            assert!(mae < 4.0, "{}: mean abs error {mae}", format.name());
        }
    }
}

#[test]
fn mcap_keeps_source_timestamps() {
    // Irregular capture times (dropped frames): the MCAP's own stamps win over fps.
    let tmp = tempfile::tempdir().unwrap();
    let times = [0.0, 0.002, 0.004, 0.010, 0.0125];
    let written: Vec<Frame> = times.iter().enumerate().map(|(i, &t)| sample_frame(i, t, 24, 24, false, 1)).collect();
    let dir = tmp.path().join("mcap");
    write(&dir, FrameFormat::McapRaw, &written);
    assert_identical(&written, &read(&dir), "mcap timestamps");
}

#[test]
fn rgb_images_are_converted_to_gray() {
    let tmp = tempfile::tempdir().unwrap();
    let frames_dir = tmp.path().join("frames");
    std::fs::create_dir_all(&frames_dir).unwrap();
    let img = image::RgbImage::from_fn(8, 4, |x, y| image::Rgb([(x * 30) as u8, (y * 60) as u8, 100]));
    img.save(frames_dir.join("a_1.png")).unwrap();
    img.save(frames_dir.join("a_2.bmp")).unwrap();
    std::fs::write(tmp.path().join("run.toml"), toml()).unwrap();
    let back = read(tmp.path());
    assert_eq!(back.len(), 2);
    let Pixels::Gray8(p) = &back[0].pixels else { panic!() };
    let expect = |x: u32, y: u32| (0.299 * (x * 30) as f64 + 0.587 * (y * 60) as f64 + 0.114 * 100.0).round();
    assert!((p[4 + 8 * 2] as f64 - expect(4, 2)).abs() <= 1.0);
    assert_eq!(back[0].pixels, back[1].pixels);
}

#[test]
fn window_selects_frames_by_time() {
    let tmp = tempfile::tempdir().unwrap();
    let written = frames(10, 16, false);
    let dir = tmp.path().join("w");
    let mut w = RunWriter::create(&dir, FrameFormat::Png, FPS, &format!("{}start_s = 0.004\nend_s = 0.010\n", toml())).unwrap();
    for f in &written {
        w.write(f).unwrap();
    }
    w.finish().unwrap();
    let back = read(&dir);
    let idx: Vec<usize> = back.iter().map(|f| f.index).collect();
    assert_eq!(idx, [2, 3, 4, 5]);
}

#[test]
fn video_containers_decode_through_opencv() {
    use opencv::prelude::*;
    let tmp = tempfile::tempdir().unwrap();
    let written = frames(8, 64, false);
    for (name, code) in [("clip.mp4", ['m', 'p', '4', 'v']), ("clip.mkv", ['F', 'F', 'V', '1']), ("clip.mov", ['M', 'J', 'P', 'G'])] {
        let dir = tmp.path().join(name.replace('.', "-"));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        let fourcc = opencv::videoio::VideoWriter::fourcc(code[0], code[1], code[2], code[3]).unwrap();
        let mut w = opencv::videoio::VideoWriter::new_with_backend(
            path.to_str().unwrap(),
            opencv::videoio::CAP_FFMPEG,
            fourcc,
            FPS,
            opencv::core::Size::new(64, 72),
            false,
        )
        .unwrap();
        assert!(w.is_opened().unwrap(), "{name}: no writer");
        for f in &written {
            let Pixels::Gray8(p) = &f.pixels else { panic!() };
            let m = opencv::core::Mat::new_rows_cols_with_data(72, 64, p.as_slice()).unwrap();
            w.write(&m).unwrap();
        }
        w.release().unwrap();
        std::fs::write(dir.join("run.toml"), toml()).unwrap();
        let back = read(&dir);
        assert_eq!(back.len(), written.len(), "{name}");
        for (a, b) in written.iter().zip(&back) {
            assert!((a.t_s - b.t_s).abs() < 1e-12, "{name}: times from fps");
            let (Pixels::Gray8(p), Pixels::Gray8(q)) = (&a.pixels, &b.pixels) else { panic!("{name}: 8-bit expected") };
            let mae = p.iter().zip(q).map(|(x, y)| (*x as f64 - *y as f64).abs()).sum::<f64>() / p.len() as f64;
            assert!(mae < 6.0, "{name}: mean abs error {mae}");
        }
    }
}
