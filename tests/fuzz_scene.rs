//! Issue 6: hostile input. Mutated versions of every shipped scene (bytes deleted, duplicated
//! or replaced, tokens and extreme numbers inserted; a fixed-seed generator, so a failure can be
//! replayed) go through the parser and the validator: no panic, and every rejection is one line
//! that names a file position (`line:col`) or a field. A mutated scene that validates and stays
//! small (`Scene::estimated_particles` under 6,000) is also built and its initial state evaluated, so that what the
//! validator lets through cannot crash the engine either. 2,000 cases per scene; each parse is
//! bounded by the input size, so there is no loop to hang in.

mod common;

use mrmps_engine::Simulation;
use mrmps_engine::build;
use mrmps_engine::scene::Scene;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// xorshift64*: small, deterministic, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "//",
    "/*",
    "-",
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "NaN",
    "inf",
    "-inf",
    "999999999999",
    "18446744073709551616",
    "Some(",
    "None",
    "level: 9",
    "spacing_ratio: 1",
    "(0.0, 0.0)",
    "((",
    "\u{feff}",
    "é",
    "\n",
    "true",
];

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut s: Vec<u8> = text.as_bytes().to_vec();
    for _ in 0..1 + rng.below(3) {
        let at = rng.below(s.len() + 1);
        match rng.below(5) {
            0 => {
                let end = (at + 1 + rng.below(40)).min(s.len());
                s.drain(at.min(end)..end);
            }
            1 => {
                let end = (at + 1 + rng.below(60)).min(s.len());
                let piece = s[at.min(end)..end].to_vec();
                let to = rng.below(s.len() + 1);
                s.splice(to..to, piece);
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                s.splice(at..at, t.iter().copied());
            }
            3 => {
                // Replace the digits of a number.
                if let Some(k) = (at..s.len()).find(|&k| s[k].is_ascii_digit()) {
                    let end = (k..s.len()).find(|&e| !(s[e].is_ascii_digit() || s[e] == b'.')).unwrap_or(s.len());
                    let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                    s.splice(k..end, t.iter().copied());
                }
            }
            _ => {
                if at < s.len() {
                    s[at] = (rng.next() & 0x7f) as u8;
                }
            }
        }
    }
    String::from_utf8_lossy(&s).into_owned()
}

#[test]
fn mutated_scenes_never_panic_and_every_rejection_is_one_line_naming_its_place() {
    let names = [
        "dam_break.ron",
        "dam_break_mr.ron",
        "dam_break_mr_walls.ron",
        "still_water.ron",
        "still_water_mr.ron",
        "still_water_3level.ron",
        "landslide.ron",
        "landslide_mr.ron",
    ];
    let (mut rejected, mut accepted, mut built) = (0, 0, 0);
    for (k, name) in names.iter().enumerate() {
        let text = std::fs::read_to_string(common::root().join("scenes").join(name)).unwrap();
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ (k as u64 + 1));
        for case in 0..2000 {
            let m = mutate(&mut rng, &text);
            let outcome = catch_unwind(AssertUnwindSafe(|| Scene::from_ron(&m).and_then(|s| s.validate().map(|()| s))));
            let result = outcome.unwrap_or_else(|_| panic!("{name} case {case}: the parser or validator panicked on:\n{m}"));
            match result {
                Err(e) => {
                    let line = e.to_string();
                    assert!(!line.is_empty() && !line.contains('\n'), "{name} case {case}: not one line: {line:?}");
                    assert!(!e.place.is_empty(), "{name} case {case}: names no place: {line:?}");
                    rejected += 1;
                }
                Ok(s) => {
                    accepted += 1;
                    if s.estimated_particles() < 6_000.0 {
                        let ok = catch_unwind(AssertUnwindSafe(|| {
                            let _ = build::particles(&s);
                            let _ = Simulation::new(&s, 1);
                        }));
                        assert!(ok.is_ok(), "{name} case {case}: a validated scene crashed the engine:\n{m}");
                        built += 1;
                    }
                }
            }
        }
    }
    println!("{rejected} mutated scenes rejected with a one-line message, {accepted} accepted ({built} of them built and evaluated)");
    assert!(rejected > 1000 && accepted > 100, "the mutations should produce both outcomes");
}
