//! Worlds the ego car drives in, and the object classes of their bodies and geoms.

pub mod atmosphere;
pub mod classes;
pub mod mesh;
pub mod test_track;
pub mod town_world;

pub use classes::ObjectClass;
