//! The video writer of a build without the `video` feature: it cannot be made, and says why.

use std::path::Path;

use super::VideoError;
use super::mosaic::Canvas;

/// A writer that never exists (the `video` feature is off).
#[derive(Debug)]
pub struct VideoWriter {
    _never: std::convert::Infallible,
}

#[allow(missing_docs, clippy::unused_self)]
impl VideoWriter {
    pub fn new(_path: &Path, _fps: f64) -> Result<Self, VideoError> {
        Err(VideoError::NotBuilt)
    }
    pub fn frames(&self) -> u64 {
        0
    }
    pub fn push(&mut self, _frame: &Canvas) -> Result<(), VideoError> {
        Ok(())
    }
    pub fn finish(self) -> Result<u64, VideoError> {
        Ok(0)
    }
}
