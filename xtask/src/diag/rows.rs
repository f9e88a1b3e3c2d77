//! Prints mean and max |u| of fluid rows by height at a time (a debugging aid):
//! `rows SCENE TIME`.
use mrmps_engine::{Simulation, neighbours::ParticleTable};
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let until: f64 = args[2].parse().unwrap();
    let mut sim = Simulation::new(&scene, 2).unwrap();
    while sim.time() < until {
        if let Err(b) = sim.step() {
            println!("{b}");
            break;
        }
    }
    let p = sim.params();
    let t = sim.world().resource::<ParticleTable>();
    let depth = scene.fluid_top_m();
    // Per (row, level): max |u_x|, max |u_y|, sum of n/n0, count, sum of P / (rho g depth).
    type Row = (f64, f64, f64, usize, f64);
    let mut rows: std::collections::BTreeMap<(i64, u8), Row> = Default::default();
    for i in 0..t.len() {
        if t.role[i] != mrmps_engine::components::Role::Fluid {
            continue;
        }
        let key = ((t.pos[i].y / (0.5 * p.l0)).round() as i64, t.level[i]);
        let e = rows.entry(key).or_insert((0.0, 0.0, 0.0, 0, 0.0));
        e.4 += t.p[i] / (p.rho0 * 9.81 * (depth - t.pos[i].y));
        e.0 = e.0.max(t.vel[i].x.abs());
        e.1 = e.1.max(t.vel[i].y.abs());
        e.2 += t.n[i] / p.n0;
        e.3 += 1;
    }
    for ((y, l), (ux, uy, n, c, pr)) in rows.iter().take(30) {
        println!(
            "y {:.4} level {l}: {c:>3} particles, max|ux| {ux:.4}, max|uy| {uy:.4}, mean n/n0 {:.5}, mean P / rho g h {:.3}",
            *y as f64 * 0.5 * p.l0,
            n / *c as f64,
            pr / *c as f64
        );
    }
}
