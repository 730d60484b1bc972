//! Boundaries of the fluid: fixed ghost particles under the terrain, and the
//! open boundary (inflow ring around the region, lid above the column).

pub mod ghost;
pub mod inflow;

pub use ghost::{Ghosts, LayoutSpec};
pub use inflow::{characteristic_pressure, frozen_velocity, Region};
