//! The force on probes where the wind differs across the span: a glider
//! flying along the `ridge2d` ridge (15 m/s across it, after 60 s of flow)
//! with its wing tips either side of the lift band's edge by the crest, the
//! windward tip in rising air and the other in sinking air. The probes feel a
//! rolling moment that lifts the windward wing, of the size that the two
//! tips' own samples give through the drag law; the gradient along the span
//! gives the gust roll rate of the same sense (README, "What a sample
//! holds").

mod common;

use common::*;
use glam::{DVec3, Vec3};
use windsph::{Probe, Source};

#[test]
fn a_wing_in_the_lift_band_rolls_the_glider_away_from_it() {
    let mut d = ridge2d();
    d.step(60.0).unwrap();
    let agl = 50.0;
    let half_span = 9.0; // an 18 m two-seater
    let w_at = |x: f64| {
        let g = d.terrain_height(x, 0.0).unwrap();
        let s = d.sample(DVec3::new(x, 0.0, g + agl)).unwrap();
        assert_eq!(s.source, Source::Sph, "x = {x}");
        s.wind.z
    };
    // The lift band's edge: the first place, going downwind from the
    // windward slope, where the upwind tip rises and the downwind tip sinks.
    let centre = (0..400)
        .map(|k| -200.0 + k as f64)
        .find(|&x| w_at(x - half_span) > 0.0 && w_at(x + half_span) < 0.0)
        .expect("a lift band edge between x = -200 and 200 m");
    let z = d.terrain_height(centre, 0.0).unwrap() + agl;
    // Level wings along x (the glider flies north, along the ridge, at
    // 25 m/s), one probe per wing, each standing for half the wing.
    let tips = [centre - half_span, centre + half_span];
    let probes = tips.map(|x| Probe {
        position: DVec3::new(x, 0.0, z),
        area_m2: 9.0,
        drag_coefficient: 1.2,
    });
    let velocity = Vec3::new(0.0, 25.0, 0.0);
    let reference = DVec3::new(centre, 0.0, z);
    let f = d.force(&probes, velocity, reference).unwrap();

    // What the tips' own winds give: ½ρ·Cd·A·|w − v|·(w − v) each, and
    // their moments about the centre.
    let (mut force, mut moment) = (DVec3::ZERO, DVec3::ZERO);
    let mut winds = Vec::new();
    for p in &probes {
        let s = d.sample(p.position).unwrap();
        let rel = (s.wind - velocity).as_dvec3();
        let fi = rel * (0.5 * s.density as f64 * 1.2 * 9.0 * rel.length());
        force += fi;
        moment += (p.position - reference).cross(fi);
        winds.push(s.wind);
    }
    println!(
        "edge at x = {centre} m: tip winds w {:+.3} / {:+.3} m/s; moment {:?} N·m (expected {:?}), force {:?} N",
        winds[0].z, winds[1].z, f.moment, moment, f.force
    );
    let (up, down) = (winds[0].z, winds[1].z);
    assert!(up > 0.0 && down < 0.0, "tips at {up} and {down} m/s");
    // The rolling moment about the direction of flight (+y): positive lifts
    // the west (windward) wing and lowers the east one.
    let roll = f.moment.y as f64;
    assert!(
        roll > 0.0,
        "rolling moment {roll} N·m lowers the windward wing"
    );
    // Its size: the tips' forces times their arms, within f32 rounding of
    // the sums (relative 1e-5). The wings are level, so it is the tips'
    // vertical forces times their half span.
    assert!(
        (roll - moment.y).abs() < 1e-5 * moment.y.abs(),
        "rolling moment {roll} N·m, the tips' winds give {}",
        moment.y
    );
    for k in 0..3 {
        assert!((f.force[k] as f64 - force[k]).abs() < 1e-5 * force.length());
    }
    let mean = (winds[0] + winds[1]) / 2.0;
    assert!((f.mean_wind - mean).length() < 1e-5);

    // The same from the gradient, as the README has a flight model take
    // it: in body axes (x forward = north, y right = east, z down), p_gust
    // = ∂w/∂y, positive here, so that the aerodynamic roll rate p − p_gust
    // is that of the windward (left) wing going down into the air: the roll
    // damping lifts it, as the probes' moment does. The gradient at one
    // point carries the particles' noise, about ±0.02 1/s at this spacing
    // (along the crest 50 m up it reads −0.068 to −0.001 1/s within 10 m),
    // as large as this edge's 0.017 1/s across the span: the test takes its
    // mean over the span, seven points 3 m apart, as a wing feels it.
    let dw_up_dx = (-3..=3)
        .map(|k| {
            let p = DVec3::new(centre + 3.0 * k as f64, 0.0, z);
            d.sample(p).unwrap().gradient[3 * 2] as f64 // ∂w_up/∂x_east
        })
        .sum::<f64>()
        / 7.0;
    let p_gust = -dw_up_dx; // ∂w_down/∂y_right
    let across = (down - up) as f64 / (2.0 * half_span);
    println!("p_gust {p_gust:+.4} 1/s; the tips' difference over the span {across:+.4} 1/s");
    assert!(p_gust > 0.0, "p_gust {p_gust}");
}
