//! Checkpoints: the whole state of a run in one file, from which it continues bit for bit.
//!
//! A step depends only on the particles' positions and velocities (in the world's iteration
//! order, which a scene's build fixes), the clock (time, next `dt`, step count) and the probes'
//! schedule; everything else (the cell-sorted table, the pair list, `n`, `P`) is rebuilt from
//! them at the start of every step. A checkpoint stores those exactly (f64 bits, little endian)
//! with the scene's text, so that it is all `mrmps resume` needs:
//!
//! ```text
//! "MRMPSCK1"  u32 version (5)  u64 len + scene RON (UTF-8)
//! f64 time  f64 dt  u64 step  f64 probes.next_due  u64 channels, u64 next_profile each
//! u64 particles, then per particle: f64 x, y, u, v, p, n; u8 free_surface, level, role
//! scenes with per-level time steps only, per particle: f64 grad_p x, y; correction xx, xy, yx, yy
//! scenes with DensityModel::Continuity only (version 4), per particle: f64 rho
//! scenes with Binning::WhenSkinSpent only (version 5), per particle: f64 binned x, y
//! u64 CRC-64/XZ of every byte before it
//! ```
//!
//! Pressure, `n` and the free-surface flag are stored too, so that the outputs of a resumed run
//! at its first frame equal those of the uninterrupted one. With per-level time steps
//! (version 3) a coarse particle's next steps also use its held pressure gradient and
//! correction matrix ([`crate::components::HeldTerms`]), and its `n` and `P`, which a step
//! does not rebuild for it: they are stored as well. With the continuity density (version 4)
//! each particle's density ([`crate::components::Density`]) is state of its own, advanced from
//! step to step, and is stored. With the binning only when the skin is spent (version 5) the
//! order of the pair sums depends on where each particle was last binned (the table keeps its
//! slots from step to step): those positions are stored, and the resumed run's first binning
//! sorts the particles at them.
//!
//! The checksum (version 2) makes a damaged file fail to resume instead of continuing from an
//! altered state: a CRC detects every change of one byte, and every burst of up to 64 bits, for
//! certain, and other damage with probability `1 - 2^-64`. Version 1 files (no checksum) are
//! still read.

use crate::Simulation;
use crate::components::{Density, HeldTerms, Level, Position, Role, Velocity};
use crate::params::SimClock;
use crate::probes::Probes;
use crate::scene::{Binning, DensityModel, Scene, TimeStepping};
use glam::{DMat2, DVec2};

const MAGIC: &[u8; 8] = b"MRMPSCK1";
const VERSION: u32 = 5;

/// CRC-64/XZ (ECMA-182 polynomial, reflected, as `xz` uses): table of the byte-wise update.
const CRC64_TABLE: [u64; 256] = {
    let mut table = [0u64; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u64;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 == 1 { (c >> 1) ^ 0xC96C_5795_D787_0F42 } else { c >> 1 };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// The tables of the update by eight bytes at a time ("slicing by 8"): `CRC64_SLICES[k][b]` is
/// the byte-wise table's update of byte `b` followed by `k` zero bytes, so that eight table
/// look-ups, independent of each other, advance the CRC by a word.
const CRC64_SLICES: [[u64; 256]; 8] = {
    let mut t = [[0u64; 256]; 8];
    t[0] = CRC64_TABLE;
    let mut k = 1;
    while k < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ CRC64_TABLE[(prev & 0xFF) as usize];
            i += 1;
        }
        k += 1;
    }
    t
};

/// CRC-64/XZ of `bytes` (check value of `b"123456789"`: `0x995DC9BBDF1939FA`): eight bytes at a
/// time, then the rest byte by byte, the same value as the byte-wise update alone (which is a
/// chain of dependent look-ups: about a millisecond for the paper dam break's 751 kB, which a
/// run checksums at every in-memory snapshot, every 200 steps).
fn crc64(bytes: &[u8]) -> u64 {
    let mut c = !0u64;
    let mut words = bytes.chunks_exact(8);
    let t = &CRC64_SLICES;
    for w in &mut words {
        let x = c ^ u64::from_le_bytes(w.try_into().unwrap());
        c = t[7][(x & 0xFF) as usize]
            ^ t[6][((x >> 8) & 0xFF) as usize]
            ^ t[5][((x >> 16) & 0xFF) as usize]
            ^ t[4][((x >> 24) & 0xFF) as usize]
            ^ t[3][((x >> 32) & 0xFF) as usize]
            ^ t[2][((x >> 40) & 0xFF) as usize]
            ^ t[1][((x >> 48) & 0xFF) as usize]
            ^ t[0][(x >> 56) as usize];
    }
    for &b in words.remainder() {
        c = CRC64_TABLE[((c ^ b as u64) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.bytes.len()).ok_or("checkpoint is truncated")?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
}

impl Simulation {
    /// The run's state as checkpoint bytes; `scene_ron` is the scene's text (stored with it).
    pub fn checkpoint(&mut self, scene_ron: &str) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + scene_ron.len() + self.counts().total() * 51);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(scene_ron.len() as u64).to_le_bytes());
        out.extend_from_slice(scene_ron.as_bytes());
        let clock = *self.world().resource::<SimClock>();
        for v in [clock.time, clock.dt] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&clock.step.to_le_bytes());
        let probes = self.world().resource::<Probes>();
        out.extend_from_slice(&probes.next_due.to_le_bytes());
        out.extend_from_slice(&(probes.channels.len() as u64).to_le_bytes());
        for ch in &probes.channels {
            out.extend_from_slice(&(ch.next_profile as u64).to_le_bytes());
        }
        // The particles, one 51-byte record each, in the query order that `resume` writes
        // them back in (as the held terms and densities below): the state from the
        // components, the last step's pressure, number density and flag from the table.
        let count_at = out.len();
        out.extend_from_slice(&0u64.to_le_bytes());
        let mut count = 0u64;
        for row in self.particle_rows() {
            let mut record = [0u8; 51];
            let (x, u) = (row.position, row.velocity);
            for (k, v) in [x.x, x.y, u.x, u.y, row.pressure, row.number_density].into_iter().enumerate() {
                record[8 * k..8 * k + 8].copy_from_slice(&v.to_le_bytes());
            }
            record[48..].copy_from_slice(&[u8::from(row.free_surface), row.level, row.role.code()]);
            out.extend_from_slice(&record);
            count += 1;
        }
        out[count_at..count_at + 8].copy_from_slice(&count.to_le_bytes());
        let world = self.world_mut();
        for h in world.query::<&HeldTerms>().iter(world) {
            let c = h.correction;
            for v in [h.grad_p.x, h.grad_p.y, c.x_axis.x, c.x_axis.y, c.y_axis.x, c.y_axis.y] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        for d in world.query::<&Density>().iter(world) {
            out.extend_from_slice(&d.0.to_le_bytes());
        }
        if world.resource::<crate::params::MpsParams>().binning == Binning::WhenSkinSpent {
            // Where each particle of the query was binned (its slot's), or where it is if the
            // table is not the query's (a binning then happens at the next step anyway).
            let positions: Vec<DVec2> = world.query::<&Position>().iter(world).map(|x| x.0).collect();
            let t = world.resource::<crate::neighbours::ParticleTable>();
            let binned = t.slot_of_query.len() == positions.len() && t.binned_at.len() == t.len();
            for (q, x) in positions.iter().enumerate() {
                let b = if binned { t.binned_at[t.slot_of_query[q] as usize] } else { *x };
                out.extend_from_slice(&b.x.to_le_bytes());
                out.extend_from_slice(&b.y.to_le_bytes());
            }
        }
        let sum = crc64(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// A simulation continued from checkpoint bytes, with its scene and the scene's text. Fails
    /// with a one-line reason on a file that is not a checkpoint, is damaged (its checksum does
    /// not match), is truncated, or does not match its scene.
    pub fn resume(bytes: &[u8], threads: usize) -> Result<(Scene, String, Simulation), String> {
        Simulation::resume_with_plugins(bytes, threads, &[])
    }

    /// [`Simulation::resume`] for a scene that uses plugins: `registry` the plugins the program
    /// has (the scene's `plugins` block names those to apply, as [`Simulation::with_plugins`]
    /// does), so that the resumed run has the same systems as the one checkpointed.
    pub fn resume_with_plugins(bytes: &[u8], threads: usize, registry: &[&dyn crate::plugin::Plugin]) -> Result<(Scene, String, Simulation), String> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(8).ok() != Some(MAGIC.as_slice()) {
            return Err("not an mrmps checkpoint".into());
        }
        let version = r.u32()?;
        if !(1..=VERSION).contains(&version) {
            return Err(format!("checkpoint version {version}, this mrmps reads versions 1 to {VERSION}"));
        }
        // Versions 2 and 3 end with the checksum of everything before it: checked before any
        // field is read, so that no damaged value is ever used.
        let bytes = if version >= 2 {
            let Some(body_len) = bytes.len().checked_sub(8).filter(|&l| l >= r.at) else {
                return Err("checkpoint is truncated".into());
            };
            let (body, sum) = bytes.split_at(body_len);
            if crc64(body) != u64::from_le_bytes(sum.try_into().unwrap()) {
                return Err("checkpoint is damaged or truncated: its checksum does not match its contents".into());
            }
            body
        } else {
            bytes
        };
        let mut r = Reader { bytes, at: r.at };
        let len = r.u64()? as usize;
        let text = std::str::from_utf8(r.take(len)?).map_err(|_| "checkpoint scene is not UTF-8")?.to_string();
        let scene = Scene::from_ron(&text).map_err(|e| format!("checkpoint scene: {e}"))?;
        scene.validate().map_err(|e| format!("checkpoint scene: {e}"))?;
        let (time, dt, step) = (r.f64()?, r.f64()?, r.u64()?);
        let next_due = r.f64()?;
        let channels = r.u64()? as usize;
        let mut next_profile = Vec::with_capacity(channels.min(1024));
        for _ in 0..channels {
            next_profile.push(r.u64()? as usize);
        }
        let n = r.u64()? as usize;
        let mut sim = Simulation::with_plugins(&scene, threads, registry)?;
        if n != sim.counts().total() || channels != sim.probes().channels.len() {
            return Err(format!(
                "checkpoint holds {n} particles and {channels} probes, its scene builds {} and {}",
                sim.counts().total(),
                sim.probes().channels.len()
            ));
        }
        let mut state = Vec::with_capacity(n);
        for _ in 0..n {
            let v: Vec<f64> = (0..6).map(|_| r.f64()).collect::<Result<_, _>>()?;
            let (fs, level, role) = (r.u8()?, r.u8()?, r.u8()?);
            state.push((v, fs != 0, level, role));
        }
        let per_level = scene.numerics.time_stepping == TimeStepping::PerLevel && !scene.levels.is_empty();
        let mut held = Vec::new();
        if per_level {
            if version < 3 {
                return Err(format!("checkpoint version {version} cannot hold per-level time steps"));
            }
            for _ in 0..n {
                let v: Vec<f64> = (0..6).map(|_| r.f64()).collect::<Result<_, _>>()?;
                // The number density, pressure and flag of the last evaluation: a held
                // particle's are its record's (what the table held for it at the checkpoint).
                let (rec, fs, ..) = &state[held.len()];
                held.push(HeldTerms {
                    grad_p: DVec2::new(v[0], v[1]),
                    correction: DMat2::from_cols(DVec2::new(v[2], v[3]), DVec2::new(v[4], v[5])),
                    n: rec[5],
                    p: rec[4],
                    free_surface: *fs,
                });
            }
        }
        let mut density = Vec::new();
        if matches!(scene.numerics.density, DensityModel::Continuity { .. }) {
            if version < 4 {
                return Err(format!("checkpoint version {version} cannot hold the continuity density"));
            }
            for _ in 0..n {
                density.push(r.f64()?);
            }
        }
        let mut binned_at = Vec::new();
        if scene.numerics.binning == Binning::WhenSkinSpent {
            if version < 5 {
                return Err(format!("checkpoint version {version} cannot hold the binning positions of `binning: WhenSkinSpent`"));
            }
            for _ in 0..n {
                binned_at.push(DVec2::new(r.f64()?, r.f64()?));
            }
        }
        if r.at != bytes.len() {
            return Err("checkpoint has trailing bytes".into());
        }
        let world = sim.world_mut();
        let mut q = world.query::<(bevy_ecs::entity::Entity, &mut Position, &mut Velocity, &Level, &Role)>();
        let mut entities = Vec::with_capacity(n);
        let mut results = Vec::with_capacity(n);
        for ((e, mut x, mut u, l, ro), (v, fs, level, role)) in q.iter_mut(world).zip(state) {
            if l.0 != level || ro.code() != role {
                return Err("checkpoint does not match its scene (particle levels or roles differ)".into());
            }
            x.0 = DVec2::new(v[0], v[1]);
            u.0 = DVec2::new(v[2], v[3]);
            entities.push(e);
            results.push((v[5], v[4], fs));
        }
        // The last step's number density, pressure and flag, where `particle_rows` reads them
        // (the table, binned at the scene's start: the same particles in the same order).
        world.resource_mut::<crate::neighbours::ParticleTable>().set_results_in_query_order(&entities, &results);
        for (mut h, v) in world.query::<&mut HeldTerms>().iter_mut(world).zip(held) {
            *h = v;
        }
        for (mut d, v) in world.query::<&mut Density>().iter_mut(world).zip(density) {
            d.0 = v;
        }
        if !binned_at.is_empty() {
            world.resource_mut::<crate::neighbours::SortScratch>().resumed_binned_at = Some(binned_at);
        }
        *world.resource_mut::<SimClock>() = SimClock { time, dt, step };
        let mut probes = world.resource_mut::<Probes>();
        probes.next_due = next_due;
        for (ch, k) in probes.channels.iter_mut().zip(next_profile) {
            ch.pending.clear();
            ch.profiles.clear();
            ch.next_profile = k;
        }
        Ok((scene, text, sim))
    }

    /// The state at step `step` rebuilt from an earlier checkpoint by stepping it forward (the
    /// stepping is deterministic, so this is bit for bit the state the run had then). Used to
    /// save the last good step of a run that stopped, from a snapshot kept in memory. The probe
    /// samples of the replayed steps are dropped: the run had taken them already.
    pub fn replay(bytes: &[u8], threads: usize, step: u64) -> Result<Simulation, String> {
        Simulation::replay_with_plugins(bytes, threads, step, &[])
    }

    /// [`Simulation::replay`] with the plugins of `registry` that the snapshot's scene names.
    pub fn replay_with_plugins(bytes: &[u8], threads: usize, step: u64, registry: &[&dyn crate::plugin::Plugin]) -> Result<Simulation, String> {
        let (_, _, mut sim) = Simulation::resume_with_plugins(bytes, threads, registry)?;
        if sim.steps() > step {
            return Err(format!("the snapshot is at step {}, after step {step}", sim.steps()));
        }
        while sim.steps() < step {
            sim.step().map_err(|b| format!("replay stopped before step {step}: {b}"))?;
        }
        sim.drain_probe_samples();
        sim.drain_profiles();
        Ok(sim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests_support::SMALL;

    /// `bytes` relabelled as a file of `version`, with its checksum made again.
    fn as_version(bytes: &[u8], version: u32) -> Vec<u8> {
        let mut b = bytes[..bytes.len() - 8].to_vec();
        b[8..12].copy_from_slice(&version.to_le_bytes());
        let sum = crc64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// The checkpoint of the SMALL scene after one step.
    fn small_checkpoint() -> Vec<u8> {
        let mut sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 1).unwrap();
        sim.step().unwrap();
        sim.checkpoint(SMALL)
    }

    #[test]
    fn bad_checkpoints_are_refused_with_a_reason() {
        assert_eq!(Simulation::resume(b"hello", 1).err().unwrap(), "not an mrmps checkpoint");
        let mut sim = Simulation::new(&Scene::from_ron(crate::scene::tests_support::SMALL).unwrap(), 1).unwrap();
        let bytes = sim.checkpoint(crate::scene::tests_support::SMALL);
        assert!(Simulation::resume(&bytes[..bytes.len() - 3], 1).err().unwrap().contains("truncated"));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(Simulation::resume(&longer, 1).err().unwrap().contains("checksum"));
        assert!(Simulation::resume(&bytes, 1).is_ok());
    }

    #[test]
    fn crc64_is_the_xz_checksum() {
        // The standard check value of CRC-64/XZ.
        assert_eq!(crc64(b"123456789"), 0x995D_C9BB_DF19_39FA);
        assert_eq!(crc64(b""), 0);
        // The eight-byte update gives the byte-wise update's value at every length (whole
        // words, a remainder, both) and for any contents.
        let bytewise = |bytes: &[u8]| !bytes.iter().fold(!0u64, |c, &b| CRC64_TABLE[((c ^ b as u64) & 0xFF) as usize] ^ (c >> 8));
        let data: Vec<u8> = (0u64..200).map(|k| (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 56) as u8).collect();
        for len in 0..data.len() {
            assert_eq!(crc64(&data[..len]), bytewise(&data[..len]), "{len} bytes");
        }
    }

    #[test]
    fn a_changed_byte_anywhere_is_refused() {
        // Every byte of the file, changed in one bit or replaced outright, is caught: by the
        // magic or the version where it lands there, by the checksum everywhere else (a CRC
        // detects any change confined to 64 consecutive bits).
        let bytes = small_checkpoint();
        let mut refused = 0;
        for at in (0..bytes.len()).step_by(bytes.len() / 97) {
            for change in [0x01u8, 0x80, 0xFF] {
                let mut bad = bytes.clone();
                bad[at] ^= change;
                let e = Simulation::resume(&bad, 1).err().unwrap_or_else(|| panic!("byte {at} ^ {change:#x} accepted"));
                assert!(e.contains("checksum") || e.contains("not an mrmps") || e.contains("version"), "byte {at}: {e}");
                refused += 1;
            }
        }
        assert!(refused > 250);
    }

    #[test]
    fn version_1_files_without_a_checksum_are_still_read() {
        let v2 = small_checkpoint();
        let mut v1 = v2[..v2.len() - 8].to_vec();
        v1[8..12].copy_from_slice(&1u32.to_le_bytes());
        let (_, _, mut resumed) = Simulation::resume(&v1, 1).unwrap();
        assert_eq!(resumed.checkpoint(SMALL), v2);
    }

    #[test]
    fn version_2_to_4_files_are_still_read() {
        // Versions 3, 4 and 5 add the held terms of per-level time steps, the continuity
        // density and the binning positions only; for other scenes an older file is the same
        // bytes with its own version number and checksum.
        let now = small_checkpoint();
        for version in [2u32, 3, 4] {
            let old = as_version(&now, version);
            let (_, _, mut resumed) = Simulation::resume(&old, 1).unwrap();
            assert_eq!(resumed.checkpoint(SMALL), now);
        }
    }

    #[test]
    fn a_run_that_bins_when_the_skin_is_spent_resumes_bit_for_bit() {
        // The table keeps its slots over several steps, so the order of the pair sums depends
        // on where each particle was binned: a resumed run that binned afresh would sum in
        // another order (once particles have left the cells they were binned in) and differ
        // in the last bits. Checkpoints at several points of the collapse, each resumed.
        let text = SMALL.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, binning: WhenSkinSpent,");
        let scene = Scene::from_ron(&text).unwrap();
        let mut run = Simulation::new(&scene, 2).unwrap();
        let (mut bytes, mut kept) = (Vec::new(), 0);
        for checkpoint_at in [40, 70, 100, 130] {
            while run.steps() < checkpoint_at {
                run.step().unwrap();
            }
            let builds = run.world().resource::<crate::neighbours::CellGrid>().builds;
            bytes = run.checkpoint(&text);
            let (_, _, mut resumed) = Simulation::resume(&bytes, 1).unwrap();
            let mut rerun = Simulation::resume(&bytes, 2).unwrap().2;
            for _ in 0..20 {
                rerun.step().unwrap();
                resumed.step().unwrap();
            }
            assert_eq!(resumed.checkpoint(&text), rerun.checkpoint(&text), "resumed at step {checkpoint_at}");
            // The run itself, uninterrupted, the same.
            for _ in 0..20 {
                run.step().unwrap();
            }
            assert_eq!(resumed.checkpoint(&text), run.checkpoint(&text), "resumed at step {checkpoint_at}");
            kept += 20 - (run.world().resource::<crate::neighbours::CellGrid>().builds - builds);
        }
        // The bins were kept over some of these steps (else this tests nothing new).
        assert!(kept > 20, "the bins kept in {kept} of 80 steps");
        let v4 = as_version(&bytes, 4);
        assert!(Simulation::resume(&v4, 1).err().unwrap().contains("binning positions"));
    }

    #[test]
    fn a_continuity_run_resumes_bit_for_bit() {
        // The density is state of its own: a resumed run that lost it would restart from the
        // hydrostatic start and differ.
        let text = SMALL.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, density: Continuity(diffusion: 0.1),");
        let scene = Scene::from_ron(&text).unwrap();
        let mut run = Simulation::new(&scene, 2).unwrap();
        for _ in 0..20 {
            run.step().unwrap();
        }
        let bytes = run.checkpoint(&text);
        let (_, _, mut resumed) = Simulation::resume(&bytes, 1).unwrap();
        for _ in 0..20 {
            run.step().unwrap();
            resumed.step().unwrap();
        }
        assert_eq!(resumed.checkpoint(&text), run.checkpoint(&text));
        let v3 = as_version(&bytes, 3);
        assert!(Simulation::resume(&v3, 1).err().unwrap().contains("continuity density"));
    }

    #[test]
    fn a_replay_reaches_the_state_of_the_run_bit_for_bit() {
        let scene = Scene::from_ron(crate::scene::tests_support::SMALL).unwrap();
        let mut run = Simulation::new(&scene, 2).unwrap();
        run.step().unwrap();
        let snapshot = run.checkpoint(crate::scene::tests_support::SMALL);
        for _ in 0..4 {
            run.step().unwrap();
        }
        let mut replayed = Simulation::replay(&snapshot, 1, 5).unwrap();
        assert_eq!(replayed.steps(), 5);
        assert_eq!(replayed.checkpoint(""), run.checkpoint(""));
        assert!(Simulation::replay(&snapshot, 1, 0).err().unwrap().contains("after step 0"));
    }
}
