//! Reading an `.rrd` back (feature `rerun`): the recording's entities, timelines and
//! blueprint, decoded with the rerun crate's own decoder.

use std::collections::BTreeMap;
use std::path::Path;

/// One entity of a decoded recording.
#[derive(Debug, Default, Clone)]
pub struct EntityRows {
    /// Rows on the timelines (temporal samples).
    pub temporal: usize,
    /// Static rows.
    pub statics: usize,
    /// The archetype components present (`Scalars:scalars`, `Transform3D:translation`, …).
    pub components: std::collections::BTreeSet<String>,
    /// Every scalar logged, in row order (all instances of each row).
    pub scalars: Vec<(Option<f64>, Vec<f64>)>,
    /// Every text logged.
    pub texts: Vec<String>,
}

/// A decoded `.rrd`: its recording's entities, and whether a blueprint store came with it.
#[derive(Debug, Default)]
pub struct Rrd {
    /// The recording's entities by path (without the leading '/').
    pub entities: BTreeMap<String, EntityRows>,
    /// Chunks of the blueprint store.
    pub blueprint_chunks: usize,
    /// The blueprint's entity paths.
    pub blueprint_entities: std::collections::BTreeSet<String>,
    /// The timelines of the recording.
    pub timelines: std::collections::BTreeSet<String>,
    /// The recording ids (one for one run).
    pub recordings: std::collections::BTreeSet<String>,
}

/// Decodes `path` with the rerun crate's own decoder (`re_log_encoding`).
pub fn read_rrd(path: &Path) -> Rrd {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let file = std::fs::File::open(path).expect("the .rrd exists");
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an .rrd");
    let scalars_id = rerun::Scalars::descriptor_scalars().component;
    let text_id = rerun::TextLog::descriptor_text().component;
    let mut out = Rrd::default();
    for msg in decoder {
        let msg = msg.expect("a message decodes");
        let LogMsg::ArrowMsg(store, arrow) = msg else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
        if store.kind() == rerun::StoreKind::Blueprint {
            out.blueprint_chunks += 1;
            out.blueprint_entities
                .insert(chunk.entity_path().to_string());
            continue;
        }
        out.recordings.insert(format!("{:?}", store.recording_id()));
        for name in chunk.timelines().keys() {
            out.timelines.insert(name.to_string());
        }
        // The entity path without its leading '/'.
        let path = chunk.entity_path().to_string();
        let e = out
            .entities
            .entry(path.trim_start_matches('/').to_string())
            .or_default();
        if chunk.is_static() {
            e.statics += chunk.num_rows();
        } else {
            e.temporal += chunk.num_rows();
        }
        for d in chunk.component_descriptors() {
            e.components.insert(d.component.to_string());
        }
        let times: Vec<Option<f64>> = match chunk.timelines().get(&"sim_time".into()) {
            Some(col) => col
                .times_raw()
                .iter()
                .map(|ns| Some(*ns as f64 * 1e-9))
                .collect(),
            None => vec![None; chunk.num_rows()],
        };
        for (k, values) in chunk.iter_slices::<f64>(scalars_id).enumerate() {
            e.scalars
                .push((times.get(k).copied().flatten(), values.to_vec()));
        }
        for texts in chunk.iter_slices::<String>(text_id) {
            e.texts.extend(texts.iter().map(|s| s.to_string()));
        }
    }
    out
}
