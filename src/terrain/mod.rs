//! Terrain: the height field, its bilinear heights and normals, swept
//! collision against its triangulation, elevation files (SRTM `.hgt`, ESRI
//! ASCII grids) and the geodetic helpers that place them in the local frame.
//! The raw array of the C API is [`HeightField::new`].

mod collide;
pub mod dem;
mod envelope;
mod fft;
pub mod geo;
mod heightfield;
mod top;

pub use collide::Hit;
pub use dem::{Dem, Placement};
pub use envelope::{KINK_SLOPE_TURN, MAX_FLUID_SLOPE, ROUNDING_SPACINGS};
pub use geo::GeoOrigin;
pub use heightfield::{HeightField, MAX_ABS_HEIGHT_M, MAX_GRID_POINTS};
pub use top::ColumnTop;
