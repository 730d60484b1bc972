//! Elevation files (ESRI ASCII grids, SRTM tiles) and the geodetic helpers:
//! what is accepted, where it is placed, and that every malformed file gets a
//! Format error naming the line, field or byte offset.

use windsph::terrain::dem::{parse_asc, parse_hgt};
use windsph::{Config, Dem, Domain, ErrorKind, GeoOrigin};

fn asc(text: &str) -> windsph::Result<Dem> {
    parse_asc(text.as_bytes(), None)
}

fn format_error(text: &str, words: &str) {
    let e = asc(text).expect_err(text);
    assert_eq!(e.kind, ErrorKind::Format, "{}", e.message);
    assert!(
        e.message.contains(words),
        "message \"{}\" should contain \"{words}\"",
        e.message
    );
}

#[test]
fn asc_header_in_any_case_and_order_rows_north_first() {
    let a = asc("NCOLS 3\nnrows 2\nXLLCorner 1000\nyllcorner 2000\nCellSize 10\n1 2 3\n4 5 6\n")
        .unwrap();
    let b = asc("cellsize 10\nyllcorner 2000\nnrows 2\nxllcorner 1000\nncols 3\n1 2 3\n4 5 6\n")
        .unwrap();
    assert_eq!(a, b);
    assert_eq!((a.cols, a.rows), (3, 2));
    // The first data row is the northern edge: it becomes row 1 (south first).
    assert_eq!(a.heights, vec![4.0, 5.0, 6.0, 1.0, 2.0, 3.0]);
    // Corner coordinates: values sit at cell centres, half a cell in.
    assert_eq!(
        a.placement,
        windsph::Placement::Projected {
            x0: 1005.0,
            y0: 2005.0,
            dx: 10.0,
            dy: 10.0
        }
    );
    let c = asc("ncols 3\nnrows 2\nxllcenter 1005\nyllcenter 2005\ndx 10\ndy 10\n1 2 3\n4 5 6\n")
        .unwrap();
    assert_eq!(a, c);
    let hf = a.to_height_field(None).unwrap();
    assert_eq!(hf.height(1005.0, 2015.0), 1.0);
    assert_eq!(hf.height(1025.0, 2005.0), 6.0);
}

#[test]
fn asc_nodata_cells_are_filled_from_neighbours() {
    let g = asc("ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n10 10 10\n10 -9999 30\n30 30 30\n")
        .unwrap();
    let mid = g.heights[4];
    // Neighbours 10 (left), 30 (right), 10 (north), 30 (south), equally near.
    assert_eq!(mid, 20.0);
    assert!(g.heights.iter().all(|h| h.is_finite()));
    format_error(
        "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 10\nnodata_value -1\n-1 -1\n",
        "no valid height",
    );
}

#[test]
fn asc_geographic_or_projected() {
    let geo = "ncols 3\nnrows 2\nxllcorner -84.4\nyllcorner 36.4\ncellsize 0.001\n1 2 3\n4 5 6\n";
    assert!(matches!(
        asc(geo).unwrap().placement,
        windsph::Placement::Geographic { .. }
    ));
    // A cell size of 0.1 or more reads as metres, as does a .prj with PROJCS.
    let metres = geo.replace("cellsize 0.001", "cellsize 30");
    assert!(matches!(
        asc(&metres).unwrap().placement,
        windsph::Placement::Projected { .. }
    ));
    let prj = "PROJCS[\"UTM 16N\",GEOGCS[\"WGS 84\"]]";
    assert!(matches!(
        parse_asc(geo.as_bytes(), Some(prj)).unwrap().placement,
        windsph::Placement::Projected { .. }
    ));
    let prj = "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\"]]";
    assert!(matches!(
        parse_asc(
            metres.replace("cellsize 30", "cellsize 0.5").as_bytes(),
            Some(prj)
        )
        .unwrap()
        .placement,
        windsph::Placement::Geographic { .. }
    ));
}

#[test]
fn asc_malformed_files_name_the_line_or_field() {
    let head = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n";
    format_error(&format!("{head}1 2 3\n4 5\n"), "ends after 5 values");
    format_error(&format!("{head}1 2 3\n4 5 6 7\n"), "line 7: \"7\" follows");
    format_error(
        &format!("{head}1 2 3\n4 x 6\n"),
        "line 7: the value for row 1, column 1 is \"x\"",
    );
    format_error(
        &format!("{head}1 2 3\n4 nan 6\n"),
        "line 7: the value for row 1, column 1 is nan",
    );
    format_error(
        &format!("{head}1 2 3\n4 inf 6\n"),
        "is inf; it must be finite",
    );
    format_error(
        &format!("{head}1 2 3\n4 10001 6\n"),
        "is 10001 m; heights must be within",
    );
    format_error(&format!("{head}1 2 3\n4 -12000 6\n"), "is -12000 m");
    format_error(
        "ncols 0\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n",
        "ncols is 0",
    );
    format_error(
        "ncols -3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n",
        "ncols is -3",
    );
    format_error(
        "ncols 2.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n",
        "ncols is 2.5",
    );
    format_error(
        "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 0\n1 2 3\n4 5 6\n",
        "is 0; it must be > 0",
    );
    format_error(
        "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -5\n1 2 3\n4 5 6\n",
        "is -5",
    );
    format_error(
        "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2 3\n4 5 6\n",
        "no cellsize",
    );
    format_error(
        "ncols 3\nnrows 2\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
        "no xllcorner or xllcenter",
    );
    format_error(
        "ncols 3\nnrows 2\nxllcorner abc\nyllcorner 0\ncellsize 1\n",
        "line 3: header xllcorner is \"abc\"",
    );
    format_error(
        "ncols 3\nnrows 2\nxllcorner nan\nyllcorner 0\ncellsize 1\n",
        "line 3: header xllcorner is nan",
    );
    format_error(
        "ncols 3\nncols 3\n",
        "line 2: header key ncols appears twice",
    );
    format_error("ncols 3\nbanana 4\n", "line 2: unknown header key banana");
    format_error("ncols\nnrows 2\n", "line 1: header key ncols has no value");
    // Sizes whose product overflows, and a header claiming far more cells than
    // the file holds: refused before anything is allocated.
    format_error(
        "ncols 1000000000\nnrows 1000000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n",
        "exceeds",
    );
    format_error(
        &format!(
            "ncols 10000\nnrows 10000\nxllcorner 0\nyllcorner 0\ncellsize 1\n{}",
            "1 ".repeat(400)
        ),
        "claims 100000000 cells (10000 x 10000) but only",
    );
    format_error("", "no ncols");
}

fn hgt_bytes(n: usize, f: impl Fn(usize, usize) -> i16) -> Vec<u8> {
    let mut b = Vec::with_capacity(2 * n * n);
    for row_n in 0..n {
        for col in 0..n {
            b.extend_from_slice(&f(row_n, col).to_be_bytes());
        }
    }
    b
}

#[test]
fn hgt_tiles_place_fill_and_refuse() {
    // Heights rise to the east and the file's first row is the north edge.
    let bytes = hgt_bytes(1201, |row_n, col| {
        if (row_n, col) == (600, 600) {
            i16::MIN
        } else {
            (col as i16) + 2000 * (row_n == 0) as i16
        }
    });
    let dem = parse_hgt(&bytes, "n36w085.HGT").unwrap();
    assert_eq!((dem.cols, dem.rows), (1201, 1201));
    assert_eq!(
        dem.placement,
        windsph::Placement::Geographic {
            lon0: -85.0,
            lat0: 36.0,
            dlon: 1.0 / 1200.0,
            dlat: 1.0 / 1200.0
        }
    );
    // Row 0 (south) is the file's last row; the north row is the top one.
    assert_eq!(dem.heights[5], 5.0);
    assert_eq!(dem.heights[1200 * 1201 + 5], 2005.0);
    // The void (file row 600, column 600) is filled from its neighbours 599
    // and 601 in its row, and 600 above and below.
    assert!((dem.heights[600 * 1201 + 600] - 600.0).abs() < 1e-3);
    let s = parse_hgt(&hgt_bytes(1201, |_, _| 10), "S12E130.hgt").unwrap();
    assert!(
        matches!(s.placement, windsph::Placement::Geographic { lon0, lat0, .. } if lon0 == 130.0 && lat0 == -12.0)
    );

    let e = parse_hgt(&bytes[..1000], "N36W085.hgt").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Format);
    assert!(
        e.message.contains("this one is 1000 bytes"),
        "{}",
        e.message
    );
    let e = parse_hgt(&bytes, "tile.hgt").unwrap_err();
    assert!(
        e.message.contains("\"tile.hgt\" is not an SRTM tile name"),
        "{}",
        e.message
    );
    let e = parse_hgt(&bytes, "N96W085.hgt").unwrap_err();
    assert!(e.message.contains("N96W085"), "{}", e.message);
    let high = hgt_bytes(1201, |r, c| if (r, c) == (1, 2) { 12000 } else { 0 });
    let e = parse_hgt(&high, "N36W085.hgt").unwrap_err();
    assert_eq!(e.kind, ErrorKind::Format);
    assert!(
        e.message
            .contains(&format!("byte offset {}", 2 * (1201 + 2))),
        "{}",
        e.message
    );
    let void = hgt_bytes(1201, |_, _| i16::MIN);
    assert!(parse_hgt(&void, "N36W085.hgt")
        .unwrap_err()
        .message
        .contains("no valid height"));
}

#[test]
fn files_through_the_domain() {
    let dir = std::env::temp_dir().join(format!("windsph-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut cfg = Config::default();
    cfg.half_extent_x_m = 100.0;
    cfg.half_extent_y_m = 100.0;
    cfg.height_m = 100.0;
    let mut d = Domain::new(cfg).unwrap();
    let missing = dir.join("N36W085.hgt");
    let e = d.load_heightmap_file(&missing).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
    assert!(e.message.contains("N36W085.hgt"), "{}", e.message);
    let e = d.load_heightmap_file(dir.join("terrain.tif")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let bad = dir.join("bad.asc");
    std::fs::write(
        &bad,
        "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 10\n1 ?\n",
    )
    .unwrap();
    let e = d.load_heightmap_file(&bad).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Format);
    assert!(
        e.message.contains("bad.asc") && e.message.contains("line 6"),
        "{}",
        e.message
    );
    // A failed load leaves the domain as it was: still without terrain.
    assert_eq!(
        d.terrain_height(0.0, 0.0).unwrap_err().kind,
        ErrorKind::NoTerrain
    );
    // A projected grid keeps its coordinates; no geodetic origin comes with it.
    let good = dir.join("good.asc");
    std::fs::write(
        &good,
        "ncols 2\nnrows 2\nxllcorner 500\nyllcorner 500\ncellsize 1000\n30 40\n10 20\n",
    )
    .unwrap();
    d.load_heightmap_file(&good).unwrap();
    assert_eq!(d.terrain_height(1000.0, 1000.0).unwrap(), 10.0);
    assert_eq!(d.terrain_height(2000.0, 2000.0).unwrap(), 40.0);
    assert!(d.geo_origin().is_none());
    assert!(d.geo_to_local(36.0, -84.0, 0.0).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

/// The bundled DEM: Pine Mountain's crest and the valley beside it, at the
/// heights its provenance note gives.
#[test]
fn bundled_pine_mountain_dem() {
    let mut d = Domain::new(Config::default()).unwrap();
    d.load_heightmap_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/jacksboro_fault_dem.asc"
    ))
    .unwrap();
    let o = d.geo_origin().expect("a geographic grid sets the origin");
    // The grid's centre: 403 x 344 cells of 3″ from 84.41375° W, 36.44625° N.
    assert!((o.lat_deg() - (36.44625 + 343.0 / 2.0 / 1200.0 + 0.5 / 1200.0)).abs() < 1e-9);
    let crest = d.geo_to_local(36.652, -84.166, 0.0).unwrap();
    let z = d.terrain_height(crest.x, crest.y).unwrap();
    assert!((z - 600.0).abs() <= 10.0, "crest {z} m");
    let s = 500.0 / 2f64.sqrt();
    let valley = d.terrain_height(crest.x - s, crest.y + s).unwrap();
    assert!((valley - 421.0).abs() <= 15.0, "valley {valley} m");
    let (lo, hi) = d.terrain().unwrap().height_range();
    assert!(lo >= 236.0 && hi <= 1076.0 && hi - lo > 700.0, "{lo}..{hi}");
}

/// Vincenty's inverse formula on the WGS84 ellipsoid: the geodesic distance, m.
fn vincenty(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let (a, f) = (6_378_137.0f64, 1.0 / 298.257_223_563);
    let b = a * (1.0 - f);
    let u1 = ((1.0 - f) * lat1.to_radians().tan()).atan();
    let u2 = ((1.0 - f) * lat2.to_radians().tan()).atan();
    let l = (lon2 - lon1).to_radians();
    let mut lambda = l;
    let (mut s_sigma, mut c_sigma, mut sigma, mut c2a, mut c2sm) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for _ in 0..200 {
        let (sl, cl) = lambda.sin_cos();
        s_sigma = ((u2.cos() * sl).powi(2)
            + (u1.cos() * u2.sin() - u1.sin() * u2.cos() * cl).powi(2))
        .sqrt();
        c_sigma = u1.sin() * u2.sin() + u1.cos() * u2.cos() * cl;
        sigma = s_sigma.atan2(c_sigma);
        let sa = u1.cos() * u2.cos() * sl / s_sigma;
        c2a = 1.0 - sa * sa;
        // On the equator cos²α is 0 and the term vanishes.
        c2sm = if c2a > 0.0 {
            c_sigma - 2.0 * u1.sin() * u2.sin() / c2a
        } else {
            0.0
        };
        let c = f / 16.0 * c2a * (4.0 + f * (4.0 - 3.0 * c2a));
        let next = l
            + (1.0 - c)
                * f
                * sa
                * (sigma + c * s_sigma * (c2sm + c * c_sigma * (-1.0 + 2.0 * c2sm * c2sm)));
        if (next - lambda).abs() < 1e-13 {
            break;
        }
        lambda = next;
    }
    let u2_ = c2a * (a * a - b * b) / (b * b);
    let aa = 1.0 + u2_ / 16384.0 * (4096.0 + u2_ * (-768.0 + u2_ * (320.0 - 175.0 * u2_)));
    let bb = u2_ / 1024.0 * (256.0 + u2_ * (-128.0 + u2_ * (74.0 - 47.0 * u2_)));
    let ds = bb
        * s_sigma
        * (c2sm
            + bb / 4.0
                * (c_sigma * (-1.0 + 2.0 * c2sm * c2sm)
                    - bb / 6.0
                        * c2sm
                        * (-3.0 + 4.0 * s_sigma * s_sigma)
                        * (-3.0 + 4.0 * c2sm * c2sm)));
    b * aa * (sigma - ds)
}

/// Distances on the local plane agree with the geodesic within 0.1% out to
/// 50 km, from the origin and between any two points, at several latitudes;
/// the inverse returns the point to a millimetre.
#[test]
fn local_plane_distances_agree_with_the_geodesic() {
    let mut worst = 0.0f64;
    for (lat0, lon0) in [
        (0.0, 10.0),
        (36.652, -84.166),
        (60.0, 25.0),
        (-45.0, 170.0),
        (78.0, 15.0),
    ] {
        let o = GeoOrigin::new(lat0, lon0).unwrap();
        let mut pts = Vec::new();
        for k in 0..24 {
            let az = (k as f64 * 15.0).to_radians();
            for r in [1_000.0, 10_000.0, 30_000.0, 50_000.0] {
                // Step out along the plane, then take that point's lat/lon.
                let (lat, lon) = o.to_geo(r * az.sin(), r * az.cos());
                let (x, y) = o.to_local(lat, lon);
                assert!(
                    (x - r * az.sin()).abs() < 1e-3 && (y - r * az.cos()).abs() < 1e-3,
                    "inverse at {lat0}, {lon0}: ({x}, {y})"
                );
                pts.push((lat, lon, x, y));
            }
        }
        for (i, p) in pts.iter().enumerate() {
            let g = vincenty(lat0, lon0, p.0, p.1);
            let plane = (p.2 * p.2 + p.3 * p.3).sqrt();
            worst = worst.max((plane - g).abs() / g);
            let q = &pts[(i * 7 + 3) % pts.len()];
            let g = vincenty(p.0, p.1, q.0, q.1);
            if g > 100.0 {
                let plane = ((p.2 - q.2).powi(2) + (p.3 - q.3).powi(2)).sqrt();
                worst = worst.max((plane - g).abs() / g);
            }
        }
    }
    println!(
        "largest relative difference from the geodesic: {:.2e}",
        worst
    );
    assert!(worst < 1e-3, "{worst}");
}

#[test]
fn geo_arguments_are_checked() {
    for (lat, lon, words) in [
        (91.0, 0.0, "lat_deg is 91"),
        (f64::NAN, 0.0, "lat_deg is NaN"),
        (0.0, 181.0, "lon_deg is 181"),
        (0.0, f64::INFINITY, "lon_deg is inf"),
        (89.5, 0.0, "within [-89, 89]"),
    ] {
        let e = GeoOrigin::new(lat, lon).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message.contains(words), "{}", e.message);
    }
}

/// Vast terrain: a whole 3601² SRTM tile serves a domain while only the
/// domain's neighbourhood is prepared, and a 20 km move brings the new
/// neighbourhood in. (Load time and memory are measured by
/// `examples/terrain_bench.rs`, not here.)
#[test]
fn a_whole_srtm_tile_prepares_only_the_neighbourhood() {
    let dir = std::env::temp_dir().join(format!("windsph-tile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("N36W085.hgt");
    let n = 3601;
    let bytes = hgt_bytes(n, |r, c| {
        (300.0 + 100.0 * ((r + c) as f64 / 200.0).sin()) as i16
    });
    std::fs::write(&path, bytes).unwrap();
    let mut cfg = Config::default();
    cfg.half_extent_x_m = 200.0;
    cfg.half_extent_y_m = 200.0;
    cfg.height_m = 100.0;
    let mut big = Domain::new(cfg.clone()).unwrap();
    big.load_heightmap_file(&path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let hf = big.terrain().unwrap();
    assert!(hf.cols() > 3600 && hf.rows() > 3600);
    // The same domain over a small grid lays as many ghosts (to within the
    // sub-columns that steeper ground takes): the count is the footprint's,
    // not the tile's.
    let mut small = Domain::new(cfg).unwrap();
    small
        .load_heightmap(
            windsph::HeightField::from_fn(40, 40, 25.0, -500.0, -500.0, |_, _| 300.0).unwrap(),
        )
        .unwrap();
    let (gb, gs) = (big.stats().ghost_particles, small.stats().ghost_particles);
    assert!(
        gb >= gs && gb <= 2 * gs,
        "ghosts: tile {gb}, small grid {gs}"
    );
    let reach = |d: &Domain| {
        let c = d.center().unwrap();
        let g = d.ghosts().unwrap();
        (0..g.pos.len())
            .map(|i| {
                let p = g.world(i);
                (p.x - c.x).abs().max((p.y - c.y).abs())
            })
            .fold(0.0f64, f64::max)
    };
    let before = reach(&big);
    let c = big.center().unwrap();
    big.set_center(c.x + 20_000.0, c.y).unwrap();
    big.step(0.1).unwrap();
    let after = reach(&big);
    // Ghosts lie under the footprint (200 m + ring + a spacing) of the new centre.
    assert!(
        after < 320.0 && (after - before).abs() < 25.0,
        "{before} -> {after}"
    );
    // Each ghost's foot is on the new neighbourhood's surface (the ground the
    // fluid stands on), and the ghost below it.
    let g = big.ghosts().unwrap();
    let fluid_ground = big.fluid_ground().unwrap();
    for i in 0..g.pos.len() {
        let (p, foot) = (g.world(i), g.foot[i]);
        let ground = fluid_ground.height(g.anchor.x + foot.x as f64, g.anchor.y + foot.y as f64);
        assert!(
            (foot.z as f64 - ground).abs() < 0.05,
            "ghost {i}: foot {} on ground {ground}",
            foot.z
        );
        assert!(
            p.z < foot.z as f64,
            "ghost {i} at {} above its foot {}",
            p.z,
            foot.z
        );
    }
}
