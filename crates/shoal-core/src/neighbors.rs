//! Fixed-radius neighbour search: a hashed cell list built in O(N), and Verlet lists that keep its
//! candidates from step to step.
//!
//! Space is cut into cubes of side r; agent i's neighbours are among the 3^D cells around its own.
//! Cells are hashed into a table of about 2N buckets, so memory stays O(N) however widely the swarm is
//! spread; a hash collision only adds candidates, which the distance test removes. Each agent's list is
//! sorted by index, so sums over neighbours run in the same order as a brute-force search.
//!
//! No cell may hold more than [`MAX_PER_CELL`] agents: beyond, the lists are not built and the search
//! reports a [`Crowding`] instead, so the work of a search (and of everything that sums over its lists)
//! stays within 3^D · [`MAX_PER_CELL`] candidates per agent, however the agents crowd, rather than
//! growing as N².

use crate::error::Error;
use crate::grid::{around, cell_of, hash};
use crate::parallel;
use crate::vector::Vector;

/// The most agents one cell of a search (a cube of side its range) may hold. Far more than fit in it
/// without their hulls overlapping (for AUVs of a metre at the paper's range, some 50 in 2-D and 350 in
/// 3-D) and than any built-in scenario brings together (the Circle's 250 crossing at its centre, under
/// the plain law): a crowd beyond it has collapsed onto itself, or the range is far too large for it.
pub const MAX_PER_CELL: usize = 512;

/// Too many agents in one cell of a search: `count` of them, the first (lowest index) `agent` at `at`
/// (m), in a cell of side `side` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Crowding {
    pub agent: usize,
    pub count: usize,
    pub side: f64,
    pub at: Vec<f64>,
}

impl Crowding {
    /// What is too many, in words.
    pub fn value(&self) -> String {
        format!(
            "{} AUVs in one cell of the neighbour search (a cube of side {:.4} m) around {:?}",
            self.count, self.side, self.at
        )
    }

    /// Why it stops a run, in words.
    pub fn cause(&self) -> String {
        format!(
            "more AUVs crowded together than the neighbour search takes (at most {MAX_PER_CELL} in one of \
             its cells): the swarm has collapsed onto itself (hulls overlapping), or the interaction range \
             is far too large for so many AUVs; each step's work would grow as the square of their number"
        )
    }

    /// The error of a call given such a crowd.
    pub fn error(&self) -> Error {
        Error::invalid(format!("q[{}]", self.agent), self.value(), self.cause())
    }
}

/// Neighbour lists in compressed form: the neighbours of agent i are
/// `ids[offsets[i]..offsets[i] + lens[i]]`. A list may own more room than it fills (the candidates of
/// [`VerletLists`]), so the slots of every agent can be written in parallel.
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    offsets: Vec<usize>,
    lens: Vec<u32>,
    ids: Vec<u32>,
    pairs: usize,
    /// Per agent, the squared distance (m²) to its closest neighbour; +∞ without neighbours.
    nearest: Vec<f64>,
}

impl Neighbours {
    /// Neighbours of agent i, in increasing index order.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        if self.lens.is_empty() {
            return &[];
        }
        let start = self.offsets[i];
        &self.ids[start..start + self.lens[i] as usize]
    }

    /// Total number of (ordered) neighbour pairs.
    pub fn pair_count(&self) -> usize {
        self.pairs
    }

    /// Where agent i's list starts in storage: entry k of `of(i)` is storage slot `slot(i) + k`.
    #[inline]
    pub fn slot(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// Storage slots (one value per slot of `values`) cut into chunks of whole agents, as
    /// (first agent, that chunk's slots), so the chunks can be filled in parallel.
    pub fn chunks_mut<'a, T>(
        &self,
        mut values: &'a mut [T],
        agents: usize,
    ) -> Vec<(usize, &'a mut [T])> {
        let n = self.lens.len();
        let mut out = Vec::with_capacity(n.div_ceil(agents));
        for lo in (0..n).step_by(agents.max(1)) {
            let hi = (lo + agents).min(n);
            let (head, tail) = values.split_at_mut(self.offsets[hi] - self.offsets[lo]);
            out.push((lo, head));
            values = tail;
        }
        out
    }

    /// The storage as it is: each agent's slot, each list's length, and every slot's id (a slot beyond
    /// its list's length holds what an earlier search left). Equal storages are equal lists; unequal
    /// ones may still hold the same lists.
    pub(crate) fn raw(&self) -> (&[usize], &[u32], &[u32]) {
        (&self.offsets, &self.lens, &self.ids)
    }

    /// Number of storage slots: the length of an array with one value per slot.
    pub fn slots(&self) -> usize {
        self.ids.len()
    }

    /// Squared distance (m²) from agent i to its closest neighbour; +∞ without any.
    #[inline]
    pub fn nearest_squared(&self, i: usize) -> f64 {
        self.nearest.get(i).copied().unwrap_or(f64::INFINITY)
    }

    /// Agent i's closest neighbour at positions `q`, the lowest index on ties; None without any.
    pub fn closest<const D: usize>(&self, i: usize, q: &[Vector<D>]) -> Option<usize> {
        let s2 = self.nearest_squared(i);
        self.of(i)
            .iter()
            .find(|&&j| (q[j as usize] - q[i]).norm_squared() == s2)
            .map(|&j| j as usize)
    }

    /// Lists filled back to back (each agent's room is exactly its list), for positions `q`.
    fn set_packed<const D: usize>(&mut self, q: &[Vector<D>]) {
        let n = q.len();
        self.lens.clear();
        self.lens
            .extend(self.offsets.windows(2).map(|w| (w[1] - w[0]) as u32));
        self.lens.resize(n, 0);
        self.pairs = self.ids.len();
        self.nearest.clear();
        for (i, &qi) in q.iter().enumerate() {
            let nearest = self
                .of(i)
                .iter()
                .map(|&j| (q[j as usize] - qi).norm_squared());
            self.nearest.push(nearest.fold(f64::INFINITY, f64::min));
        }
    }

    /// The lists within `r` (m) of every pair of `q`: those of [`Neighbours::brute_force`], each
    /// agent's room N − 1 slots, in one pass over the others before it and one over those after.
    fn fill_all_pairs<const D: usize>(&mut self, q: &[Vector<D>], r: f64) {
        let n = q.len();
        let room = n.saturating_sub(1);
        // r ≤ 0: no distance is below 0, so every list is empty, as a cell list leaves them.
        let r2 = if r > 0.0 { r * r } else { 0.0 };
        self.offsets.clear();
        self.offsets.extend((0..=n).map(|i| i * room));
        self.ids.clear();
        self.ids.resize(n * room, 0);
        self.lens.clear();
        self.nearest.clear();
        let mut pairs = 0;
        for (i, (&qi, slots)) in q
            .iter()
            .zip(self.ids.chunks_exact_mut(room.max(1)))
            .enumerate()
        {
            let (mut kept, mut closest) = (0, f64::INFINITY);
            // Written always, kept only within r (as `keep_within`): no branch on the distance. Fewer
            // are kept than were visited, so `kept` is within the room.
            let mut visit = |j: usize, qj: Vector<D>| {
                let s2 = (qj - qi).norm_squared();
                slots[kept] = j as u32;
                kept += (s2 < r2) as usize;
                closest = if s2 < closest { s2 } else { closest };
            };
            for (j, &qj) in q[..i].iter().enumerate() {
                visit(j, qj);
            }
            for (j, &qj) in q[i + 1..].iter().enumerate() {
                visit(i + 1 + j, qj);
            }
            self.lens.push(kept as u32);
            self.nearest
                .push(if kept > 0 { closest } else { f64::INFINITY });
            pairs += kept;
        }
        // A lone agent has no room, and so no chunk above: its empty list.
        self.lens.resize(n, 0);
        self.nearest.resize(n, f64::INFINITY);
        self.pairs = pairs;
    }

    /// Brute-force search: `j` is a neighbour of `i` when `j ≠ i` and `‖q_j − q_i‖ < r`. O(N²); the test oracle.
    pub fn brute_force<const D: usize>(q: &[Vector<D>], r: f64) -> Self {
        let mut out = Neighbours::default();
        out.fill_brute_force(q, r);
        out
    }

    fn fill_brute_force<const D: usize>(&mut self, q: &[Vector<D>], r: f64) {
        let out = self;
        out.offsets.clear();
        out.ids.clear();
        out.offsets.push(0);
        let r2 = r * r;
        for (i, &qi) in q.iter().enumerate() {
            for (j, &qj) in q.iter().enumerate() {
                if j != i && (qj - qi).norm_squared() < r2 {
                    out.ids.push(j as u32);
                }
            }
            out.offsets.push(out.ids.len());
        }
        out.set_packed(q);
    }
}

/// The closest pair (i < j, their distance in m) of positions `q` of which no two are closer than
/// `apart` (m, > 0), the lowest pair on ties; None for fewer than two. Cells of side L = 2·apart, then
/// 4·apart, …, until some pair is within L: as none was within L/2, a cell holds at most 3^D agents, so
/// each round is O(N), and the rounds are as many as doublings from `apart` to the closest pair.
pub fn closest_pair<const D: usize>(q: &[Vector<D>], apart: f64) -> Option<(usize, usize, f64)> {
    if q.len() < 2 || !(apart > 0.0 && apart.is_finite()) {
        return None;
    }
    let mut side = 2.0 * apart;
    while side.is_finite() {
        let inv = 1.0 / side;
        let mut cells: std::collections::HashMap<[i64; D], Vec<u32>> =
            std::collections::HashMap::new();
        for (i, &x) in q.iter().enumerate() {
            cells.entry(cell_of(x, inv)).or_default().push(i as u32);
        }
        let limit = side * side;
        let mut best: Option<(f64, usize, usize)> = None;
        for (i, &x) in q.iter().enumerate() {
            for c in around(cell_of(x, inv)) {
                for &j in cells.get(&c).map_or(&[][..], |v| &v[..]) {
                    let j = j as usize;
                    let d2 = (q[j] - x).norm_squared();
                    if j > i && d2 < limit && best.map_or(true, |b| (d2, i, j) < b) {
                        best = Some((d2, i, j));
                    }
                }
            }
        }
        if let Some((d2, i, j)) = best {
            return Some((i, j, d2.sqrt()));
        }
        side *= 2.0;
    }
    None
}

/// The cell list's sorting buffers, reused from one build to the next.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    bucket_of: Vec<u32>,
    bucket_start: Vec<u32>,
    fill: Vec<u32>,
    sorted: Vec<u32>,
}

/// The most crowded cell among the agents `members` (indices into `q`, in increasing order) of one
/// bucket, if it holds more than [`MAX_PER_CELL`]: the cells are counted exactly (a bucket may hold
/// several).
fn crowded_cell<const D: usize>(
    q: &[Vector<D>],
    inv: f64,
    side: f64,
    members: &[u32],
) -> Option<Crowding> {
    let mut cells: Vec<([i64; D], u32)> = members
        .iter()
        .map(|&i| (cell_of(q[i as usize], inv), i))
        .collect();
    cells.sort_unstable();
    cells
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|run| run.len() > MAX_PER_CELL)
        .map(|run| (run[0].1 as usize, run.len()))
        .min()
        .map(|(agent, count)| Crowding {
            agent,
            count,
            side,
            at: q[agent].0.to_vec(),
        })
}

const CHUNK: usize = 1024;

/// Neighbour ids of a chunk of agents, and (agent, count) for each list, in the chunk's order.
type ListsOfChunk = (Vec<u32>, Vec<(u32, u32)>);

/// Up to this many agents, testing every pair is cheaper than hashing cells (and gives the same lists).
const BRUTE_FORCE_MAX: usize = 48;

/// Up to this many agents, the Verlet lists test every pair at every step instead of keeping
/// candidates: a swarm of 10 AUVs of the paper at 10 to 20 m/s went through its skin every two or three
/// steps, and filtering the candidates cost more than finding every pair anew.
const ALL_PAIRS_MAX: usize = 32;

impl CellList {
    /// Rebuilds `out` with the neighbours of every agent within range `r` (m); `r ≤ 0` gives empty lists.
    /// If some cell (of side r) holds more than [`MAX_PER_CELL`] agents, every list is left empty and
    /// the crowd is returned instead.
    #[must_use = "a crowd leaves the lists empty"]
    pub fn build<const D: usize>(
        &mut self,
        q: &[Vector<D>],
        r: f64,
        out: &mut Neighbours,
    ) -> Option<Crowding> {
        let n = q.len();
        out.offsets.clear();
        out.ids.clear();
        if r <= 0.0 || n == 0 {
            out.offsets.resize(n + 1, 0);
            out.set_packed(q);
            return None;
        }
        if n <= BRUTE_FORCE_MAX {
            out.fill_brute_force(q, r);
            return None;
        }
        let buckets = (2 * n).next_power_of_two();
        let mask = buckets as u64 - 1;
        let inv = 1.0 / r;
        let cell = |x: Vector<D>| cell_of(x, inv);

        // Counting sort of agents by bucket.
        self.bucket_of.clear();
        self.bucket_of
            .extend(q.iter().map(|&x| (hash(cell(x)) & mask) as u32));
        self.bucket_start.clear();
        self.bucket_start.resize(buckets + 1, 0);
        for &b in &self.bucket_of {
            self.bucket_start[b as usize + 1] += 1;
        }
        for b in 0..buckets {
            self.bucket_start[b + 1] += self.bucket_start[b];
        }
        self.sorted.clear();
        self.sorted.resize(n, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.bucket_start[..buckets]);
        for (i, &b) in self.bucket_of.iter().enumerate() {
            self.sorted[self.fill[b as usize] as usize] = i as u32;
            self.fill[b as usize] += 1;
        }
        // A cell can be crowded only where its bucket is: those few buckets are counted cell by cell.
        let crowding = (0..buckets)
            .filter(|&b| (self.bucket_start[b + 1] - self.bucket_start[b]) as usize > MAX_PER_CELL)
            .filter_map(|b| {
                let members =
                    &self.sorted[self.bucket_start[b] as usize..self.bucket_start[b + 1] as usize];
                crowded_cell(q, inv, r, members)
            })
            .min_by_key(|c| c.agent);
        if crowding.is_some() {
            out.offsets.resize(n + 1, 0);
            out.set_packed(q);
            return crowding;
        }

        let r2 = r * r;
        let (starts, sorted) = (&self.bucket_start, &self.sorted);
        // Agents are visited in bucket order, so consecutive agents often share a cell and reuse the
        // candidates gathered from the 3^D cells around it (copied side by side for locality).
        let run = |range: std::ops::Range<usize>| {
            let mut ids: Vec<u32> = Vec::new();
            let mut counts: Vec<(u32, u32)> = Vec::with_capacity(range.len());
            let mut home: Option<[i64; D]> = None;
            let (mut cand_ids, mut cand_q): (Vec<u32>, Vec<Vector<D>>) = (Vec::new(), Vec::new());
            for &i in &sorted[range] {
                let qi = q[i as usize];
                let c = cell(qi);
                if home != Some(c) {
                    home = Some(c);
                    cand_ids.clear();
                    cand_q.clear();
                    let mut seen = [u64::MAX; 27];
                    let mut seen_len = 0;
                    for cc in around(c) {
                        let b = hash(cc) & mask;
                        // Two neighbouring cells can share a bucket; gather each bucket once.
                        if seen[..seen_len].contains(&b) {
                            continue;
                        }
                        seen[seen_len] = b;
                        seen_len += 1;
                        let members =
                            &sorted[starts[b as usize] as usize..starts[b as usize + 1] as usize];
                        cand_ids.extend_from_slice(members);
                        cand_q.extend(members.iter().map(|&j| q[j as usize]));
                    }
                }
                let start = ids.len();
                for (&j, &qj) in cand_ids.iter().zip(&cand_q) {
                    if j != i && (qj - qi).norm_squared() < r2 {
                        ids.push(j);
                    }
                }
                ids[start..].sort_unstable();
                counts.push((i, (ids.len() - start) as u32));
            }
            (ids, counts)
        };
        let chunks: Vec<usize> = (0..n.div_ceil(CHUNK)).collect();
        let parts: Vec<ListsOfChunk> =
            parallel::map_parts(n, chunks, |c| run(c * CHUNK..((c + 1) * CHUNK).min(n)));
        // Scatter the lists back into agent order.
        out.offsets.resize(n + 1, 0);
        for (_, counts) in &parts {
            for &(i, count) in counts {
                out.offsets[i as usize + 1] = count as usize;
            }
        }
        for i in 0..n {
            out.offsets[i + 1] += out.offsets[i];
        }
        out.ids.resize(out.offsets[n], 0);
        for (ids, counts) in &parts {
            let mut at = 0;
            for &(i, count) in counts {
                let start = out.offsets[i as usize];
                out.ids[start..start + count as usize]
                    .copy_from_slice(&ids[at..at + count as usize]);
                at += count as usize;
            }
        }
        out.set_packed(q);
        None
    }
}

/// How much farther than r the candidate lists reach, as a fraction of r. Larger: fewer rebuilds but
/// more candidates to filter at every step (their number grows as (1 + skin)^D).
const SKIN: f64 = 0.2;

/// Neighbour lists kept from step to step (Verlet lists): the candidates within `r + skin` of each
/// agent are found with the cell list, and each step keeps those within r. The candidates stay valid
/// while no agent has moved more than half the skin since they were found (two agents then close in
/// by less than the skin), so they are rebuilt only when one has. The lists are exactly those of a
/// brute-force search at every step; only the work changes.
#[derive(Clone, Debug, Default)]
pub struct VerletLists<const D: usize> {
    cells: CellList,
    candidates: Neighbours,
    /// Positions (m) when the candidates were found, and the range r (m) they were found for.
    built_at: Vec<Vector<D>>,
    range: f64,
    rebuilds: u64,
    /// The crowd the last search found (its candidates then are empty), if it found one.
    crowded: Option<Crowding>,
}

impl<const D: usize> VerletLists<D> {
    /// Fills `out` with the neighbours within `r` (m) of every agent at positions `q`.
    pub fn update(&mut self, q: &[Vector<D>], r: f64, out: &mut Neighbours) {
        self.update_with(q, r, out, &mut Vec::<()>::new(), |_, _| ());
    }

    /// As [`Self::update`], and sets `values[i] = each(i, neighbours of i)` (one value per agent)
    /// right after each agent's list is found, while its data is in cache.
    pub fn update_with<T: Default + Send>(
        &mut self,
        q: &[Vector<D>],
        r: f64,
        out: &mut Neighbours,
        values: &mut Vec<T>,
        each: impl Fn(usize, &[u32]) -> T + Sync,
    ) {
        if q.len() <= ALL_PAIRS_MAX {
            // A small swarm moves through its skin in a few steps: every pair at every step is cheaper
            // than keeping candidates, and gives the same lists.
            out.fill_all_pairs(q, r);
            self.built_at.clear(); // a larger swarm later searches its candidates anew
            self.crowded = None;
            self.rebuilds += 1;
            values.clear();
            values.extend((0..q.len()).map(|i| each(i, out.of(i))));
            return;
        }
        let skin = SKIN * r;
        if self.stale(q, r, skin) {
            self.crowded = self.cells.build(q, r + skin, &mut self.candidates);
            self.built_at.clear();
            self.built_at.extend_from_slice(q);
            self.range = r;
            self.rebuilds += 1;
        }
        self.filter(q, r, out, values, each);
    }

    /// How many times the candidates were found anew.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The crowd the last search of candidates met (the lists are then empty), if it met one.
    pub fn crowded(&self) -> Option<&Crowding> {
        self.crowded.as_ref()
    }

    fn stale(&self, q: &[Vector<D>], r: f64, skin: f64) -> bool {
        if q.len() != self.built_at.len()
            || r != self.range
            || self.rebuilds == 0
            || self.crowded.is_some()
        {
            return true;
        }
        // A 2 % margin on half the skin covers rounding in the distances; NaN counts as moved.
        let limit = (0.49 * skin) * (0.49 * skin);
        parallel::any(q.len(), |i| {
            let d2 = (q[i] - self.built_at[i]).norm_squared();
            d2 > limit || d2.is_nan()
        })
    }

    /// Keeps the candidates within r, each list in the room of its candidates (so in index order).
    fn filter<T: Default + Send>(
        &self,
        q: &[Vector<D>],
        r: f64,
        out: &mut Neighbours,
        values: &mut Vec<T>,
        each: impl Fn(usize, &[u32]) -> T + Sync,
    ) {
        let (n, candidates) = (q.len(), &self.candidates);
        out.offsets.clone_from(&candidates.offsets);
        out.ids.resize(candidates.ids.len(), 0);
        out.lens.resize(n, 0);
        out.nearest.resize(n, f64::INFINITY);
        // (With `T = ()` this allocates nothing.)
        values.resize_with(n, T::default);
        let r2 = r * r;
        let keep = |first: usize,
                    ids: &mut [u32],
                    values: &mut [T],
                    lens: &mut [u32],
                    nearest: &mut [f64]| {
            let base = candidates.offsets[first];
            let mut pairs = 0;
            for (k, (len, nearest)) in lens.iter_mut().zip(nearest).enumerate() {
                let i = first + k;
                let start = candidates.offsets[i] - base;
                let ours = candidates.of(i);
                let room = &mut ids[start..start + ours.len()];
                let kept = keep_within(q, q[i], r2, ours, room, nearest);
                *len = kept as u32;
                pairs += kept;
                values[k] = each(i, &room[..kept]);
            }
            pairs
        };
        if !parallel::is_parallel(n) {
            // One part, without the parts' vectors: a small swarm allocates nothing per step.
            out.pairs = keep(0, &mut out.ids, values, &mut out.lens, &mut out.nearest);
            return;
        }
        let parts: Vec<_> = candidates
            .chunks_mut(&mut out.ids, CHUNK)
            .into_iter()
            .zip(values.chunks_mut(CHUNK))
            .zip(out.lens.chunks_mut(CHUNK))
            .zip(out.nearest.chunks_mut(CHUNK))
            .collect();
        out.pairs = parallel::map_parts(n, parts, |((((lo, ids), values), lens), nearest)| {
            keep(lo, ids, values, lens, nearest)
        })
        .into_iter()
        .sum();
    }
}

/// Writes into `room` the candidates `ours` of the agent at `qi` that lie within √r2 (m) of it, in
/// their order, and the squared distance to the closest into `nearest` (+∞ without any); returns how
/// many.
#[inline]
fn keep_within<const D: usize>(
    q: &[Vector<D>],
    qi: Vector<D>,
    r2: f64,
    ours: &[u32],
    room: &mut [u32],
    nearest: &mut f64,
) -> usize {
    let mut kept = 0;
    let mut closest = f64::INFINITY;
    // Written always, kept only within r: no branch on the distance to mispredict.
    for (k, &j) in ours.iter().enumerate() {
        let s2 = (q[j as usize] - qi).norm_squared();
        room[kept.min(k)] = j;
        kept += (s2 < r2) as usize;
        // A select (distances are never NaN here), not f64::min's NaN handling.
        closest = if s2 < closest { s2 } else { closest };
    }
    // The closest candidate is a neighbour if any candidate is.
    *nearest = if kept > 0 { closest } else { f64::INFINITY };
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded sequence in [0, 1): the acoustic links' counter-based draw, counting up.
    fn uniform(state: &mut u64) -> f64 {
        *state += 1;
        crate::random::uniform(7, *state, 0, 0, 0)
    }

    fn assert_lists_equal<const D: usize>(got: &Neighbours, q: &[Vector<D>], r: f64) {
        let brute = Neighbours::brute_force(q, r);
        for i in 0..q.len() {
            assert_eq!(got.of(i), brute.of(i), "agent {i}");
            // The closest neighbour: the lowest index at the smallest distance.
            let distance = |j: &u32| (q[*j as usize] - q[i]).norm_squared();
            let smallest = brute
                .of(i)
                .iter()
                .map(distance)
                .fold(f64::INFINITY, f64::min);
            let first = brute.of(i).iter().position(|j| distance(j) == smallest);
            assert_eq!(got.nearest_squared(i), smallest);
            assert_eq!(got.closest(i, q), first.map(|k| brute.of(i)[k] as usize));
        }
        assert_eq!(got.pair_count(), brute.pair_count());
    }

    #[test]
    fn verlet_lists_equal_brute_force_along_a_random_walk() {
        // 1,500 agents: two chunks, so the parallel filter is exercised too.
        let (n, r, mut seed) = (1_500, 5.0, 7u64);
        let mut q: Vec<Vector<3>> = (0..n)
            .map(|_| Vector([0.0; 3].map(|_| 45.0 * uniform(&mut seed))))
            .collect();
        let (mut lists, mut out) = (VerletLists::default(), Neighbours::default());
        let steps = 30;
        for step in 0..steps {
            lists.update(&q, r, &mut out);
            assert_lists_equal(&out, &q, r);
            // Mostly small moves, and now and then a jump far beyond the skin.
            let size = if step % 13 == 12 { 3.0 } else { 0.16 };
            for x in &mut q {
                for v in &mut x.0 {
                    *v += size * (uniform(&mut seed) - 0.5);
                }
            }
        }
        assert!(
            lists.rebuilds() > 4,
            "drift and jumps rebuild ({})",
            lists.rebuilds()
        );
        assert!(
            lists.rebuilds() < steps / 2,
            "small moves reuse ({})",
            lists.rebuilds()
        );
    }

    #[test]
    fn a_cell_holding_more_than_it_takes_leaves_the_lists_empty_and_says_so() {
        let r = 10.0;
        // MAX_PER_CELL agents in one cell (and a few elsewhere) are searched as usual.
        let mut q: Vec<Vector<2>> = (0..MAX_PER_CELL)
            .map(|k| Vector([1.0 + 8.0 * (k as f64) / (MAX_PER_CELL as f64), 5.0]))
            .collect();
        q.extend((0..10).map(|k| Vector([100.0 + 3.0 * k as f64, 0.0])));
        let mut out = Neighbours::default();
        assert_eq!(CellList::default().build(&q, r, &mut out), None);
        assert_lists_equal(&out, &q, r);
        // One more in that cell: no list is built, and the crowd is named by its first agent.
        q.push(Vector([2.5, 5.5]));
        let crowd = CellList::default().build(&q, r, &mut out).expect("crowded");
        assert_eq!(
            (crowd.agent, crowd.count, crowd.side),
            (0, MAX_PER_CELL + 1, r)
        );
        assert_eq!(crowd.at, vec![1.0, 5.0]);
        assert!((0..q.len()).all(|i| out.of(i).is_empty()) && out.pair_count() == 0);
        // The Verlet lists say so at every update until the crowd is gone.
        let (mut lists, mut out) = (VerletLists::default(), Neighbours::default());
        lists.update(&q, r / 1.2, &mut out);
        assert!(lists.crowded().is_some() && out.pair_count() == 0);
        q.truncate(MAX_PER_CELL);
        lists.update(&q, r / 1.2, &mut out);
        assert!(lists.crowded().is_none());
        assert_lists_equal(&out, &q, r / 1.2);
    }

    #[test]
    fn a_crowd_split_over_cells_is_searched() {
        // Twice MAX_PER_CELL agents astride a cell boundary: no cell holds more than it takes.
        let r = 10.0;
        let q: Vec<Vector<2>> = (0..2 * MAX_PER_CELL)
            .map(|k| Vector([if k % 2 == 0 { 9.9 } else { 10.1 }, 0.001 * k as f64]))
            .collect();
        let mut out = Neighbours::default();
        assert_eq!(CellList::default().build(&q, r, &mut out), None);
        assert_lists_equal(&out, &q, r);
    }

    #[test]
    fn the_closest_pair_beyond_a_range_is_that_of_brute_force() {
        let mut seed = 11u64;
        for n in [2, 3, 16, 200] {
            // Points at least 5 m apart: on a jittered lattice 6 m wide, and one far away.
            let mut q: Vec<Vector<3>> = (0..n)
                .map(|k| {
                    let jitter = |s: &mut u64| 0.4 * (uniform(s) - 0.5);
                    Vector([
                        6.0 * (k % 7) as f64 + jitter(&mut seed),
                        6.0 * (k / 7) as f64 + jitter(&mut seed),
                        0.0,
                    ])
                })
                .collect();
            q.push(Vector([1e6, -3e5, 2e4]));
            let mut want = (f64::INFINITY, 0, 0);
            for i in 0..q.len() {
                for j in i + 1..q.len() {
                    let d2 = (q[j] - q[i]).norm_squared();
                    if d2 < want.0 {
                        want = (d2, i, j);
                    }
                }
            }
            let (i, j, d) = closest_pair(&q, 5.0).unwrap();
            assert_eq!((i, j, d), (want.1, want.2, want.0.sqrt()), "n = {n}");
        }
        assert_eq!(closest_pair(&[Vector([0.0, 0.0])], 1.0), None);
    }

    #[test]
    fn a_small_swarm_tests_every_pair_at_every_step() {
        // Up to ALL_PAIRS_MAX agents every update is a search of every pair; one more keeps candidates.
        for n in [0, 1, 2, 10, ALL_PAIRS_MAX, ALL_PAIRS_MAX + 1] {
            let (r, mut seed) = (5.0, 3u64);
            let mut q: Vec<Vector<2>> = (0..n)
                .map(|_| Vector([0.0; 2].map(|_| 12.0 * uniform(&mut seed))))
                .collect();
            let (mut lists, mut out) = (VerletLists::default(), Neighbours::default());
            for _ in 0..20 {
                lists.update(&q, r, &mut out);
                assert_lists_equal(&out, &q, r);
                for x in &mut q {
                    for v in &mut x.0 {
                        *v += 0.4 * (uniform(&mut seed) - 0.5);
                    }
                }
            }
            let every = n <= ALL_PAIRS_MAX;
            assert_eq!(
                lists.rebuilds() == 20,
                every,
                "n = {n}: {}",
                lists.rebuilds()
            );
            lists.update(&q, -1.0, &mut out);
            assert_eq!(out.pair_count(), 0, "no range, no neighbours");
        }
    }

    /// `q` among ALL_PAIRS_MAX agents far from it and from each other, so the lists keep candidates.
    fn among_a_far_crowd(mut q: Vec<Vector<2>>, r: f64) -> Vec<Vector<2>> {
        q.extend((0..ALL_PAIRS_MAX).map(|k| Vector([1e4 + 3.0 * r * k as f64, 1e4])));
        q
    }

    #[test]
    fn candidates_cover_agents_closing_in_by_almost_the_skin() {
        let (r, mut lists, mut out) = (10.0, VerletLists::default(), Neighbours::default());
        let skin = SKIN * r;
        let mut q = among_a_far_crowd(vec![Vector([0.0, 0.0]), Vector([r + 0.9 * skin, 0.0])], r);
        lists.update(&q, r, &mut out);
        assert!(out.of(0).is_empty());
        // Each moves 0.48 of the skin toward the other: no rebuild, and now they are neighbours.
        q[0].0[0] += 0.48 * skin;
        q[1].0[0] -= 0.48 * skin;
        lists.update(&q, r, &mut out);
        assert_eq!(lists.rebuilds(), 1);
        assert_eq!(out.of(0), &[1]);
        // From beyond the skin, a larger move triggers a rebuild and finds them.
        let mut q = among_a_far_crowd(vec![Vector([0.0, 0.0]), Vector([r + 2.0 * skin, 0.0])], r);
        lists.update(&q, r, &mut out);
        q[1].0[0] -= 2.5 * skin;
        lists.update(&q, r, &mut out);
        assert_eq!(out.of(1), &[0]);
        // A new range or a different swarm size rebuilds too.
        lists.update(&q, 0.5 * r, &mut out);
        assert_lists_equal(&out, &q, 0.5 * r);
        q.push(Vector([1.0, 0.0]));
        lists.update(&q, r, &mut out);
        assert_lists_equal(&out, &q, r);
    }
}
