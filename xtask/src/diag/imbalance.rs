//! Imposes the hydrostatic pressure on a scene's initial state and prints the largest
//! imbalance |-grad P / rho + g| / g per level near each height band (a debugging aid).
use bevy_ecs::system::RunSystemOnce;
use mrmps_engine::{Simulation, neighbours::ParticleTable, systems::multi_resolution::pressure_gradient_mr};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let depth = scene.fluid_top_m();
    let mut sim = Simulation::new(&scene, 1).unwrap();
    let p = sim.params();
    let w = sim.world_mut();
    {
        let mut t = w.resource_mut::<ParticleTable>();
        let t = &mut *t;
        for (pr, x) in t.p.iter_mut().zip(&t.pos) {
            *pr = (p.rho0 * 9.81 * (depth - x.y)).max(0.0);
        }
    }
    if args.get(2).is_some() {
        w.run_system_once(mrmps_engine::systems::multi_resolution::symmetrize_pair_forces).unwrap();
    }
    w.run_system_once(pressure_gradient_mr).unwrap();
    let t = w.resource::<ParticleTable>();
    let mut rows: Vec<(i64, u8, f64, f64, f64)> = Vec::new();
    for i in 0..t.len() {
        if t.role[i] != mrmps_engine::components::Role::Fluid
            || t.pos[i].y > depth - 0.03
            || t.pos[i].x < 0.03
            || t.pos[i].x > scene.tank.width_m - 0.03
        {
            continue;
        }
        let a = -t.grad_p[i] / p.rho0 + p.gravity;
        let band = (t.pos[i].y / 0.005).floor() as i64;
        match rows.iter_mut().find(|r| r.0 == band && r.1 == t.level[i]) {
            Some(r) => {
                r.2 = r.2.max(a.y / 9.81);
                r.3 = r.3.min(a.y / 9.81);
                r.4 = r.4.max(a.x.abs() / 9.81)
            }
            None => rows.push((band, t.level[i], a.y / 9.81, a.y / 9.81, a.x.abs() / 9.81)),
        }
    }
    rows.sort_by_key(|r| (r.0, r.1));
    for r in rows {
        println!("y {:.4} level {}: a_y/g in [{:+.3}, {:+.3}], |a_x|/g <= {:.3}", r.0 as f64 * 0.005, r.1, r.3, r.2, r.4);
    }
}
