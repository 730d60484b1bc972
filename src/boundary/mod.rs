//! Boundaries of the fluid: fixed ghost particles under the terrain, and the
//! open boundary (inflow ring around the region, lid over the column, whose
//! top is the terrain continued upward).

pub mod column;
pub mod ghost;
pub mod inflow;

pub use column::{Column, Place, PlaceTable};
pub use ghost::{Ghosts, LayoutSpec};
pub use inflow::{characteristic_pressure, Region};
