//! Fixed-radius neighbour search with a hashed cell list, rebuilt every step in O(N).
//!
//! Space is cut into cubes of side r; agent i's neighbours are among the 3^D cells around its own.
//! Cells are hashed into a table of about 2N buckets, so memory stays O(N) however widely the swarm is
//! spread; a hash collision only adds candidates, which the distance test removes. Each agent's list is
//! sorted by index, so sums over neighbours run in the same order as a brute-force search.

use crate::grid::{around, cell_of, hash};
use crate::vector::Vector;
use rayon::prelude::*;

/// Neighbour lists in compressed form: the neighbours of agent i are `ids[offsets[i]..offsets[i + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    offsets: Vec<usize>,
    ids: Vec<u32>,
}

impl Neighbours {
    /// Neighbours of agent i, in increasing index order.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        if self.offsets.is_empty() {
            return &[];
        }
        &self.ids[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Total number of (ordered) neighbour pairs.
    pub fn pair_count(&self) -> usize {
        self.ids.len()
    }

    /// Storage index of j in agent i's list (j must be a neighbour of i).
    #[inline]
    pub fn entry_of(&self, i: usize, j: u32) -> usize {
        self.offsets[i]
            + self
                .of(i)
                .binary_search(&j)
                .expect("neighbour lists are symmetric")
    }

    /// Where agent i's list starts in storage order.
    #[inline]
    pub fn offset(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// `values` (one per stored entry) cut into one mutable slice per agent, aligned with [`Self::of`].
    pub fn split_per_agent<'a, T>(&self, mut values: &'a mut [T]) -> Vec<&'a mut [T]> {
        let mut out = Vec::with_capacity(self.offsets.len().saturating_sub(1));
        for w in self.offsets.windows(2) {
            let (head, tail) = values.split_at_mut(w[1] - w[0]);
            out.push(head);
            values = tail;
        }
        out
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
    }
}

/// Reusable buffers of the cell list, so a step allocates nothing once warmed up.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    bucket_of: Vec<u32>,
    bucket_start: Vec<u32>,
    fill: Vec<u32>,
    sorted: Vec<u32>,
}

const CHUNK: usize = 1024;

/// Neighbour ids of a chunk of agents, and (agent, count) for each list, in the chunk's order.
type ListsOfChunk = (Vec<u32>, Vec<(u32, u32)>);

/// Up to this many agents, testing every pair is cheaper than hashing cells (and gives the same lists).
const BRUTE_FORCE_MAX: usize = 48;

impl CellList {
    /// Rebuilds `out` with the neighbours of every agent within range `r` (m); `r ≤ 0` gives empty lists.
    pub fn build<const D: usize>(&mut self, q: &[Vector<D>], r: f64, out: &mut Neighbours) {
        let n = q.len();
        out.offsets.clear();
        out.ids.clear();
        if r <= 0.0 || n == 0 {
            out.offsets.resize(n + 1, 0);
            return;
        }
        if n <= BRUTE_FORCE_MAX {
            out.fill_brute_force(q, r);
            return;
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
        let parts: Vec<ListsOfChunk> = if n < crate::control::PARALLEL_MIN_AGENTS {
            vec![run(0..n)]
        } else {
            (0..n.div_ceil(CHUNK))
                .into_par_iter()
                .map(|c| run(c * CHUNK..((c + 1) * CHUNK).min(n)))
                .collect()
        };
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
    }
}
