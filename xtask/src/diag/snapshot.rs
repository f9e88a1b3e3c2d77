//! Writes the particles of a scene at given times as CSV (a debugging aid):
//! `snapshot SCENE OUT_PREFIX TIME...` writes `OUT_PREFIX_<time>.csv` with
//! `x_m,y_m,role,level,p_pa,n_over_n0,u_m_s,v_m_s`.
use mrmps_engine::{Simulation, neighbours::ParticleTable};
use std::fmt::Write;
pub fn main(args: &[String]) {
    let scene = super::scene(&args[1]);
    let prefix = &args[2];
    let times: Vec<f64> = args[3..].iter().map(|s| s.parse().unwrap()).collect();
    let mut sim = Simulation::new(&scene, 2).unwrap();
    for t_out in times {
        while sim.time() < t_out - 1e-12 {
            if let Err(b) = sim.step() {
                println!("{b}");
                return;
            }
        }
        let p = sim.params();
        let t = sim.world().resource::<ParticleTable>();
        let mut s = String::from("x_m,y_m,role,level,p_pa,n_over_n0,u_m_s,v_m_s\n");
        for i in 0..t.len() {
            writeln!(
                s,
                "{},{},{},{},{},{},{},{}",
                t.pos[i].x,
                t.pos[i].y,
                t.role[i].name(),
                t.level[i],
                t.p[i],
                t.n[i] / p.n0,
                t.vel[i].x,
                t.vel[i].y
            )
            .unwrap();
        }
        std::fs::write(format!("{prefix}_{t_out}.csv"), s).unwrap();
        let st = sim.stats();
        println!("t = {:.3}: max speed {:.3}, n/n0 [{:.3}, {:.3}]", sim.time(), st.max_speed, st.min_n_ratio, st.max_n_ratio);
    }
}
