//! How far the fluid of one level has moved off its square lattice (a debugging aid):
//! `lattice_gain SCENE TIME LEVEL`. For each row of that level's fluid particles (those with
//! 0.2 W < x < 0.8 W, W the tank's width, away from the side walls) it prints the gain of the
//! gradient operator on a linear field, taken over that level's fluid neighbours at its own
//! scale, `(d/n0) sum_j (r_ij (x) r_ij)/r_ij^2 w_ij` (vertical `yy`, horizontal `xx`; both 1 on
//! the square lattice), the mean gap to the next row in spacings, and the mean horizontal offset
//! of the row from its lattice columns in spacings (0 on the lattice, +-0.5 for rows staggered
//! by half a spacing). Rows next to the bottom, the surface or another level read low by
//! construction (their other neighbours are left out).
use mrmps_engine::Simulation;
use mrmps_engine::components::Role;
use mrmps_engine::kernel::weight;
use mrmps_engine::neighbours::ParticleTable;

pub fn main(args: &[String]) {
    if args.len() != 4 {
        eprintln!("usage: lattice_gain SCENE TIME LEVEL");
        std::process::exit(2);
    }
    let scene = super::scene(&args[1]);
    let until: f64 = args[2].parse().expect("TIME in seconds");
    let level: u8 = args[3].parse().expect("LEVEL, 0 for the finest");
    let mut sim = Simulation::new(&scene, 2).unwrap_or_else(|e| panic!("{e}"));
    while sim.time() < until - 1e-12 {
        if let Err(b) = sim.step() {
            println!("{b}");
            break;
        }
    }
    let p = sim.params();
    let s = p.spacing(level);
    let re = p.re / p.l0 * s;
    let n0 = p.n0;
    let width = scene.tank.width_m;
    let t = sim.world().resource::<ParticleTable>();
    let fluid: Vec<_> = (0..t.len()).filter(|&i| t.role[i] == Role::Fluid && t.level[i] == level).map(|i| t.pos[i]).collect();
    let mut rows: std::collections::BTreeMap<i64, Vec<(f64, f64, f64, f64)>> = Default::default();
    for &x in &fluid {
        if x.x < 0.2 * width || x.x > 0.8 * width {
            continue;
        }
        let (mut yy, mut xx) = (0.0, 0.0);
        for &y in &fluid {
            let r = y - x;
            let d = r.length();
            if d > 0.0 && d < re {
                let w = weight(d, re);
                yy += r.y * r.y / (d * d) * w;
                xx += r.x * r.x / (d * d) * w;
            }
        }
        let row = (x.y / s - 0.5).round() as i64;
        let column = x.x / s - 0.5;
        rows.entry(row).or_default().push((2.0 * yy / n0, 2.0 * xx / n0, column - column.round(), x.y));
    }
    let mean = |v: &[(f64, f64, f64, f64)], f: fn(&(f64, f64, f64, f64)) -> f64| v.iter().map(f).sum::<f64>() / v.len() as f64;
    let heights: Vec<(i64, f64)> = rows.iter().map(|(k, v)| (*k, mean(v, |e| e.3))).collect();
    println!("level {level} at t = {:.3} s: row, particles, gain yy, gain xx, gap to the next row / s, offset from the columns / s", sim.time());
    for (k, (row, v)) in rows.iter().enumerate() {
        let gap = heights.get(k + 1).filter(|(r, _)| *r == row + 1).map(|(_, y)| (y - heights[k].1) / s);
        println!(
            "{row:>4} {:>4} {:.4} {:.4} {} {:+.3}",
            v.len(),
            mean(v, |e| e.0),
            mean(v, |e| e.1),
            gap.map_or("  -  ".into(), |g| format!("{g:.3}")),
            mean(v, |e| e.2)
        );
    }
}
