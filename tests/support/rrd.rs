//! Reading `.rrd` recordings back in tests, with the Rerun SDK's own decoder.

#![allow(dead_code)]

use std::collections::BTreeMap;

/// What a recording file holds: rows per entity path of the recording and of the blueprint,
/// and how many blueprint activations.
#[derive(Debug, Default)]
pub struct Stores {
    /// Rows per entity path of the recording store.
    pub recording: BTreeMap<String, usize>,
    /// Rows per entity path of the blueprint store.
    pub blueprint: BTreeMap<String, usize>,
    /// Blueprint activation commands.
    pub activations: usize,
}

/// Reads a `.rrd` file with the SDK's decoder.
pub fn stores(path: &std::path::Path) -> Stores {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("recording exists"));
    let mut out = Stores::default();
    let decoder =
        re_log_encoding::Decoder::<rerun::log::LogMsg>::decode_eager(file).expect("an rrd file");
    for msg in decoder {
        match msg.expect("a message") {
            rerun::log::LogMsg::ArrowMsg(store, arrow) => {
                let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk");
                let counts = if store.is_blueprint() {
                    &mut out.blueprint
                } else {
                    &mut out.recording
                };
                *counts.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
            }
            rerun::log::LogMsg::BlueprintActivationCommand(_) => out.activations += 1,
            rerun::log::LogMsg::SetStoreInfo(_) => {}
        }
    }
    out
}
