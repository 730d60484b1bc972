//! Terrain: the height field, its bilinear heights and normals, and swept
//! collision against its triangulation. Loaders for real formats come with the
//! terrain issue; the raw array of the C API is [`HeightField::new`].

mod collide;
mod heightfield;

pub use collide::Hit;
pub use heightfield::{HeightField, MAX_ABS_HEIGHT_M, MAX_GRID_POINTS};
