//! Protects `--video`: a short episode's MP4 is read back with the `mp4` crate — one H.264
//! track of the mosaic's size with one sample per perception frame — and its first frame decodes
//! with OpenH264 to that size.

#![cfg(feature = "video")]

mod support;

use rco::closed_loop::{RunConfig, run};
use support::episodes::doc_short_with_rco;

#[test]
fn an_episode_video_has_one_frame_per_perception_frame() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("episode.mp4");
    let config = RunConfig {
        video: Some(path.clone()),
        ..doc_short_with_rco(Some(3.0))
    };
    let r = run(&config, |_, _, _| {}).expect("episode runs");
    let report = r.video.expect("a video report");
    assert_eq!(report.frames, r.perception_frames);
    assert!(report.frames >= 29, "{} frames", report.frames);

    let file = std::fs::File::open(&path).expect("mp4 exists");
    let size = file.metadata().expect("metadata").len();
    let mut reader =
        mp4::Mp4Reader::read_header(std::io::BufReader::new(file), size).expect("an MP4");
    assert_eq!(reader.tracks().len(), 1);
    let (&id, track) = reader.tracks().iter().next().expect("a track");
    assert_eq!(track.media_type().expect("media"), mp4::MediaType::H264);
    assert_eq!(
        (track.width(), track.height()),
        (960, 272),
        "three 320×240 views and the strip"
    );
    assert_eq!(u64::from(track.sample_count()), report.frames);
    let sps = track.sequence_parameter_set().expect("sps").to_vec();
    let pps = track.picture_parameter_set().expect("pps").to_vec();
    let sample = reader
        .read_sample(id, 1)
        .expect("read")
        .expect("the first sample");
    assert!(sample.is_sync, "the first frame is a key frame");
    // Back to Annex B for the decoder.
    let mut annex_b = Vec::new();
    for nal in [&sps[..], &pps[..]] {
        annex_b.extend_from_slice(&[0, 0, 0, 1]);
        annex_b.extend_from_slice(nal);
    }
    let mut rest = &sample.bytes[..];
    while rest.len() >= 4 {
        let n = u32::from_be_bytes([rest[0], rest[1], rest[2], rest[3]]) as usize;
        annex_b.extend_from_slice(&[0, 0, 0, 1]);
        annex_b.extend_from_slice(&rest[4..4 + n]);
        rest = &rest[4 + n..];
    }
    let mut decoder = openh264::decoder::Decoder::new().expect("decoder");
    let yuv = decoder
        .decode(&annex_b)
        .expect("decodes")
        .expect("a picture");
    use openh264::formats::YUVSource;
    assert_eq!(yuv.dimensions(), (960, 272));
}
