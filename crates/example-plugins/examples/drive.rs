//! Driving a simulation from Rust: load a shipped scene with an override, add this crate's
//! plugin, step it, read probes and particles. The sloshing of the still-water tank set moving
//! by a horizontal acceleration, printed every 0.1 s:
//!
//! `cargo run --release -p mrmps-example-plugins --example drive [A_M_S2] [UNTIL_S]`

use mrmps_engine::prelude::*;
use std::path::Path;

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let a: f64 = args.next().map_or(Ok(1.962), |v| v.parse()).map_err(|e| format!("A_M_S2: {e}"))?;
    let until: f64 = args.next().map_or(Ok(1.0), |v| v.parse()).map_err(|e| format!("UNTIL_S: {e}"))?;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/still_water.ron");
    // The same override `mrmps run --set` takes: the plugin, named by the scene.
    let plugin = Override::parse(&format!("plugins=[(name: \"horizontal_acceleration\", params: (a_m_s2: {a}, ramp_s: 0.2))]"))?;
    let (scene, _text) = Scene::load_with(&path, &[plugin]).map_err(|e| e.to_string())?;
    let mut sim = Simulation::with_plugins(&scene, 0, &mrmps_example_plugins::ALL)?;
    let gauge = |sim: &Simulation, name: &str| sim.probes().channels.iter().position(|c| c.probe.name() == name).ok_or(format!("no probe {name}"));
    let (left, right) = (gauge(&sim, "gauge_x0.1")?, gauge(&sim, "gauge_x0.3")?);
    let (mut eta_left, mut eta_right, mut next) = (0.0, 0.0, 0.1);
    println!("still water, a = {a} m/s^2 along +x (a/g = {:.3}): free-surface slope between the gauges at 0.1 and 0.3 m", a / 9.81);
    while sim.time() < until {
        sim.step().map_err(|b| b.to_string())?;
        for (k, _, eta) in sim.drain_probe_samples() {
            if k == left {
                eta_left = eta;
            } else if k == right {
                eta_right = eta;
            }
        }
        if sim.time() >= next {
            let fluid = sim.particle_rows().into_iter().filter(|r| r.role == Role::Fluid).count();
            println!("t = {:.2} s: slope {:+.3} ({fluid} fluid particles)", sim.time(), (eta_right - eta_left) / 0.2);
            next += 0.1;
        }
    }
    Ok(())
}
