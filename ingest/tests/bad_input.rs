//! Bad input gives an error naming the file and what was expected; damaged frames are skipped
//! and listed.

use sandswim_ingest::mcap_writer::{ImageEncoding, McapWriter};
use sandswim_ingest::sample_runs::{sample_frame, write_sample_run};
use sandswim_ingest::{FrameFormat, RunFolder};
use std::path::Path;

const TOML: &str = "fps = 100\nmm_per_px = 0.1\nview = \"xray-dorsal\"\n";

fn open_err(dir: &Path) -> String {
    RunFolder::open(dir).and_then(|r| r.open_source().map(|_| ())).unwrap_err().to_string()
}

#[test]
fn missing_or_impossible_metadata() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = write_sample_run(
        &tmp.path().join("r"),
        FrameFormat::Png,
        3,
        16,
        false,
        "fps = 0\nmm_per_px = 0.1\nview = \"xray-dorsal\"\n",
        100.0,
    )
    .unwrap();
    let e = open_err(&dir);
    assert!(e.contains("r/run.toml") && e.contains("`fps`") && e.contains("> 0"), "{e}");
    std::fs::write(dir.join("run.toml"), "fps = 100\nmm_per_px = 0.1\nview = \"xray-dorsal\"\nstart_s = -1\n").unwrap();
    let e = open_err(&dir);
    assert!(e.contains("`start_s`"), "{e}");
    std::fs::write(dir.join("run.toml"), [0xff, 0xfe, 0x00]).unwrap();
    let e = open_err(&dir);
    assert!(e.contains("run.toml") && e.contains("UTF-8"), "{e}");
}

#[test]
fn no_frames_or_several_sources() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("run.toml"), TOML).unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("no frames") && e.contains("frames/") && e.contains("mcap"), "{e}");
    std::fs::create_dir(tmp.path().join("frames")).unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("frames") && e.contains("no frames"), "{e}");
    std::fs::write(tmp.path().join("a.avi"), b"x").unwrap();
    std::fs::write(tmp.path().join("b.mcap"), b"x").unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("several frame sources") && e.contains("a.avi") && e.contains("b.mcap"), "{e}");
}

#[test]
fn corrupt_frame_is_skipped_and_listed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = write_sample_run(&tmp.path().join("r"), FrameFormat::Png, 6, 16, false, TOML, 100.0).unwrap();
    std::fs::write(dir.join("frames/frame_000003.png"), b"\x89PNG garbage").unwrap();
    let other = sample_frame(0, 0.0, 20, 20, false, 1);
    sandswim_core::atomic_file::write_bytes_atomic(
        &dir.join("frames/frame_000004.png"),
        &sandswim_ingest::mcap_writer::encode_png(&other).unwrap(),
    )
    .unwrap();
    let run = RunFolder::open(&dir).unwrap();
    let mut it = run.frames(None).unwrap();
    let got: Vec<usize> = it.by_ref().map(|f| f.index).collect();
    assert_eq!(got, [0, 1, 2, 5]);
    assert_eq!(it.faults.len(), 2);
    assert_eq!(it.faults[0].index, 3);
    assert!(it.faults[0].file.ends_with("frame_000003.png"));
    assert!(it.faults[1].message.contains("differs from the first frame"), "{}", it.faults[1]);
    assert!(it.verdict().is_ok());
}

#[test]
fn mostly_broken_run_fails_verdict() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = write_sample_run(&tmp.path().join("r"), FrameFormat::Png, 4, 16, false, TOML, 100.0).unwrap();
    for i in 0..3 {
        std::fs::write(dir.join(format!("frames/frame_{i:06}.png")), b"nope").unwrap();
    }
    let run = RunFolder::open(&dir).unwrap();
    let mut it = run.frames(None).unwrap();
    assert_eq!(it.by_ref().count(), 1);
    let why = it.verdict().unwrap_err().to_string();
    assert!(why.contains("frame_000000.png"), "{why}");
}

#[test]
fn truncated_mcap_reads_up_to_the_cut() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = write_sample_run(&tmp.path().join("r"), FrameFormat::McapRaw, 30, 128, false, TOML, 100.0).unwrap();
    let path = dir.join("frames.mcap");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let run = RunFolder::open(&dir).unwrap();
    let mut it = run.frames(None).unwrap();
    let n = it.by_ref().count();
    assert!((5..30).contains(&n), "{n} frames before the cut");
    assert_eq!(it.faults.len(), 1);
    assert!(it.faults[0].fatal && it.faults[0].file.ends_with("frames.mcap"), "{}", it.faults[0]);
    assert!(it.notes().iter().any(|n| n.contains("truncated")), "{:?}", it.notes());
}

#[test]
fn garbage_mcap_and_video() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("run.toml"), TOML).unwrap();
    std::fs::write(tmp.path().join("x.mcap"), b"definitely not mcap").unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("x.mcap") && e.contains("not an MCAP file"), "{e}");
    std::fs::remove_file(tmp.path().join("x.mcap")).unwrap();
    std::fs::write(tmp.path().join("x.mp4"), vec![0u8; 4096]).unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("x.mp4") && e.contains("cannot open"), "{e}");
}

#[test]
fn truncated_video_is_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = write_sample_run(&tmp.path().join("r"), FrameFormat::AviMjpg, 20, 64, false, TOML, 100.0).unwrap();
    let path = dir.join("video.avi");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    match RunFolder::open(&dir).and_then(|r| {
        let mut it = r.frames(None)?;
        let n = it.by_ref().count();
        Ok((n, it.faults.clone()))
    }) {
        // Without its index the AVI may not open at all: then the error names the file.
        Err(e) => assert!(e.to_string().contains("video.avi"), "{e}"),
        Ok((n, faults)) => {
            assert!(n < 20, "read {n} frames of a cut file");
            assert!(faults.iter().any(|f| f.file.ends_with("video.avi")), "{faults:?}");
        }
    }
}

#[test]
fn mcap_channel_choice_by_schema_and_topic() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("two.mcap");
    let mut w = McapWriter::create(&path).unwrap();
    let a = w.add_image_channel("/xray/a", ImageEncoding::Raw).unwrap();
    let b = w.add_image_channel("/xray/b", ImageEncoding::Png).unwrap();
    let log = w.add_json_channel("/log", "Log", "{}").unwrap();
    for i in 0..3 {
        w.write_frame(a, &sample_frame(i, i as f64 * 0.01, 16, 16, false, 1)).unwrap();
        w.write_frame(b, &sample_frame(i, i as f64 * 0.01, 24, 24, false, 2)).unwrap();
        w.write_json(log, i as f64 * 0.01, b"{\"msg\":\"hi\"}").unwrap();
    }
    w.finish().unwrap();
    std::fs::write(tmp.path().join("run.toml"), TOML).unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("several image channels") && e.contains("/xray/a") && e.contains("topic"), "{e}");
    std::fs::write(tmp.path().join("run.toml"), format!("{TOML}topic = \"/xray/b\"\n")).unwrap();
    let run = RunFolder::open(tmp.path()).unwrap();
    let frames: Vec<_> = run.frames(None).unwrap().collect();
    assert_eq!(frames.len(), 3);
    assert_eq!(frames[0].width, 24);
    std::fs::write(tmp.path().join("run.toml"), format!("{TOML}topic = \"/log\"\n")).unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("/log") && e.contains("not a foxglove.RawImage"), "{e}");
}

#[test]
fn truncated_frames_of_every_image_format_are_skipped() {
    let tmp = tempfile::tempdir().unwrap();
    for format in [FrameFormat::Png, FrameFormat::Tiff, FrameFormat::Bmp, FrameFormat::Jpeg] {
        let dir = write_sample_run(&tmp.path().join(format.name()), format, 4, 32, false, TOML, 100.0).unwrap();
        let mut files = sandswim_ingest::image_sequence::list_images(&dir.join("frames")).unwrap();
        let victim = files.remove(1);
        let bytes = std::fs::read(&victim).unwrap();
        std::fs::write(&victim, &bytes[..bytes.len() / 2]).unwrap();
        let run = RunFolder::open(&dir).unwrap();
        let mut it = run.frames(None).unwrap();
        let got: Vec<usize> = it.by_ref().map(|f| f.index).collect();
        assert_eq!(got, [0, 2, 3], "{}", format.name());
        assert_eq!(it.faults.len(), 1, "{}", format.name());
        assert_eq!(it.faults[0].file, victim);
    }
}
