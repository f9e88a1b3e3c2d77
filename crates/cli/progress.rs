//! A one-line progress display on a terminal: simulated time, steps, speed and ETA.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Redraws at most every 200 ms, and only when stderr is a terminal.
pub struct Progress {
    enabled: bool,
    start: Instant,
    last: Instant,
    particles: usize,
    until: f64,
}

impl Progress {
    pub fn new(particles: usize, until: f64, wanted: bool) -> Self {
        let now = Instant::now();
        Self { enabled: wanted && std::io::stderr().is_terminal(), start: now, last: now, particles, until }
    }

    pub fn update(&mut self, time: f64, steps: u64) {
        if !self.enabled || self.last.elapsed() < Duration::from_millis(200) {
            return;
        }
        self.last = Instant::now();
        let wall = self.start.elapsed().as_secs_f64();
        let rate = self.particles as f64 * steps as f64 / wall.max(1e-9);
        let frac = (time / self.until).clamp(0.0, 1.0);
        let eta = if frac > 0.0 { wall * (1.0 - frac) / frac } else { f64::NAN };
        let width = 24;
        let filled = (frac * width as f64) as usize;
        eprint!(
            "\r[{}{}] t = {:.4}/{:.4} s  step {}  {:.2} M particle-steps/s  ETA {:.0} s   ",
            "#".repeat(filled),
            " ".repeat(width - filled),
            time,
            self.until,
            steps,
            rate / 1e6,
            eta
        );
        let _ = std::io::stderr().flush();
    }

    pub fn finish(&mut self) {
        if self.enabled {
            eprint!("\r{}\r", " ".repeat(100));
            let _ = std::io::stderr().flush();
        }
    }
}
