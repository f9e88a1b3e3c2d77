//! Neighbour search: a dense, cell-sorted copy of the particles and a uniform cell grid.
//!
//! Stage 1 of the step ([`bin_particles`]) copies every particle's state from its components
//! into [`ParticleTable`], sorted by grid cell (a counting sort, O(N)), so that the pair loops
//! read contiguous memory and neighbours of a particle are near it in the arrays. The grid's
//! cells are `re (1 + SKIN) / 2` wide and a particle's neighbours are looked for in the 5 x 5
//! cells around its own (31 % fewer candidates than 3 x 3 cells of the full radius). Every pair
//! loop checks distances with the particles' current positions, so a pair closer than `re` is
//! found as long as no particle is more than `SKIN re / 2` from where it was binned (its
//! position then, or with [`Binning::WhenSkinSpent`] a point ahead of it, [`Lead`]).
//! [`guard_skin`] checks that after the prediction moves the particles and bins again if it
//! was exceeded (with the Courant and Mach limits of the paper's cases a step moves a particle
//! by ~0.025 re, so it never is).
//!
//! Stage 3 ([`crate::systems::number_density`]) fills [`PairList`], the neighbours within
//! `re` of every non-ghost particle with their weights, which the later terms of the same step
//! reuse (positions do not change between number density and pressure gradient).
//!
//! Files: this one is the binning (one stable counting sort, used by [`bin_particles`] and by
//! the re-sort of [`guard_skin`]); `table.rs` the [`ParticleTable`]; `grid.rs` the
//! [`CellGrid`] and its scans; `pairs.rs` the [`PairList`].

use crate::components::{Level, Position, Role, Velocity};
use crate::params::{Domain, MpsParams};
use crate::scene::Binning;
use bevy_ecs::change_detection::ContiguousRef;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

mod grid;
mod pairs;
mod table;

pub use grid::*;
pub use pairs::*;
pub use table::*;

/// Extra cell width beyond `re`, as a fraction of `re`.
pub const SKIN: f64 = 0.1;

/// Particles per block of the parallel pair loops.
pub const BLOCK: usize = 256;

/// Most slots per task of the binning's parallel passes (a large scene is split into runs of
/// this many), and the size above which the table is filled by a parallel gather on more than
/// two threads.
pub const BINNING_RUN: usize = 1 << 15;

/// Fewest slots per task of the fit's passes: below twice this a scene is one task.
pub const BINNING_MIN_RUN: usize = 1 << 12;

/// Slots per task of the plain passes over the table (a loop of a few flops a slot, bound by
/// memory: the pressure correction, the diagnostics' walk, the moves since binning, the
/// write-back's floor): few enough tasks that their overhead is small against the work, and
/// the paper dam break's 14,738 slots in four. Each pass's own measurement is where it is used.
pub const PASS_RUN: usize = 1 << 12;

/// Slots per task of the fit's passes for `n` slots on the current pool: one run per thread,
/// within [`BINNING_MIN_RUN`] and [`BINNING_RUN`] (one run on one thread). The paper dam break
/// (14,738 slots) is two runs on two threads: its fit 92-94 -> 54-58 us a binning (issue 17,
/// docs/method-choices.md). Only the tasks change with it, not the result.
pub fn binning_run(n: usize) -> usize {
    match rayon::current_num_threads() {
        0 | 1 => n.max(1),
        threads => n.div_ceil(threads).clamp(BINNING_MIN_RUN, BINNING_RUN),
    }
}

/// The one counting sort of the binning, stable: from the cell `keys[k]` of each entry (of
/// `cells` cells) fills `cell_start` (the first sorted position of each cell, and the total at
/// the end) and `sorted_at[k]`, entry `k`'s sorted position. Entries keep their relative order
/// within a cell, so the result depends only on the keys and their order (deterministic
/// whatever the thread count).
fn counting_sort(keys: &[u32], cells: usize, cell_start: &mut Vec<u32>, sorted_at: &mut Vec<u32>) {
    cell_start.clear();
    cell_start.resize(cells + 1, 0);
    // The counts and sums below are at most `keys.len()`, a table's slot count, which fits a
    // `u32` (slots are `u32` everywhere): wrapping arithmetic in the sort's three loops, not
    // the checked form that the crate's release build gives `+=` and `-=`.
    for &k in keys {
        let c = &mut cell_start[k as usize];
        *c = c.wrapping_add(1);
    }
    // Each cell's end (the running sum in a register: `cell_start[c + 1] += cell_start[c]`
    // waits on the store of the element before at each cell, most of the sort's time over
    // tens of thousands of cells: 150 -> 60 us a sort of the paper dam break, 1 thread).
    // Eight cells at a time, and a run of eight empty cells (most of the window: the paper dam
    // break's water and walls fill a quarter of its 43,808 cells) as one test and one fill.
    let mut run = 0u32;
    let (eights, rest) = cell_start[..cells].as_chunks_mut::<8>();
    for e in eights {
        if e.iter().fold(0, |a, c| a | c) == 0 {
            *e = [run; 8];
        } else {
            for c in e {
                run = run.wrapping_add(*c);
                *c = run;
            }
        }
    }
    for c in rest {
        run = run.wrapping_add(*c);
        *c = run;
    }
    cell_start[cells] = run;
    // The entries from the last, each to the end of its cell, which moves back by one: the
    // last of a cell goes last (stable), and each cell's end ends at its start. (No second
    // array of a cell count's size to copy the starts into and count up.)
    sorted_at.clear();
    sorted_at.resize(keys.len(), 0);
    for (at, &k) in sorted_at.iter_mut().zip(keys).rev() {
        let end = &mut cell_start[k as usize];
        *end = end.wrapping_sub(1);
        *at = *end;
    }
}

/// Sorts `table` in place by the grid cell of each slot's current position and rebuilds the
/// grid's cell ranges, with the sort's buffers in `scratch`. Within a cell the slots go in
/// query order, as in [`bin_particles`]: the table is then the one a binning at these
/// positions would give, whatever order it was in before.
fn sort_by_cell(table: &mut ParticleTable, grid: &mut CellGrid, scratch: &mut SortScratch) {
    let n = table.len();
    // The positions and levels in query order (the sort's entries), then their new slots.
    let by_query = |k: usize| table.slot_of_query[k] as usize;
    let level: Vec<u8> = (0..n).map(|k| table.level[by_query(k)]).collect();
    let pos: Vec<DVec2> = (0..n).map(|k| table.pos[by_query(k)]).collect();
    grid.fit(&level, &pos, &|l: &u8| *l, &|x: &DVec2| *x, &mut scratch.key, &mut scratch.coords);
    counting_sort(&scratch.key, grid.cells(), &mut grid.cell_start, &mut scratch.order);
    // `order[new] = old`, to gather each array in the new order; each new slot's cell is its
    // entry's key.
    let mut order = vec![0u32; n];
    for (k, &new) in scratch.order.iter().enumerate() {
        order[new as usize] = table.slot_of_query[k];
        table.cell[new as usize] = scratch.key[k];
    }
    permute(&mut table.entity, &order);
    permute(&mut table.role, &order);
    permute(&mut table.level, &order);
    permute(&mut table.pos, &order);
    permute(&mut table.vel, &order);
    if !table.rho.is_empty() {
        permute(&mut table.rho, &order);
    }
    table.slot_of_query.clone_from(&scratch.order);
    table.binned_at.clone_from(&table.pos);
    grid.builds += 1;
    if grid.levels.len() > 1 {
        grid.build_counts();
    }
}

fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    let sorted: Vec<T> = order.iter().map(|&k| v[k as usize]).collect();
    *v = sorted;
}

/// Scratch buffers of the binning (component-query order).
#[derive(Resource, Default)]
pub struct SortScratch {
    /// Sorted position of each entry (`counting_sort`); after a binning, the table's previous
    /// query-to-slot map (swapped out), which the next sort overwrites.
    order: Vec<u32>,
    /// Lattice cell of each entry (`CellGrid::fit`).
    coords: Vec<(u32, u32)>,
    /// Entry of each sorted position (the inverse of `order`).
    entry_of: Vec<u32>,
    key: Vec<u32>,
    /// Rows of each ECS table of the query at the last binning ([`refresh_in_place`]).
    rows_per_table: Vec<usize>,
    /// Where a resumed run's particles were binned (query order, from its checkpoint): the
    /// next binning sorts them at these positions, so that the table is the one the
    /// interrupted run had ([`Binning::WhenSkinSpent`]).
    pub(crate) resumed_binned_at: Option<Vec<DVec2>>,
    /// The particles' columns copied out of the ECS, only when they are stored in more than
    /// one table (else the binning reads the table's own slices).
    copy: ColumnCopy,
    /// Where each entry is binned when that is ahead of its position ([`Lead`]; query order).
    lead_at: Vec<DVec2>,
}

/// What the binning reads of each particle, with the change ticks.
type BinnedComponents = (Entity, Ref<'static, Position>, Ref<'static, Velocity>, Ref<'static, Role>, Ref<'static, Level>);

/// One ECS table's columns as plain slices.
type Rows<'a> = (&'a [Entity], &'a [Position], &'a [Velocity], &'a [Role], &'a [Level]);

/// One ECS table's columns as the binning's query gives them, with their change ticks.
type QueryColumns<'w> = (&'w [Entity], ContiguousRef<'w, Position>, ContiguousRef<'w, Velocity>, ContiguousRef<'w, Role>, ContiguousRef<'w, Level>);

/// The columns the binning reads, in query order, copied from several ECS tables into one.
#[derive(Default)]
struct ColumnCopy {
    entity: Vec<Entity>,
    role: Vec<Role>,
    level: Vec<u8>,
    pos: Vec<DVec2>,
    vel: Vec<DVec2>,
}

/// The binning's inputs in query order: the ECS table's own column slices (one table, the
/// usual case) or a copy of several tables' ([`ColumnCopy`]); `L` and `P` are the component
/// types or their values (`V` the velocity's).
struct Columns<'a, L, P, V> {
    entity: &'a [Entity],
    role: &'a [Role],
    level: &'a [L],
    pos: &'a [P],
    vel: &'a [V],
}

/// Stage 1, neighbour search: sorts the particles into [`ParticleTable`] in cell order
/// (a stable counting sort: slots depend only on positions and spawn order, whatever the
/// thread count). With [`Binning::WhenSkinSpent`] the table keeps its slots while the same
/// particles are there and none can come past half the skin in the coming step
/// ([`refresh_in_place`]).
#[allow(clippy::too_many_arguments, reason = "a system's parameters")]
pub fn bin_particles(
    params: Res<MpsParams>,
    clock: Res<crate::params::SimClock>,
    particles: Query<BinnedComponents>,
    mut table: ResMut<ParticleTable>,
    mut grid: ResMut<CellGrid>,
    mut scratch: ResMut<SortScratch>,
    mut ecs: ResMut<crate::timers::EcsCopyTimes>,
) {
    // Deref the resources once: every `ResMut` deref marks it changed, which in these loops
    // cost as much as the loops themselves.
    let s = &mut *scratch;
    let grid = &mut *grid;
    let t = &mut *table;
    let copy_start = std::time::Instant::now();
    let tables: Vec<QueryColumns> = particles.contiguous_iter().expect("particle components are stored in tables").collect();
    let limit = 0.5 * SKIN * params.re;
    let skin_holds = |t: &ParticleTable| foreseen_move_squared(&t.pos, &t.vel, &t.binned_at, clock.dt, params.gravity.length()) <= limit * limit;
    if let Some(at) = s.resumed_binned_at.take()
        && params.binning == Binning::WhenSkinSpent
        && at.len() == t.entity_of_query.len()
    {
        // A resumed run: the table sorted at the checkpoint's binning positions, then the
        // particles' own values copied into it (the next lines find every row changed).
        bin_at_resumed_positions(t, grid, s, &tables, &at);
        ecs.copy_in_s += copy_start.elapsed().as_secs_f64();
        if skin_holds(t) {
            return;
        }
    } else if params.binning == Binning::WhenSkinSpent {
        // The copy in is the refresh; the foresight is the binning's decision, as the fit is.
        let same = refresh_in_place(t, &tables, &s.rows_per_table);
        ecs.copy_in_s += copy_start.elapsed().as_secs_f64();
        if same && skin_holds(t) {
            return;
        }
    }
    s.rows_per_table.clear();
    s.rows_per_table.extend(tables.iter().map(|(e, ..)| e.len()));
    let lead = (params.binning == Binning::WhenSkinSpent)
        .then(|| Lead { dt: clock.dt, ahead_m: LEAD_FRACTION * (limit - clock.dt * clock.dt * params.gravity.length()).max(0.0) });
    if let [(entity, pos, vel, role, level)] = tables.as_slice() {
        let (entity, pos, vel, role, level): Rows = (entity, pos, vel, role, level);
        // One table (every shipped scene): the sort and the fill read its columns where they
        // are, so that the only copy out of the ECS is the entities' (`entity_of_query`, which
        // the write-back checks against). A copy of all five columns first was 2 % of the
        // paper dam break's step on 2 threads ("ECS copy in", issue 17). The copy runs on the
        // second thread while the first sorts (the counting sort is serial); its own time is
        // the ECS copy's.
        ecs.copy_in_s += copy_start.elapsed().as_secs_f64();
        let mut listed = std::mem::take(&mut t.entity_of_query);
        let copy = move || {
            let start = std::time::Instant::now();
            listed.clear();
            listed.extend_from_slice(entity);
            (listed, start.elapsed().as_secs_f64())
        };
        let columns = Columns { entity, role, level, pos, vel };
        let (listed, copy_s) = fill_table(t, grid, s, &columns, |l| l.0, |x| x.0, |u| u.0, lead, copy);
        t.entity_of_query = listed;
        ecs.copy_in_s += copy_s;
        return;
    }
    // Several tables: each column copied into one, as slices, in parallel when the scene is large.
    let c = &mut s.copy;
    let n: usize = tables.iter().map(|(e, ..)| e.len()).sum();
    c.entity.resize(n, Entity::PLACEHOLDER);
    c.role.resize(n, Role::Ghost);
    c.level.resize(n, 0);
    c.pos.resize(n, DVec2::ZERO);
    c.vel.resize(n, DVec2::ZERO);
    // One column at a time, each a plain loop over runs of `BINNING_RUN` rows, the columns in
    // two tasks as in the fill (the five columns zipped row by row took 7 ns a particle: the
    // landslide's copy 47 us a step for 6,287 particles).
    fn column<T: Sync, U: Send>(to: &mut [U], from: &[T], f: impl Fn(&T) -> U + Sync) {
        to.par_chunks_mut(BINNING_RUN).zip(from.par_chunks(BINNING_RUN)).for_each(|(to, from)| {
            for (to, from) in to.iter_mut().zip(from) {
                *to = f(from);
            }
        });
    }
    let mut first = 0;
    for (e, p, v, r, l) in tables {
        let (e, p, v, r, l): Rows = (e, &p, &v, &r, &l);
        let rows = first..first + e.len();
        first = rows.end;
        let (ce, cr, cl) = (&mut c.entity[rows.clone()], &mut c.role[rows.clone()], &mut c.level[rows.clone()]);
        let (cp, cv) = (&mut c.pos[rows.clone()], &mut c.vel[rows]);
        rayon::join(
            || {
                column(cp, p, |x| x.0);
                column(cv, v, |u| u.0);
            },
            || {
                column(ce, e, |e| *e);
                column(cr, r, |r| *r);
                column(cl, l, |l| l.0);
            },
        );
    }
    ecs.copy_in_s += copy_start.elapsed().as_secs_f64();
    let mut copy = std::mem::take(&mut s.copy);
    let columns = Columns { entity: &copy.entity, role: &copy.role, level: &copy.level, pos: &copy.pos, vel: &copy.vel };
    fill_table(t, grid, s, &columns, |l| *l, |x| *x, |u| *u, lead, || ());
    // The entities in query order go to the table as they are; the copy keeps the table's old
    // array to fill at the next binning.
    std::mem::swap(&mut t.entity_of_query, &mut copy.entity);
    s.copy = copy;
}

/// [`Binning::WhenSkinSpent`], the copy in without a binning: if the same particles are in
/// the same query order as at the table's binning and none changed level, copies into their
/// slots only the rows whose position, velocity or role something wrote since the last step
/// (their change ticks: the step's own write-back bypasses them), and returns true; the rest
/// of the table is what the last step left, which the write-back copied out. Otherwise returns
/// false, for a new binning.
///
/// The particle set is the one binned if each ECS table has as many rows as at the binning
/// and, where anything was written into a table's positions (its summary tick), its entities
/// are those listed: a spawn marks the new row's components changed, a despawn shortens its
/// table, an entity moved to another table is marked changed there.
fn refresh_in_place(t: &mut ParticleTable, tables: &[QueryColumns], rows_at_binning: &[usize]) -> bool {
    // Whether anything in a column was written since the last step: its table's summary tick
    // (one look; a scan of every row's tick cost about 15 us a column on the paper dam break).
    fn any<T: Clone>(c: &ContiguousRef<T>) -> bool {
        ContiguousRef::split(c.clone()).1.summary_tick_is_changed() != Some(false)
    }
    // Each row of a column: written since the last step?
    fn rows<T>(c: &ContiguousRef<T>) -> impl Iterator<Item = bool> {
        let (last, this) = (c.last_run_tick(), c.this_run_tick());
        c.changed_ticks_slice().iter().map(move |k| k.is_newer_than(last, this))
    }
    if t.is_empty() || tables.len() != rows_at_binning.len() || tables.iter().zip(rows_at_binning).any(|((e, ..), &n)| e.len() != n) {
        return false;
    }
    let mut first = 0;
    for (e, x, .., l) in tables {
        let listed = &t.entity_of_query[first..first + e.len()];
        first += e.len();
        if any(x) && listed != *e || any(l) && rows(l).any(|c| c) {
            return false;
        }
    }
    let mut first = 0;
    for (e, x, u, r, _) in tables {
        let slots = &t.slot_of_query[first..first + e.len()];
        first += e.len();
        fn copy<T: Clone, V>(slots: &[u32], c: &ContiguousRef<T>, to: &mut [V], f: impl Fn(&T) -> V) {
            if any(c) {
                for ((&s, changed), v) in slots.iter().zip(rows(c)).zip(c.iter()) {
                    if changed {
                        to[s as usize] = f(v);
                    }
                }
            }
        }
        copy(slots, x, &mut t.pos, |x| x.0);
        copy(slots, u, &mut t.vel, |u| u.0);
        copy(slots, r, &mut t.role, |r| *r);
    }
    true
}

/// A resumed run's first binning ([`SortScratch::resumed_binned_at`]): the table filled from
/// the query with each particle at the position `at` it was binned at in the interrupted run
/// (so the same window, cells and slots), then each slot given its particle's position.
fn bin_at_resumed_positions(t: &mut ParticleTable, grid: &mut CellGrid, s: &mut SortScratch, tables: &[QueryColumns], at: &[DVec2]) {
    let (mut entity, mut role, mut level, mut vel, mut pos) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (e, x, u, r, l) in tables {
        entity.extend_from_slice(e);
        role.extend_from_slice(r);
        level.extend(l.iter().map(|l| l.0));
        vel.extend(u.iter().map(|u| u.0));
        pos.extend(x.iter().map(|x| x.0));
    }
    let columns = Columns { entity: &entity, role: &role, level: &level, pos: at, vel: &vel };
    fill_table(t, grid, s, &columns, |l| *l, |x| *x, |u| *u, None, || ());
    t.entity_of_query = entity;
    s.rows_per_table.clear();
    s.rows_per_table.extend(tables.iter().map(|(e, ..)| e.len()));
    for (q, x) in pos.into_iter().enumerate() {
        t.pos[t.slot_of_query[q] as usize] = x;
    }
}

/// How far, squared (m^2), the coming step's prediction `r + dt (u + dt g)` can take any slot
/// from where it was binned, for gravity of magnitude `g` in any direction: the largest
/// `(|r - binned_at + dt u| + dt^2 g)^2` over the slots.
fn foreseen_move_squared(pos: &[DVec2], vel: &[DVec2], binned_at: &[DVec2], dt: f64, g: f64) -> f64 {
    let more = |a: f64, b: f64| if b > a { b } else { a };
    pos.par_chunks(PASS_RUN)
        .zip(vel.par_chunks(PASS_RUN).zip(binned_at.par_chunks(PASS_RUN)))
        .map(|(xs, (us, bs))| {
            xs.iter().zip(us.iter().zip(bs)).fold(0.0, |m, (x, (u, b))| {
                let d = (*x - *b + dt * *u).length() + dt * dt * g;
                more(m, d * d)
            })
        })
        .reduce(|| 0.0, more)
}

/// Where [`Binning::WhenSkinSpent`] bins a particle: ahead of it along its velocity, `r + (dt +
/// tau) u`, with `tau` such that the fastest particle is binned `ahead_m` beyond where the
/// coming prediction takes it. Moving at a steady velocity, that particle then starts its
/// skin budget `ahead_m` behind its bin and spends it passing through, so the bins last
/// about `(limit + ahead_m) / (dt |u|)` steps instead of `limit / (dt |u|) - 1` binned where
/// it is (`limit` half the skin).
#[derive(Clone, Copy)]
struct Lead {
    /// The coming step's time step, s.
    dt: f64,
    /// How far beyond its predicted position the fastest particle is binned, m.
    ahead_m: f64,
}

/// The fraction of half the skin by which [`Binning::WhenSkinSpent`] bins the fastest
/// particle ahead ([`Lead`]): the rest is left for what the foresight does not see (a change
/// of velocity within the window).
pub const LEAD_FRACTION: f64 = 0.8;

/// The binning proper: each entry's cell (`CellGrid::fit`), the counting sort and the fill of
/// the table in cell order from `c` (`level`, `pos` and `vel` read through `lv`, `xv`, `uv`).
/// With `lead` each entry is binned ahead of its position along its velocity ([`Lead`]);
/// without, where it is. `beside` runs while the counting sort does (on another thread if
/// there is one: the sort is serial), and its result is returned.
#[allow(clippy::too_many_arguments, reason = "the columns and their readers")]
fn fill_table<L: Sync, P: Sync, V: Sync, R: Send>(
    t: &mut ParticleTable,
    grid: &mut CellGrid,
    s: &mut SortScratch,
    c: &Columns<L, P, V>,
    lv: impl Fn(&L) -> u8 + Sync,
    xv: impl Fn(&P) -> DVec2 + Sync,
    uv: impl Fn(&V) -> DVec2 + Sync,
    lead: Option<Lead>,
    beside: impl FnOnce() -> R + Send,
) -> R {
    let n = c.entity.len();
    let mut at = std::mem::take(&mut s.lead_at);
    at.clear();
    if let Some(Lead { dt, ahead_m }) = lead {
        let more = |a: f64, b: f64| if b > a { b } else { a };
        let fastest = c.vel.par_chunks(BINNING_RUN).map(|us| us.iter().fold(0.0, |m, u| more(m, uv(u).length_squared()))).reduce(|| 0.0, more).sqrt();
        let lead_s = dt + if fastest > 0.0 { ahead_m / fastest } else { 0.0 };
        at.resize(n, DVec2::ZERO);
        at.par_chunks_mut(BINNING_RUN).zip(c.pos.par_chunks(BINNING_RUN).zip(c.vel.par_chunks(BINNING_RUN))).for_each(|(at, (xs, us))| {
            for (b, (x, u)) in at.iter_mut().zip(xs.iter().zip(us)) {
                *b = xv(x) + lead_s * uv(u);
            }
        });
        grid.fit(c.level, &at, &lv, &|b: &DVec2| *b, &mut s.key, &mut s.coords);
    } else {
        grid.fit(c.level, c.pos, &lv, &xv, &mut s.key, &mut s.coords);
    }
    let cells = grid.cells();
    let (_, beside) = rayon::join(|| counting_sort(&s.key, cells, &mut grid.cell_start, &mut s.order), beside);
    grid.builds += 1;
    t.entity.resize(n, Entity::PLACEHOLDER);
    t.role.resize(n, Role::Ghost);
    t.level.resize(n, 0);
    t.pos.resize(n, DVec2::ZERO);
    t.vel.resize(n, DVec2::ZERO);
    t.cell.resize(n, 0);
    // The sort's positions are the table's query-to-slot map (the old map goes to the scratch,
    // which the next sort overwrites).
    std::mem::swap(&mut t.slot_of_query, &mut s.order);
    let order = &t.slot_of_query;
    // The scatter below uses at most two threads; the gather after it all of them. On two
    // threads the scatter measured faster at every size (the neighbour search of the dam break
    // at l0/2, 55,058 particles, 0.14-0.15 s against 0.20-0.22 s for 200 steps; at l0/4 and
    // l0/8 0.32-0.33 against 0.38-0.40 s and 0.47-0.48 against 0.50-0.53 s for 100 and 30).
    if n <= BINNING_RUN || rayon::current_num_threads() <= 2 {
        // Each entry straight to its slot, one array at a time (the six scattered stores of an
        // entry together queued behind each other: 113 -> 81 us a binning of the paper dam
        // break, one thread), the arrays in two tasks (each array written by one core, so no
        // cache line is shared between two writers: the fill 178-201 -> 102-118 us on two
        // threads; one thread runs both in turn).
        fn scatter<T: Copy, U>(to: &mut [T], from: &[U], order: &[u32], f: impl Fn(&U) -> T) {
            for (v, &slot) in from.iter().zip(order) {
                to[slot as usize] = f(v);
            }
        }
        t.binned_at.resize(n, DVec2::ZERO);
        let key = &s.key;
        let one_level = grid.levels.len() == 1;
        let (entity, role, level, cell, binned) = (&mut t.entity, &mut t.role, &mut t.level, &mut t.cell, &mut t.binned_at);
        let (pos, vel) = (&mut t.pos, &mut t.vel);
        // Binned where they are, the slots' binning positions are their positions: a copy of
        // the sorted array in order, not a second scatter.
        let (here, ahead) = if at.is_empty() { (Some(binned), None) } else { (None, Some((binned, &at))) };
        rayon::join(
            || {
                scatter(pos, c.pos, order, &xv);
                if let Some(binned) = here {
                    binned.copy_from_slice(pos);
                }
                scatter(role, c.role, order, |r| *r);
            },
            || {
                scatter(vel, c.vel, order, &uv);
                scatter(entity, c.entity, order, |e| *e);
                if one_level {
                    // One grid: every particle is on level 0 (the fit bins them all there).
                    level.fill(0);
                } else {
                    scatter(level, c.level, order, &lv);
                }
                scatter(cell, key, order, |k| *k);
                if let Some((binned, at)) = ahead {
                    scatter(binned, at, order, |b| *b);
                }
            },
        );
    } else {
        // Each slot gathers its entry, in parallel: `entry_of` inverts `order` (a scatter of
        // one array) first.
        s.entry_of.resize(n, 0);
        for (q, &slot) in order.iter().enumerate() {
            s.entry_of[slot as usize] = q as u32;
        }
        let columns = (
            s.entry_of.par_iter(),
            t.entity.par_iter_mut(),
            t.role.par_iter_mut(),
            t.level.par_iter_mut(),
            t.pos.par_iter_mut(),
            t.vel.par_iter_mut(),
            t.cell.par_iter_mut(),
        );
        let key = &s.key;
        columns.into_par_iter().with_min_len(BINNING_RUN).for_each(|(&q, e, r, l, x, u, k)| {
            let q = q as usize;
            (*e, *r, *l, *x, *u, *k) = (c.entity[q], c.role[q], lv(&c.level[q]), xv(&c.pos[q]), uv(&c.vel[q]), key[q]);
        });
        if at.is_empty() {
            t.binned_at.clone_from(&t.pos);
        } else {
            t.binned_at.resize(n, DVec2::ZERO);
            t.binned_at.par_iter_mut().zip(s.entry_of.par_iter()).with_min_len(BINNING_RUN).for_each(|(b, &q)| *b = at[q as usize]);
        }
    }
    s.lead_at = at;
    t.predicted_move_m = 0.0;
    if grid.levels.len() > 1 {
        grid.build_counts();
    }
    t.n.resize(n, 0.0);
    t.p.resize(n, 0.0);
    t.free_surface.resize(n, false);
    t.grad_p.resize(n, DVec2::ZERO);
    beside
}

/// End of stage 2: bins again if the prediction moved a particle more than half the skin
/// since binning, so that the cell scans still find every pair closer than `re`.
pub fn guard_skin(params: Res<MpsParams>, mut table: ResMut<ParticleTable>, mut grid: ResMut<CellGrid>, mut scratch: ResMut<SortScratch>) {
    let limit = 0.5 * SKIN * params.re;
    let moved = largest_move_squared(&table.pos, &table.binned_at);
    let table = &mut *table;
    if moved > limit * limit {
        sort_by_cell(table, &mut grid, &mut scratch);
        table.predicted_move_m = 0.0;
    } else {
        table.predicted_move_m = moved.sqrt();
    }
}

/// The pair loops' candidate scan over one row of cells (contiguous slots `row`) around slot
/// `i` at `xi`: from entry `m` on, each slot goes to `js` and its squared distance to `ws`,
/// and the end moves on only for a slot other than `i` closer than `sqrt(re2)`; returns the
/// new end. No branch on the distance: once the particles are disordered, a branch per
/// candidate was mispredicted so often that the number density cost twice as much at t =
/// 0.1 s as on the initial lattice (issue 17). `js` and `ws` hold at least `m + row.len()`.
#[inline]
#[allow(clippy::too_many_arguments, reason = "the loop's own state, passed in so that it stays in registers")]
pub fn scan_row(pos: &[DVec2], i: usize, xi: DVec2, re2: f64, row: std::ops::Range<usize>, js: &mut [u32], ws: &mut [f64], mut m: usize) -> usize {
    for (s, x) in row.clone().zip(&pos[row]) {
        let d2 = (*x - xi).length_squared();
        js[m] = s as u32;
        ws[m] = d2;
        m += (d2 < re2 && s != i) as usize;
    }
    m
}

/// The largest `|pos[k] - binned_at[k]|^2`, m^2: how far any slot moved since its binning
/// (for [`guard_skin`] and the collision model's sift). In runs of 4,096 slots with a plain
/// comparison, one `maxsd` instruction a slot: `f64::max` (which passes a NaN over as the
/// comparison does, with more instructions) through a zipped parallel iterator took 2.3 times
/// as long (22 against 10 us a call on the paper dam break's table at t = 0.1 s, one thread;
/// issue 17).
pub(crate) fn largest_move_squared(pos: &[DVec2], binned_at: &[DVec2]) -> f64 {
    let more = |a: f64, b: f64| if b > a { b } else { a };
    pos.par_chunks(PASS_RUN)
        .zip(binned_at.par_chunks(PASS_RUN))
        .map(|(xs, bs)| {
            xs.iter().zip(bs).fold(0.0, |m, (x, b)| {
                let d = *x - *b;
                more(m, d.x * d.x + d.y * d.y)
            })
        })
        .reduce(|| 0.0, more)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;
    use crate::scene::{Scene, tests_support::SMALL};
    use bevy_ecs::system::RunSystemOnce;

    /// The counting sort against a plain stable sort, on keys spread sparsely over a cell count
    /// that is not a multiple of eight (runs of empty cells, a partial last chunk) and dense
    /// in a few cells: each cell's start and each entry's sorted position.
    #[test]
    fn the_counting_sort_is_a_stable_sort_by_cell() {
        for cells in [1usize, 7, 8, 43_813] {
            let keys: Vec<u32> = (0..5_000u64).map(|k| ((k * k * 2_654_435_761 + k / 3) % (cells as u64).min(1 + k % 97 * 450)) as u32).collect();
            let (mut start, mut at) = (Vec::new(), Vec::new());
            counting_sort(&keys, cells, &mut start, &mut at);
            let mut order: Vec<usize> = (0..keys.len()).collect();
            order.sort_by_key(|&k| keys[k]);
            for (slot, &k) in order.iter().enumerate() {
                assert_eq!(at[k] as usize, slot, "{cells} cells, entry {k}");
            }
            assert_eq!(start.len(), cells + 1);
            for (c, &first) in start.iter().enumerate() {
                assert_eq!(first as usize, keys.iter().filter(|&&k| (k as usize) < c).count(), "{cells} cells, cell {c}");
            }
        }
    }

    /// The binning's contract, whether the particles sit in one ECS table (it reads the
    /// table's own columns) or in several (it copies them into one first): every slot holds
    /// its particle's values, the slots are in cell order and, within a cell, in query order
    /// (the stable sort), and the query-order lists match the query.
    #[test]
    fn the_binning_fills_the_table_in_cell_order_from_one_ecs_table_or_several() {
        #[derive(Component)]
        struct Marker;
        for tables in [1, 2] {
            let mut sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 1).unwrap();
            let w = sim.world_mut();
            if tables == 2 {
                // Every third particle into a table of its own archetype.
                let every_third: Vec<Entity> = w.query::<(Entity, &Position)>().iter(w).map(|(e, _)| e).step_by(3).collect();
                for e in every_third {
                    w.entity_mut(e).insert(Marker);
                }
            }
            // Distinct velocities (the scene starts at rest), so that a mixed-up column shows.
            for (k, mut u) in w.query::<&mut Velocity>().iter_mut(w).enumerate() {
                u.0 = DVec2::new(k as f64, -0.5 * k as f64);
            }
            w.run_system_once(bin_particles).unwrap();
            let query: Vec<(Entity, Position, Velocity, Role, Level)> =
                w.query::<(Entity, &Position, &Velocity, &Role, &Level)>().iter(w).map(|(e, x, u, r, l)| (e, *x, *u, *r, *l)).collect();
            assert_eq!(w.query::<&Marker>().iter(w).count() > 0, tables == 2);
            let t = w.resource::<ParticleTable>();
            assert_eq!(t.len(), query.len());
            assert_eq!(t.entity_of_query, query.iter().map(|q| q.0).collect::<Vec<_>>());
            let mut query_index = vec![0; t.len()];
            for (q, &(e, x, u, r, l)) in query.iter().enumerate() {
                let s = t.slot_of_query[q] as usize;
                query_index[s] = q;
                assert_eq!((t.entity[s], t.pos[s], t.vel[s], t.role[s], t.level[s]), (e, x.0, u.0, r, l.0), "{tables} table(s), row {q}");
            }
            for s in 1..t.len() {
                assert!((t.cell[s - 1], query_index[s - 1]) < (t.cell[s], query_index[s]), "{tables} table(s), slot {s}");
            }
        }
    }

    /// Above `BINNING_RUN` slots the table is filled by the scatter in two tasks on one or two
    /// threads and by the parallel gather on more: the same table either way (and the same as
    /// the fit's single run on one thread).
    #[test]
    fn the_binning_fills_the_same_table_on_one_two_or_three_threads() {
        let scene = Scene::from_ron(&SMALL.replace("spacing_m: 0.01,", "spacing_m: 0.0005,")).unwrap();
        let mut sim = Simulation::new(&scene, 1).unwrap();
        let w = sim.world_mut();
        assert!(w.resource::<ParticleTable>().len() > BINNING_RUN);
        // Disordered, so that the slots are not in query order.
        for (k, mut x) in w.query::<&mut Position>().iter_mut(w).enumerate() {
            x.0 += DVec2::new(((k * 7919) % 13) as f64 * 1e-4, ((k * 104_729) % 11) as f64 * 1e-4);
        }
        let tables: Vec<_> = [1, 2, 3]
            .into_iter()
            .map(|threads| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| w.run_system_once(bin_particles).unwrap());
                let (t, g) = (w.resource::<ParticleTable>(), w.resource::<CellGrid>());
                (
                    t.entity.clone(),
                    t.role.clone(),
                    t.level.clone(),
                    t.pos.clone(),
                    t.vel.clone(),
                    t.cell.clone(),
                    t.binned_at.clone(),
                    t.slot_of_query.clone(),
                    g.cell_start.clone(),
                )
            })
            .collect();
        assert!(tables[0].7.iter().enumerate().any(|(q, &s)| q != s as usize));
        assert!(tables[1] == tables[0], "two threads");
        assert!(tables[2] == tables[0], "three threads");
    }

    /// `Binning::WhenSkinSpent`: the table keeps its slots while nothing moved far and the
    /// particle set is the same, takes in a value that something outside the step wrote
    /// (change ticks), and is binned again for a move past half the skin or a despawn; every
    /// time the table holds each particle's own values.
    #[test]
    fn the_bins_are_kept_until_the_skin_is_spent_or_the_particles_change() {
        let text = SMALL.replace("density_kg_m3: 1000.0,", "density_kg_m3: 1000.0, binning: WhenSkinSpent,");
        let mut sim = Simulation::new(&Scene::from_ron(&text).unwrap(), 1).unwrap();
        let re = sim.params().re;
        let w = sim.world_mut();
        // One system kept from run to run, as in the step (its change ticks are its own).
        let mut schedule = Schedule::default();
        schedule.add_systems(bin_particles);
        let builds = |w: &World| w.resource::<CellGrid>().builds;
        let matches_components = |w: &mut World| {
            let rows: Vec<(Entity, Position, Velocity)> = w.query::<(Entity, &Position, &Velocity)>().iter(w).map(|(e, x, u)| (e, *x, *u)).collect();
            let t = w.resource::<ParticleTable>();
            assert_eq!(t.len(), rows.len());
            for (q, (e, x, u)) in rows.iter().enumerate() {
                let s = t.slot_of_query[q] as usize;
                assert_eq!((t.entity[s], t.pos[s], t.vel[s]), (*e, x.0, u.0), "row {q}");
            }
        };
        schedule.run(w);
        let first = builds(w);
        schedule.run(w);
        assert_eq!(builds(w), first, "nothing changed: the bins are kept");
        matches_components(w);
        // A small change written from outside the step: copied into its slot, bins kept.
        let e = w.query::<(Entity, &Role)>().iter(w).find(|(_, r)| **r == Role::Fluid).unwrap().0;
        w.get_mut::<Velocity>(e).unwrap().0 = DVec2::new(0.01, -0.02);
        w.get_mut::<Position>(e).unwrap().0.x += 0.1 * SKIN * re;
        schedule.run(w);
        assert_eq!(builds(w), first);
        matches_components(w);
        // Past half the skin: binned again, every slot in its cell.
        w.get_mut::<Position>(e).unwrap().0.x += 0.5 * SKIN * re;
        schedule.run(w);
        assert_eq!(builds(w), first + 1);
        matches_components(w);
        // Each slot binned ahead along its velocity (`Lead`): the fastest, the moved
        // particle, `LEAD_FRACTION` of half the skin beyond where the prediction takes it.
        let dt = w.resource::<crate::params::SimClock>().dt;
        let g = w.resource::<MpsParams>().gravity.length();
        let (grid, t) = (w.resource::<CellGrid>(), w.resource::<ParticleTable>());
        let fastest = t.vel.iter().map(|u| u.length()).fold(0.0, f64::max);
        let lead_s = dt + LEAD_FRACTION * (0.5 * SKIN * re - dt * dt * g) / fastest;
        for s in 0..t.len() {
            assert_eq!(t.cell[s], grid.index_in(t.level[s] as usize, t.binned_at[s]));
            assert!((t.binned_at[s] - (t.pos[s] + lead_s * t.vel[s])).length() < 1e-12 * re, "slot {s}");
        }
        // A despawn: binned again, without it.
        w.despawn(e);
        schedule.run(w);
        assert_eq!(builds(w), first + 2);
        matches_components(w);
        assert!(!w.resource::<ParticleTable>().entity.contains(&e));
        // A fast particle: the foresight bins before the step can take it past half the skin.
        let f = w.query::<(Entity, &Role)>().iter(w).find(|(_, r)| **r == Role::Fluid).unwrap().0;
        w.get_mut::<Velocity>(f).unwrap().0 = DVec2::new(0.6 * SKIN * re / dt, 0.0);
        schedule.run(w);
        assert_eq!(builds(w), first + 3);
        matches_components(w);
        // Binned ahead of it, the bins last: binned where it is, it would spend the skin in
        // every step.
        schedule.run(w);
        assert_eq!(builds(w), first + 3, "binned ahead of the fast particle");
    }

    #[test]
    fn guard_skin_bins_again_when_a_particle_moved_past_half_the_skin() {
        let mut sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 1).unwrap();
        let re = sim.params().re;
        let w = sim.world_mut();
        let builds = w.resource::<CellGrid>().builds;
        // A small move (a quarter of the skin) keeps the bins.
        let slot = {
            let mut t = w.resource_mut::<ParticleTable>();
            let s = (0..t.len()).find(|&i| t.role[i] == Role::Fluid).unwrap();
            t.pos[s].x += 0.25 * SKIN * re;
            s
        };
        w.run_system_once(guard_skin).unwrap();
        assert_eq!(w.resource::<CellGrid>().builds, builds);
        // Past half the skin: the table is sorted again and every slot sits in its cell, and
        // each query position still finds its particle.
        let entity_of_query: Vec<Entity> = {
            let mut t = w.resource_mut::<ParticleTable>();
            t.pos[slot].x += 0.5 * re;
            t.slot_of_query.iter().map(|&s| t.entity[s as usize]).collect()
        };
        // The query-order entities kept by the binning are the same list (what the write-back
        // compares the query with instead of looking each row's slot up).
        assert_eq!(w.resource::<ParticleTable>().entity_of_query, entity_of_query);
        w.run_system_once(guard_skin).unwrap();
        assert_eq!(w.resource::<CellGrid>().builds, builds + 1);
        let grid = w.resource::<CellGrid>();
        let t = w.resource::<ParticleTable>();
        for s in 0..t.len() {
            let c = grid.index_in(t.level[s] as usize, t.pos[s]) as usize;
            assert_eq!(t.cell[s] as usize, c);
            assert!((grid.cell_start[c] as usize..grid.cell_start[c + 1] as usize).contains(&s));
            assert_eq!(t.binned_at[s], t.pos[s]);
        }
        for (q, e) in entity_of_query.iter().enumerate() {
            assert_eq!(t.entity[t.slot_of_query[q] as usize], *e);
        }
        assert_eq!(t.entity_of_query, entity_of_query);
    }

    #[test]
    fn guard_skins_sort_gives_the_table_a_fill_from_the_components_gives() {
        // A table sorted in place from its old order (`sort_by_cell`, `guard_skin`'s sort) must
        // be the one a fill from the components' query order gives at the same positions, ties
        // in query order and all: the table is a function of the binning positions, whatever
        // order it was in (what a resumed `WhenSkinSpent` run relies on).
        let mut sim = Simulation::new(&Scene::from_ron(SMALL).unwrap(), 2).unwrap();
        for _ in 0..30 {
            sim.step().unwrap();
        }
        let re = sim.params().re;
        let w = sim.world_mut();
        // Every particle moved by up to a cell in a direction of its own (several change cell),
        // in the table and in its components alike.
        let moves: Vec<(Entity, DVec2, DVec2)> = {
            let t = w.resource::<ParticleTable>();
            (0..t.len())
                .map(|s| {
                    let a = s as f64 * 2.399;
                    let d = 0.6 * re * (s % 7) as f64 / 7.0 * DVec2::new(a.cos(), a.sin());
                    (t.entity[s], t.pos[s] + d, t.vel[s] + DVec2::new(0.1 * a.sin(), 0.0))
                })
                .collect()
        };
        for (s, (e, x, u)) in moves.iter().enumerate() {
            w.get_mut::<Position>(*e).unwrap().0 = *x;
            w.get_mut::<Velocity>(*e).unwrap().0 = *u;
            let mut t = w.resource_mut::<ParticleTable>();
            (t.pos[s], t.vel[s]) = (*x, *u);
        }
        let rows: Vec<(Entity, Role, u8, DVec2, DVec2)> =
            w.query::<(Entity, &Role, &Level, &Position, &Velocity)>().iter(w).map(|(e, r, l, x, u)| (e, *r, l.0, x.0, u.0)).collect();
        let entity: Vec<Entity> = rows.iter().map(|r| r.0).collect();
        let role: Vec<Role> = rows.iter().map(|r| r.1).collect();
        let level: Vec<u8> = rows.iter().map(|r| r.2).collect();
        let pos: Vec<DVec2> = rows.iter().map(|r| r.3).collect();
        let vel: Vec<DVec2> = rows.iter().map(|r| r.4).collect();
        let t = w.resource::<ParticleTable>();
        let mut sorted = ParticleTable {
            entity: t.entity.clone(),
            role: t.role.clone(),
            level: t.level.clone(),
            pos: t.pos.clone(),
            vel: t.vel.clone(),
            cell: t.cell.clone(),
            binned_at: t.binned_at.clone(),
            slot_of_query: t.slot_of_query.clone(),
            entity_of_query: t.entity_of_query.clone(),
            ..Default::default()
        };
        let mut filled = ParticleTable::default();
        let (mut g1, mut g2) = (w.resource::<CellGrid>().clone(), w.resource::<CellGrid>().clone());
        sort_by_cell(&mut sorted, &mut g1, &mut SortScratch::default());
        let columns = Columns { entity: &entity, role: &role, level: &level, pos: &pos, vel: &vel };
        fill_table(&mut filled, &mut g2, &mut SortScratch::default(), &columns, |l| *l, |x| *x, |u| *u, None, || ());
        assert_ne!(sorted.entity, t.entity, "the moves changed the order");
        assert_eq!(sorted.entity, filled.entity);
        assert_eq!(sorted.pos, filled.pos);
        assert_eq!(sorted.vel, filled.vel);
        assert_eq!(sorted.role, filled.role);
        assert_eq!(sorted.level, filled.level);
        assert_eq!(sorted.cell, filled.cell);
        assert_eq!(sorted.binned_at, filled.binned_at);
        assert_eq!(sorted.slot_of_query, filled.slot_of_query);
        assert_eq!(g1.cell_start, g2.cell_start);
    }
}
