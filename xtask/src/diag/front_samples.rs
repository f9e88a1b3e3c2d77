//! How far the dam break's front figures move with round-off: `front_samples SCENE[,...,OTHER]
//! FACTOR N STEP [EveryStep|WhenSkinSpent]`. Run k of N (k = 1..N) is SCENE with its spacing
//! times FACTOR and the sound speed `c + (k - (N + 1) / 2) STEP` written to seven decimals
//! (physically the same run), 2 threads, to `T = 3` as tests/dam_break.rs runs it; one line a
//! run with the RMS of `Z` against Martin & Moyce (`T <= 3`) and the largest `Z`, then the
//! mean, standard deviation, least and largest RMS. With several scenes, the last (OTHER, the
//! single-resolution scene the multi-resolution ones are compared with) is run the same way,
//! and for each of the others the largest `|Z - Z_OTHER|` of each run k against OTHER's run k
//! and of the mean fronts. The binning is the scenes' own unless named.
use crate::validate::{A, G, T_MAX};
use mrmps_engine::scene::Scene;
use mrmps_engine::validation::{
    first_probe_series, front_dimensionless, largest_front_distance, mean_series, read_xy_csv, rms_against, round_off_sound_speeds,
};

pub fn main(args: &[String]) {
    let factor: f64 = args[2].parse().unwrap();
    let n: usize = args[3].parse().unwrap();
    let step: f64 = args[4].parse().unwrap();
    let binning = super::binning(args.get(5));
    let data = read_xy_csv(&std::fs::read_to_string("assets/martin_moyce_1952_n2_2_front.csv").unwrap()).unwrap();
    let paths: Vec<&str> = args[1].split(',').collect();
    let fronts: Vec<Vec<Vec<(f64, f64)>>> = paths
        .iter()
        .map(|path| {
            let mut scene = super::scene(path);
            if let Some(b) = binning {
                scene.numerics.binning = b;
            }
            scene.numerics.spacing_m *= factor;
            scene.validate().unwrap();
            samples(&scene, factor, n, step, &data)
        })
        .collect();
    if let Some((b, others)) = fronts.split_last() {
        let dev = |x: &[(f64, f64)], y: &[(f64, f64)]| largest_front_distance(x, y, A);
        for (a, name) in others.iter().zip(&paths) {
            let each: Vec<String> = a.iter().zip(b).map(|(x, y)| format!("{:.3}", dev(x, y))).collect();
            println!("{name}: largest |Z - Z_other| run by run: {}", each.join(" "));
            println!("{name}: largest |Z - Z_other| of the mean fronts: {:.3}", dev(&mean_series(a), &mean_series(b)));
        }
    }
}

/// The N runs of one scene: prints each run's RMS and the summary, returns the fronts.
fn samples(scene: &Scene, factor: f64, n: usize, step: f64, data: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let until = T_MAX / (2.0 * G / A).sqrt() + 0.01;
    let c0 = scene.numerics.sound_speed_m_s;
    println!(
        "{} at {factor} x its spacing, {:?}, {n} sound speeds c0 + (k - {}) {step:e} m/s (c0 = {c0}), to {until:.4} s, 2 threads",
        scene.name,
        scene.numerics.binning,
        (n as f64 + 1.0) / 2.0
    );
    let mut rms_all = Vec::new();
    let mut fronts = Vec::new();
    for c in round_off_sound_speeds(c0, n, step) {
        let mut s = scene.clone();
        s.numerics.sound_speed_m_s = c;
        let run = first_probe_series(&s, 2, until).unwrap_or_else(|e| panic!("{e}"));
        let zt = front_dimensionless(&run.series, A, G);
        let (rms, _) = rms_against(&zt, data, T_MAX).unwrap();
        let z_end = zt.iter().filter(|(t, _)| *t <= T_MAX).map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        println!("  c = {c:.7} m/s: RMS {rms:.4}, largest Z to T = 3 {z_end:.3}, {} steps", run.steps);
        rms_all.push(rms);
        fronts.push(run.series);
    }
    let mean = rms_all.iter().sum::<f64>() / n as f64;
    let sd = (rms_all.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0).max(1.0)).sqrt();
    let (lo, hi) = rms_all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| (a.min(r), b.max(r)));
    println!("RMS over {n} runs: mean {mean:.4}, sd {sd:.4}, least {lo:.4}, largest {hi:.4}");
    fronts
}
