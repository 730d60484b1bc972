//! Geodetic helpers: WGS84 latitude/longitude onto the local ENU plane.
//!
//! Method: a point's geodetic latitude and longitude are placed on the WGS84
//! ellipsoid (height 0), converted to Earth-centred Cartesian coordinates, and
//! rotated into the east-north-up frame of the origin; x is east, y is north.
//! The up component (the curvature drop, about 196 m at 50 km) is not used:
//! z is the point's altitude, so that terrain heights and aircraft altitudes
//! compare directly, as a flight model expects. Horizontal distances on this
//! tangent plane differ from the geodesic by a factor close to cos(s/R) in the
//! radial direction, under 0.01% out to 50 km (tested against Vincenty's
//! formula in `tests/geo.rs`).

use crate::error::{finite, Error, Result};
use glam::DVec3;

/// WGS84 semi-major axis, m.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
const E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// Earth-centred, Earth-fixed coordinates of a point on the ellipsoid.
fn ecef(lat_rad: f64, lon_rad: f64) -> DVec3 {
    let (sp, cp) = lat_rad.sin_cos();
    let (sl, cl) = lon_rad.sin_cos();
    let n = WGS84_A / (1.0 - E2 * sp * sp).sqrt();
    DVec3::new(n * cp * cl, n * cp * sl, n * (1.0 - E2) * sp)
}

/// The geodetic origin of the local frame and the rotation into its ENU axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoOrigin {
    lat_deg: f64,
    lon_deg: f64,
    origin: DVec3,
    east: DVec3,
    north: DVec3,
    /// Metres per radian of latitude and of longitude at the origin (for the
    /// first guess of the inverse).
    m_per_rad: (f64, f64),
}

/// Checks a latitude and longitude in degrees, naming the arguments.
pub fn check_lat_lon(lat_deg: f64, lon_deg: f64) -> Result<()> {
    finite("lat_deg", lat_deg)?;
    finite("lon_deg", lon_deg)?;
    if lat_deg.abs() > 90.0 {
        return Err(Error::invalid(format!(
            "lat_deg is {lat_deg}; it must be within [-90, 90]"
        )));
    }
    if lon_deg.abs() > 180.0 {
        return Err(Error::invalid(format!(
            "lon_deg is {lon_deg}; it must be within [-180, 180]"
        )));
    }
    Ok(())
}

impl GeoOrigin {
    /// The origin at a latitude within ±89° (the east axis is undefined at
    /// the poles) and a longitude within ±180°.
    pub fn new(lat_deg: f64, lon_deg: f64) -> Result<GeoOrigin> {
        check_lat_lon(lat_deg, lon_deg)?;
        if lat_deg.abs() > 89.0 {
            return Err(Error::invalid(format!(
                "lat_deg is {lat_deg}; a geodetic origin must be within [-89, 89]"
            )));
        }
        let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
        let (sp, cp) = lat.sin_cos();
        let (sl, cl) = lon.sin_cos();
        let w = (1.0 - E2 * sp * sp).sqrt();
        let n = WGS84_A / w;
        let m = WGS84_A * (1.0 - E2) / (w * w * w);
        Ok(GeoOrigin {
            lat_deg,
            lon_deg,
            origin: ecef(lat, lon),
            east: DVec3::new(-sl, cl, 0.0),
            north: DVec3::new(-sp * cl, -sp * sl, cp),
            m_per_rad: (m, n * cp),
        })
    }

    pub fn lat_deg(&self) -> f64 {
        self.lat_deg
    }

    pub fn lon_deg(&self) -> f64 {
        self.lon_deg
    }

    /// Local (x east, y north) of a latitude/longitude, m.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let mut dlon = lon_deg - self.lon_deg;
        // Across the antimeridian, take the short way round.
        if dlon > 180.0 {
            dlon -= 360.0;
        } else if dlon < -180.0 {
            dlon += 360.0;
        }
        let d = ecef(lat_deg.to_radians(), (self.lon_deg + dlon).to_radians()) - self.origin;
        (d.dot(self.east), d.dot(self.north))
    }

    /// Latitude/longitude (degrees) of a local point: the inverse of
    /// [`GeoOrigin::to_local`], by Newton iteration (converges to well below a
    /// millimetre in three or four steps out to hundreds of kilometres).
    pub fn to_geo(&self, x: f64, y: f64) -> (f64, f64) {
        let (m, n) = self.m_per_rad;
        let mut lat = self.lat_deg + (y / m).to_degrees();
        let mut lon = self.lon_deg + (x / n).to_degrees();
        for _ in 0..6 {
            let (ex, ey) = self.to_local(lat, lon);
            let (rx, ry) = (x - ex, y - ey);
            if rx.abs() < 1e-6 && ry.abs() < 1e-6 {
                break;
            }
            let c = lat.to_radians().cos().max(1e-6);
            lat = (lat + (ry / m).to_degrees()).clamp(-90.0, 90.0);
            lon += (rx / (n / self.lat_deg.to_radians().cos() * c)).to_degrees();
        }
        (lat, lon)
    }
}
