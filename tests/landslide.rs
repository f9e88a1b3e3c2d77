//! The submarine landslide (issue 4), short version of `cargo xtask landslide`: the single- and
//! multi-resolution scenes to t = 1.0 s, and a second single-resolution run with c = 20 m/s
//! instead of 18 as the yardstick of how far a profile moves for purely numerical reasons.
//!
//! Bounds, from the full 2.5 s run of `cargo xtask landslide` (docs/validation/landslide.md):
//! there the RMS and the largest difference between the SR and MR profiles are 0.98 and 1.04
//! times those between the two SR runs at 0.5 s, 1.24 and 1.27 times at 1.0 s (and up to 1.9
//! times at 1.5 s, where the MR wave reaching the left wall is weaker). The test asks for at
//! most 2 times at 0.5 and 1.0 s. The strike on the slope (paper: about 0.6 s) came at 0.58 s
//! (SR) and 0.65 s (MR) in the full run, and 0.51-0.62 s over the SR variants; the test asks
//! for 0.45-0.75 s in both.

mod common;

use mrmps_engine::validation::{landslide_run, profile_difference};

#[test]
fn multi_resolution_profiles_stay_within_the_single_resolution_spread() {
    let sr = common::scene("landslide.ron");
    let mr = common::scene("landslide_mr.ron");
    let mut c20 = sr.clone();
    c20.numerics.sound_speed_m_s = 20.0;
    let until = 1.0;
    let [a, b, c] = [&sr, &mr, &c20].map(|s| landslide_run(s, 2, until).unwrap_or_else(|e| panic!("{e}")));
    assert_eq!(a.profiles.len(), 2, "profiles at 0.5 and 1.0 s");
    for k in 0..2 {
        let t = a.profiles[k].0;
        let (rms_mr, max_mr, x_mr) = profile_difference(&a.profiles[k].1, &b.profiles[k].1).unwrap();
        let (rms_sr, max_sr, _) = profile_difference(&a.profiles[k].1, &c.profiles[k].1).unwrap();
        println!(
            "t = {t} s: SR - MR RMS {rms_mr:.4} m, largest {max_mr:.3} m at x = {x_mr:.2} m; SR - SR(c = 20) RMS {rms_sr:.4} m, largest {max_sr:.3} m"
        );
        assert!(rms_mr <= 2.0 * rms_sr, "t = {t}: RMS {rms_mr} > 2 x {rms_sr}");
        assert!(max_mr <= 2.0 * max_sr, "t = {t}: largest {max_mr} > 2 x {max_sr}");
    }
    for (name, r) in [("SR", &a), ("MR", &b)] {
        let strike = r.strike_s.unwrap_or(f64::NAN);
        println!("{name}: water strikes the slope at {strike:.2} s");
        assert!((0.45..=0.75).contains(&strike), "{name}: strike at {strike} s");
    }
}
