//! The recorder of a build without the `record` feature: it cannot be made, and says why.

use super::{CameraLog, LabelledBox, RecordConfig, RecordError, TickSeries, WorldBox};

/// A recorder that never exists (the `record` feature is off).
#[derive(Debug)]
pub struct Recorder {
    _never: std::convert::Infallible,
}

#[allow(missing_docs, clippy::unused_self)]
impl Recorder {
    pub fn new(_config: &RecordConfig, _name: &str) -> Result<Self, RecordError> {
        Err(RecordError::NotBuilt)
    }
    pub fn set_time(&self, _t: f64, _tick: i64) {}
    pub fn map(&self, _lanes: &[Vec<[f64; 2]>], _buildings: &[WorldBox], _route: &[[f64; 2]]) {}
    pub fn cameras(
        &self,
        _cams: &[CameraLog<'_>],
        _detections: &[Vec<LabelledBox>],
        _deficits: &[Vec<LabelledBox>],
        _objects: &crate::render::ObjectTable,
    ) {
    }
    pub fn world(
        &self,
        _ego: &WorldBox,
        _trail: Option<&[[f64; 2]]>,
        _actors: &[WorldBox],
        _lights: &[([f64; 3], [u8; 3], String)],
    ) {
    }
    pub fn series(&self, _s: &TickSeries, _constraints: &[(&str, bool)]) {}
    pub fn series_constraints(&self, _constraints: &[(&str, bool)]) {}
    pub fn event(&self, _path: &str, _text: &str, _warn: bool) {}
    pub fn flush(&self) {}
}
