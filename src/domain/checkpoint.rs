//! Saving the flow's state and taking it up again: a run longer than one
//! process (the 10⁵-substep long run, a simulator's saved flight) resumes
//! where it stopped, to the bit.
//!
//! The state is what the substeps change: the particles (position, velocity,
//! set, the pool's included, identity, stored height, density, frozen
//! pressure and, for DFSPH, the warm start of the pressure solve), the
//! region's place and the centre a short move asked for, the thresholds'
//! phase, the global wind, the clock and the substep counters. What the
//! configuration and the terrain determine (the ghost lattice, the lattice's
//! calibration) is rebuilt by the domain that takes the state, so that
//! domain must be made with the same configuration (the thread count aside)
//! and the same terrain; both are checked by fingerprint. The format is
//! little-endian binary, versioned by its header.

use super::Domain;
use crate::error::{Error, ErrorKind, Result};
use crate::sph::Set;
use glam::{DVec2, Vec3};
use std::io::{Read, Write};

const MAGIC: &[u8; 8] = b"WSPHSTAT";
const VERSION: u32 = 3;

/// FNV-1a, 64 bit: a fingerprint, not a cryptographic hash.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 = (self.0 ^ x as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

impl Domain {
    /// Fingerprint of what the state depends on besides itself: the
    /// configuration (not its thread count, which changes no result) and the
    /// terrain as loaded.
    fn state_fingerprint(&self) -> Result<(u64, u64)> {
        let sim = self.sim()?;
        let mut cfg = self.cfg.clone();
        cfg.threads = 1;
        let mut c = Fnv::new();
        c.bytes(format!("{cfg:?}").as_bytes());
        let t = &sim.terrain;
        let mut h = Fnv::new();
        for v in [t.cols() as u64, t.rows() as u64] {
            h.bytes(&v.to_le_bytes());
        }
        let ((cx, cy), (ox, oy)) = (t.cell_size(), t.origin());
        for v in [cx, cy, ox, oy] {
            h.bytes(&v.to_le_bytes());
        }
        for v in t.heights() {
            h.bytes(&v.to_le_bytes());
        }
        Ok((c.0, h.0))
    }

    /// Writes the flow's state to `out` (see the module's documentation for
    /// what it holds). Errors: `NoTerrain` before a heightmap is loaded; `Io`
    /// when `out` fails.
    pub fn save_state(&self, out: &mut impl Write) -> Result<()> {
        let (cfg_print, terrain_print) = self.state_fingerprint()?;
        let sim = self.sim()?;
        let f = &sim.fluid;
        let mut w = Writer(Vec::with_capacity(64 + f.len() * 49));
        w.0.extend_from_slice(MAGIC);
        w.u32(VERSION);
        w.u64(cfg_print);
        w.u64(terrain_print);
        w.f64(self.sim_time);
        w.f64(self.pending);
        w.u64(self.substeps_total);
        w.u32(self.substeps_last);
        w.vec3(self.wind);
        for v in [
            sim.anchor,
            sim.lattice_origin,
            sim.center,
            sim.target,
            sim.travel,
            sim.wind_travel,
        ] {
            w.f64(v.x);
            w.f64(v.y);
        }
        w.f64(sim.next_dt);
        w.u32(sim.iterations[0]);
        w.u32(sim.iterations[1]);
        w.u64(f.len() as u64);
        f.pos.iter().for_each(|&v| w.vec3(v));
        f.vel.iter().for_each(|&v| w.vec3(v));
        f.set.iter().for_each(|&s| w.0.push(s as u8));
        f.id.iter().for_each(|&v| w.u32(v));
        f.agl.iter().for_each(|&v| w.f32(v));
        f.density.iter().for_each(|&v| w.f32(v));
        f.frozen_pressure.iter().for_each(|&v| w.f32(v));
        w.u64(f.pressure_rate.len() as u64);
        f.pressure_rate.iter().for_each(|&v| w.f32(v));
        out.write_all(&w.0)
            .and_then(|_| out.flush())
            .map_err(|e| Error::new(ErrorKind::Io, format!("save_state: {e}")))
    }

    /// Takes up a state written by [`Domain::save_state`]. The domain must
    /// have been made with the same configuration (any thread count) and have
    /// the same terrain loaded; the substeps after it then give, to the bit,
    /// what the saved domain's would have.
    ///
    /// Errors: `NoTerrain` before a heightmap is loaded; `Io` when `input`
    /// fails; `Format` for a state that is not one, of another
    /// version, of another configuration or terrain, cut short, or with a value no
    /// substep could have made (non-finite, a bad set, identities that are
    /// not 0..N once each). On error the domain is left as it was.
    pub fn restore_state(&mut self, input: &mut impl Read) -> Result<()> {
        let (cfg_print, terrain_print) = self.state_fingerprint()?;
        let mut bytes = Vec::new();
        input
            .read_to_end(&mut bytes)
            .map_err(|e| Error::new(ErrorKind::Io, format!("restore_state: {e}")))?;
        let mut r = Reader {
            bytes: &bytes,
            at: 0,
        };
        if r.take(8)? != MAGIC {
            return Err(format_error("it does not start with WSPHSTAT"));
        }
        let version = r.u32()?;
        if version != VERSION {
            return Err(format_error(format!(
                "its version is {version}; this library reads {VERSION}"
            )));
        }
        if r.u64()? != cfg_print {
            return Err(format_error(
                "it was saved by a domain of another configuration",
            ));
        }
        if r.u64()? != terrain_print {
            return Err(format_error("it was saved over another terrain"));
        }
        let sim_time = r.f64()?;
        let pending = r.f64()?;
        let substeps_total = r.u64()?;
        let substeps_last = r.u32()?;
        let wind = r.vec3()?;
        let mut places = [DVec2::ZERO; 6];
        for p in &mut places {
            *p = DVec2::new(r.f64()?, r.f64()?);
        }
        let next_dt = r.f64()?;
        let iterations = [r.u32()?, r.u32()?];
        let n = r.u64()?;
        let expected = self.sim()?.fluid.len();
        if n != expected as u64 {
            return Err(format_error(format!(
                "it holds {n} particles; this domain has {expected}"
            )));
        }
        let n = expected;
        let pos = r.many(n, Reader::vec3)?;
        let vel = r.many(n, Reader::vec3)?;
        let set = r.many(n, |r| match r.take(1)?[0] {
            0 => Ok(Set::Sph),
            1 => Ok(Set::Ring),
            2 => Ok(Set::Lid),
            3 => Ok(Set::Parked),
            4 => Ok(Set::Outflow),
            s => Err(format_error(format!("a particle's set is {s}"))),
        })?;
        let id = r.many(n, Reader::u32)?;
        let agl = r.many(n, Reader::f32)?;
        let density = r.many(n, Reader::f32)?;
        let frozen_pressure = r.many(n, Reader::f32)?;
        let rates = r.u64()?;
        if rates != 0 && rates != n as u64 {
            return Err(format_error(format!(
                "it holds {rates} pressure rates for {n} particles"
            )));
        }
        let pressure_rate = r.many(rates as usize, Reader::f32)?;
        if r.at != bytes.len() {
            return Err(format_error(format!(
                "{} bytes follow its end",
                bytes.len() - r.at
            )));
        }

        let scalars_finite = [sim_time, pending, next_dt].iter().all(|v| v.is_finite())
            && places.iter().all(|p| p.is_finite())
            && wind.is_finite();
        let arrays_finite = pos.iter().chain(&vel).all(|v| v.is_finite())
            && agl
                .iter()
                .chain(&density)
                .chain(&frozen_pressure)
                .chain(&pressure_rate)
                .all(|v| v.is_finite());
        if !scalars_finite || !arrays_finite {
            return Err(format_error("it holds a non-finite value"));
        }
        if sim_time < 0.0 || pending < 0.0 || next_dt <= 0.0 {
            return Err(format_error(format!(
                "its clock is t = {sim_time} s, pending {pending} s, next substep {next_dt} s"
            )));
        }
        let mut seen = vec![false; n];
        for &i in &id {
            match seen.get_mut(i as usize) {
                Some(s) if !*s => *s = true,
                _ => {
                    return Err(format_error(format!(
                        "particle identity {i} is out of 0..{n} or repeated"
                    )))
                }
            }
        }

        self.sim_time = sim_time;
        self.pending = pending;
        self.substeps_total = substeps_total;
        self.substeps_last = substeps_last;
        self.wind = wind;
        let sim = self.sim.as_mut().expect("checked above");
        [
            sim.anchor,
            sim.lattice_origin,
            sim.center,
            sim.target,
            sim.travel,
            sim.wind_travel,
        ] = places;
        sim.wind = wind;
        sim.params.set_wind_speed(wind.truncate().length());
        sim.next_dt = next_dt;
        sim.iterations = iterations;
        let f = &mut sim.fluid;
        (f.pos, f.vel, f.set, f.id, f.agl, f.density) = (pos, vel, set, id, agl, density);
        f.frozen_pressure = frozen_pressure;
        f.pressure_rate = pressure_rate;
        f.resize_work(&sim.params);
        sim.places.clear();
        self.pool.install(|| {
            if let Some(y) = sim.top.slice_y() {
                if y != sim.anchor.y {
                    sim.top = std::sync::Arc::new(crate::terrain::ColumnTop::new(
                        &sim.ground,
                        sim.top.depth(),
                        sim.region.dx as f64,
                        Some(sim.anchor.y),
                    ));
                }
            }
            sim.deepest = sim.footprint_deepest();
            sim.drive_factor = sim.region_drive_factor();
            sim.relay_ghosts();
            // Saved in the order of the last sort: the grid is rebuilt and
            // the order stays.
            sim.fluid.sort(sim.params.kernels.h, sim.region.dim);
        });
        Ok(())
    }
}

fn format_error(why: impl std::fmt::Display) -> Error {
    Error::new(
        ErrorKind::Format,
        format!("restore_state: the state is refused: {why}"),
    )
}

struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn vec3(&mut self, v: Vec3) {
        [v.x, v.y, v.z].into_iter().for_each(|c| self.f32(c));
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(format_error(format!(
                "it ends early ({} bytes, {n} more wanted at byte {})",
                self.bytes.len(),
                self.at
            )));
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        Ok(self.take(N)?.try_into().expect("N bytes"))
    }
    fn u32(&mut self) -> Result<u32> {
        self.array().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64> {
        self.array().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32> {
        self.array().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64> {
        self.array().map(f64::from_le_bytes)
    }
    fn vec3(&mut self) -> Result<Vec3> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
    /// `n` values read by `one`, refusing a count the rest cannot hold before
    /// allocating for it.
    fn many<T>(&mut self, n: usize, one: impl Fn(&mut Self) -> Result<T>) -> Result<Vec<T>> {
        let mut v = Vec::with_capacity(n.min(self.bytes.len() - self.at));
        for _ in 0..n {
            v.push(one(self)?);
        }
        Ok(v)
    }
}
