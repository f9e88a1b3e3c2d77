//! Issue 15: a plugin written outside the engine (`crates/example-plugins`), named by a scene,
//! changes the physics as it says, and a checkpointed run that uses it resumes bit for bit; a
//! probe written the same way (`fluid_energy`) reads what hydrostatics says of still water;
//! a motion written the same way (`piston`) moves its body exactly as its kinematics says and
//! the water at the paddle's face follows it.
//!
//! The plugin accelerates the fluid uniformly along +x by `a` on top of gravity `g`. In the
//! steady state the water is at rest in the tank, so its free surface is normal to the
//! effective gravity `(a, -g)`: a plane of slope `a / g` (hydrostatics in a uniformly
//! accelerated frame). Bound 5 %: the issue's; the measurement is the mean free-surface height
//! at the still-water scene's gauges x = 0.1 and 0.3 m over 1.5-2.5 s (about two periods of the
//! tank's first sloshing mode, 0.57 s, after the force has ramped in over 0.5 s).

use mrmps_engine::Simulation;
use mrmps_engine::overrides::Override;
use mrmps_engine::scene::Scene;
use mrmps_example_plugins::{ALL, FluidEnergySeries};

mod common;

const A: f64 = 1.962;

/// The still-water scene with `plugins` as its plugins block, and its text.
fn still_water_with(plugins: &str) -> (Scene, String) {
    let set = Override { path: "plugins".into(), value: plugins.into() };
    Scene::load_with(&common::root().join("scenes/still_water.ron"), &[set]).unwrap()
}

/// The still-water scene with the force plugin, and its text.
fn scene() -> (Scene, String) {
    still_water_with(&format!("[(name: \"horizontal_acceleration\", params: (a_m_s2: {A}, ramp_s: 0.5))]"))
}

#[test]
fn horizontal_acceleration_tilts_the_free_surface_to_a_over_g() {
    let (scene, _) = scene();
    let mut sim = Simulation::with_plugins(&scene, 2, &ALL).unwrap();
    let g = 9.81;
    let gauge = |sim: &Simulation, name: &str| sim.probes().channels.iter().position(|c| c.probe.name() == name).unwrap();
    let (left, right) = (gauge(&sim, "gauge_x0.1"), gauge(&sim, "gauge_x0.3"));
    let (mut sum, mut count) = ([0.0; 2], [0usize; 2]);
    while sim.time() < 2.5 {
        sim.step().unwrap();
        for (k, t, eta) in sim.drain_probe_samples() {
            if t >= 1.5 {
                for (side, probe) in [left, right].into_iter().enumerate() {
                    if k == probe {
                        sum[side] += eta;
                        count[side] += 1;
                    }
                }
            }
        }
    }
    assert!(count[0] > 50 && count[1] > 50, "{count:?}");
    let (eta_left, eta_right) = (sum[0] / count[0] as f64, sum[1] / count[1] as f64);
    let slope = (eta_right - eta_left) / 0.2;
    let want = A / g;
    println!(
        "surface at x = 0.1 m {eta_left:+.4} m, at 0.3 m {eta_right:+.4} m: slope {slope:.4}, a/g = {want:.4} ({:+.1} %)",
        100.0 * (slope / want - 1.0)
    );
    assert!((slope / want - 1.0).abs() < 0.05, "slope {slope} against a/g = {want}");
}

#[test]
fn a_run_with_a_plugin_resumes_bit_for_bit() {
    let (scene, text) = scene();
    let (stop, end) = (1500, 2500);
    let mut straight = Simulation::with_plugins(&scene, 2, &ALL).unwrap();
    let mut checkpoint = Vec::new();
    while straight.steps() < end {
        if straight.steps() == stop {
            checkpoint = straight.checkpoint(&text);
        }
        straight.step().unwrap();
    }
    // The checkpoint's scene names the plugin: without it the run cannot resume...
    let e = Simulation::resume(&checkpoint, 2).err().expect("resumed without the plugin");
    assert!(e.contains("unknown plugin \"horizontal_acceleration\""), "{e}");
    // ...and with it, it is the run that was checkpointed (the plugin acts from t = 0 on, so
    // the states differ from a run without it).
    let (_, _, mut resumed) = Simulation::resume_with_plugins(&checkpoint, 2, &ALL).unwrap();
    while resumed.steps() < end {
        resumed.step().unwrap();
    }
    let bits = |sim: &mut Simulation| {
        sim.particle_rows()
            .iter()
            .flat_map(|r| [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.pressure, r.number_density])
            .map(f64::to_bits)
            .collect::<Vec<_>>()
    };
    assert!(bits(&mut straight) == bits(&mut resumed), "the resumed run differs from the straight one");
    let mut plain = Simulation::new(&Scene { plugins: Vec::new(), ..scene.clone() }, 2).unwrap();
    while plain.steps() < end {
        plain.step().unwrap();
    }
    let (a, b) = (straight.particle_rows(), plain.particle_rows());
    let mean_u = |rows: &[mrmps_engine::sim::ParticleRow]| rows.iter().map(|r| r.velocity.x).sum::<f64>() / rows.len() as f64;
    println!("mean u after {end} steps: {:.3e} m/s with the plugin, {:.3e} without", mean_u(&a), mean_u(&b));
    assert!(bits(&mut straight) != bits(&mut plain));
}

#[test]
fn a_custom_probe_plugin_samples_still_water_as_hydrostatics_says() {
    // Still water 0.4 m wide and h = 0.2 m deep at rest: its centre of mass sits at h/2 and
    // its potential energy is rho0 g W h^2 / 2 = 78.48 J/m. Bounds: a quarter spacing
    // (1.25 mm) on the centre (the weakly compressible water settles by rho0 g h / (rho0 c^2)
    // = 0.5 % of h, 1 mm at most), 1 % on the energy. The kinetic energy is printed, not
    // bounded (the particles' jitter, not a settling, makes most of it). Samples
    // every 0.01 s from t = 0 (the initial schedule takes the first); the last one, taken at the
    // last step, equals the sums over the particles' components (to round-off).
    let (scene, _) = still_water_with("[(name: \"fluid_energy\", params: (every_s: 0.01))]");
    let mut sim = Simulation::with_plugins(&scene, 2, &ALL).unwrap();
    // To the step at which the sample of t = 0.2 s is taken (within the probe's 1e-12 s).
    while sim.time() < 0.2 - 1e-12 {
        sim.step().unwrap();
    }
    let series = sim.world().resource::<FluidEnergySeries>();
    let times: Vec<f64> = series.samples.iter().map(|s| s.t_s).collect();
    assert_eq!(times.len(), 21, "{times:?}");
    assert_eq!(times[0], 0.0);
    let (h, w, rho_g) = (0.2, 0.4, 1000.0 * 9.81);
    for s in &series.samples {
        assert!((s.centre_m.y - h / 2.0).abs() < 0.25 * 0.005, "t = {}: centre {}", s.t_s, s.centre_m);
        assert!((s.potential_j_m / (rho_g * w * h * h / 2.0) - 1.0).abs() < 0.01, "t = {}: {} J/m", s.t_s, s.potential_j_m);
    }
    let most = series.samples.iter().map(|s| s.kinetic_j_m).fold(0.0, f64::max);
    let last = *series.samples.last().unwrap();
    assert_eq!(last.t_s, sim.time());
    let (mut kinetic, mut potential, mut mass, mut moment) = (0.0, 0.0, 0.0, glam::DVec2::ZERO);
    for r in sim.particle_rows().iter().filter(|r| r.role == mrmps_engine::components::Role::Fluid) {
        let m = 1000.0 * 0.005 * 0.005;
        kinetic += 0.5 * m * r.velocity.length_squared();
        potential += m * 9.81 * r.position.y;
        mass += m;
        moment += m * r.position;
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-12);
    assert!(close(last.kinetic_j_m, kinetic) && close(last.potential_j_m, potential), "{last:?} against {kinetic} and {potential} J/m");
    assert!((last.centre_m - moment / mass).length() < 1e-12, "{last:?}");
    println!(
        "still water at t = {:.2} s: centre of mass ({:.5}, {:.5}) m, potential {:.3} J/m (rho0 g W h^2/2 = {:.3}), kinetic {:.2e} J/m (largest sample {most:.2e})",
        last.t_s,
        last.centre_m.x,
        last.centre_m.y,
        last.potential_j_m,
        rho_g * w * h * h / 2.0,
        last.kinetic_j_m
    );
}

/// A 0.8 m tank, water 0.2 m deep, 1 cm spacing, and a paddle 2 cm thick at its left end
/// (`motion: External`) that the `piston` plugin moves.
const PADDLE: &str = r#"Scene(
    name: "paddle",
    numerics: (spacing_m: 0.01, kernel_ratio: 2.0, free_surface_beta: 0.99, courant: 0.5,
               sound_speed_m_s: 20.0, gravity_m_s2: (0.0, -9.81), density_kg_m3: 1000.0, gravity_ramp_s: 0.2),
    end_time_s: 3.0,
    tank: (width_m: 0.8, height_m: 0.4),
    fluid: [(min_m: (0.05, 0.0), max_m: (0.8, 0.2))],
    bodies: [(name: "paddle", vertices_m: [(0.03, 0.0), (0.05, 0.0), (0.05, 0.33), (0.03, 0.33)], motion: External)],
    output: (every_s: 0.005),
    probes: [Gauge(name: "gauge", x_m: 0.4, still_level_m: 0.2)],
    plugins: [(name: "piston", params: (body: "paddle", stroke_m: 0.02, period_s: 0.8, ramp_s: 0.8))],
)"#;

#[test]
fn a_motion_plugin_moves_its_body_exactly_and_the_water_at_its_face_follows_it() {
    // Bounds: the paddle's particles sit at rest + x(t) with velocity x'(t) (the kinematics,
    // to round-off). The water cannot pass through the paddle's face: at a piston wave maker
    // the horizontal velocity of the water at the face equals the paddle's at every depth
    // (the kinematic condition, exact in linear wave-maker theory). Measured as the mean u of
    // the fluid particles within 1.5 spacings of the face, below 0.15 m, every 20 steps after
    // the first 0.2 s: regressed on the paddle's velocity, slope within 20 % of 1 (the
    // particles nearest the wall stand off it by about a spacing and carry its pressure
    // noise) and correlation above 0.9. A scene whose External body no plugin moves is an error.
    use mrmps_engine::components::{Position, Role, Velocity};
    use mrmps_engine::prelude::Kinematics;
    use mrmps_engine::systems::rigid_motion::BodyMember;
    let scene = Scene::from_ron(PADDLE).unwrap();
    let mut sim = Simulation::with_plugins(&scene, 2, &ALL).unwrap();
    let kin = mrmps_example_plugins::PistonParams { body: "paddle".into(), stroke_m: 0.02, period_s: 0.8, ramp_s: 0.8 };
    let (mut pairs, mut checked) = (Vec::new(), 0);
    while sim.time() < 2.0 - 1e-12 {
        sim.step().unwrap();
        if !sim.steps().is_multiple_of(20) {
            continue;
        }
        let (t, world) = (sim.time(), sim.world_mut());
        let (d, v) = (kin.displacement(t), kin.velocity(t));
        let mut q = world.query::<(&BodyMember, &Position, &Velocity)>();
        for (m, x, u) in q.iter(world) {
            assert!((x.0 - (m.rest + d)).length() < 1e-12 && (u.0 - v).length() < 1e-12, "t = {t}: {x:?} {u:?}");
            checked += 1;
        }
        if t >= 0.2 {
            let face = 0.05 + d.x;
            let mut q = world.query::<(&Role, &Position, &Velocity)>();
            let near: Vec<f64> =
                q.iter(world).filter(|(r, x, _)| **r == Role::Fluid && x.0.x < face + 0.015 && x.0.y < 0.15).map(|(_, _, u)| u.0.x).collect();
            if !near.is_empty() {
                pairs.push((v.x, near.iter().sum::<f64>() / near.len() as f64));
            }
        }
    }
    let n = pairs.len() as f64;
    let (mx, my) = (pairs.iter().map(|p| p.0).sum::<f64>() / n, pairs.iter().map(|p| p.1).sum::<f64>() / n);
    let (sxx, syy, sxy) =
        pairs.iter().fold((0.0, 0.0, 0.0), |(a, b, c), p| (a + (p.0 - mx).powi(2), b + (p.1 - my).powi(2), c + (p.0 - mx) * (p.1 - my)));
    let (slope, corr) = (sxy / sxx, sxy / (sxx * syy).sqrt());
    println!(
        "paddle followed its kinematics at {checked} particle-samples; water at its face: u = {slope:.3} U (correlation {corr:.3}) over {} samples",
        pairs.len()
    );
    assert!((slope - 1.0).abs() < 0.2 && corr > 0.9, "slope {slope}, correlation {corr}");
    let mut bare = Scene::from_ron(PADDLE).unwrap();
    bare.plugins.clear();
    let e = Simulation::with_plugins(&bare, 1, &ALL).err().expect("an External body with no plugin was accepted");
    assert!(e.contains("\"paddle\" has motion External"), "{e}");
}
