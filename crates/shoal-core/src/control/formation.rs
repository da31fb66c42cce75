//! Formation term u^α (Olfati-Saber Algorithm 1; docs/model.md §3.1, paper Eq. 12 corrected).

use super::term::{CompiledTerm, TermSpec};
use super::Agent;
use crate::error::{Result, Table};
use crate::neighbors::Neighbours;
use crate::obstacles::ObstacleModel;
use crate::potentials::{PairAction, SigmaNorm};
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// `u_i^α = c1α Σ_{j∈N_i} φ_α(‖q_j−q_i‖_σ) n_ij + c2α Σ_{j∈N_i} a_ij (p_j − p_i)`.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Formation {
    /// Gradient gain c1α (1/s² per unit of φ_α), ≥ 0. Raising it stiffens the lattice.
    pub c1_alpha: f64,
    /// Velocity-consensus gain c2α (1/s), ≥ 0. Raising it aligns neighbours' velocities faster.
    pub c2_alpha: f64,
    /// σ-norm parameter ε, in (0, 1].
    pub epsilon: f64,
    /// Lattice spacing d (m), > 0: the distance neighbours settle at.
    pub d: f64,
    /// Interaction range r (m), > d: agents closer than r are neighbours.
    pub r: f64,
    /// Bump-function knee h, in (0, 1).
    pub h: f64,
    /// Action-function a (1/s² per σ-unit), 0 < a ≤ b: attraction strength.
    pub a: f64,
    /// Action-function b, ≥ a: repulsion strength.
    pub b: f64,
}

impl TermSpec for Formation {
    type Compiled = CompiledFormation;

    fn validate(&self, key: &str) -> Result<()> {
        let t = Table(key);
        t.at_least("c1_alpha", self.c1_alpha, 0.0)?;
        t.at_least("c2_alpha", self.c2_alpha, 0.0)?;
        t.positive("epsilon", self.epsilon)?;
        if self.epsilon > 1.0 {
            return Err(t.invalid("epsilon", self.epsilon, "must be in (0, 1]"));
        }
        t.positive("d", self.d)?;
        t.positive("r", self.r)?;
        if self.d >= self.r {
            return Err(t.invalid(
                "d",
                self.d,
                format!(
                    "the lattice spacing d must be smaller than the interaction range r = {}",
                    self.r
                ),
            ));
        }
        t.between("h", self.h, 0.0, 1.0)?;
        t.positive("a", self.a)?;
        t.positive("b", self.b)?;
        if self.a > self.b {
            return Err(t.invalid("a", self.a, format!("must satisfy 0 < a ≤ b = {}", self.b)));
        }
        Ok(())
    }

    fn compile<const D: usize>(&self, _obstacles: &[ObstacleModel<D>]) -> CompiledFormation {
        CompiledFormation {
            c1: self.c1_alpha,
            c2: self.c2_alpha,
            sigma: SigmaNorm::new(self.epsilon),
            r_squared: self.r * self.r,
            action: PairAction::new(self.epsilon, self.d, self.r, self.h, self.a, self.b),
        }
    }

    fn interaction_range(&self) -> f64 {
        self.r
    }
}

#[derive(Clone, Debug)]
pub struct CompiledFormation {
    c1: f64,
    c2: f64,
    sigma: SigmaNorm,
    r_squared: f64,
    action: PairAction,
}

/// One neighbour pair's part of the formation term, `a_ij` and `φ_α(‖q_j − q_i‖_σ) n_ij`.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PairPart<const D: usize> {
    a: f64,
    gradient: Vector<D>,
}

impl CompiledFormation {
    /// The part of the pair with separation `z = q_j − q_i` (m); zeros beyond r. For (j, i) it is
    /// `a_ij` and the negated gradient, bit for bit, since everything is computed from `q_j − q_i`,
    /// whose negation is exact: Σ_i u_i^α gradient parts cancel pairwise.
    #[inline]
    fn pair<const D: usize>(&self, z: Vector<D>) -> PairPart<D> {
        let n2 = z.norm_squared();
        if n2 >= self.r_squared {
            return PairPart::default();
        }
        self.pair_within(z, n2)
    }

    /// [`Self::pair`] of a separation `z` within r, `n2` its squared norm (m²).
    #[inline(always)]
    fn pair_within<const D: usize>(&self, z: Vector<D>, n2: f64) -> PairPart<D> {
        let root = self.sigma.root(n2);
        let (a, phi_alpha) = self.action.at(self.sigma.value(root));
        PairPart {
            a,
            gradient: SigmaNorm::gradient(z, root) * phi_alpha,
        }
    }

    /// u_i^α of the agent at `qi`, `pi` (m, m/s) among the neighbour states `neighbours`, summed in
    /// their order: the one sum every path takes (its own evaluation, and the values a swarm's search
    /// computes), so that they agree bit for bit.
    #[inline(always)]
    fn sum<const D: usize>(
        &self,
        qi: Vector<D>,
        pi: Vector<D>,
        neighbours: impl Iterator<Item = (Vector<D>, Vector<D>)>,
    ) -> Vector<D> {
        let mut gradient = Vector::ZERO;
        let mut consensus = Vector::ZERO;
        for (qj, pj) in neighbours {
            let z = qj - qi;
            let n2 = z.norm_squared();
            // A neighbour beyond r adds zeros, which change no sum (one that starts at +0 is never −0):
            // left out before its velocity is read (a list longer than r, a safety filter's, costs less).
            if n2 >= self.r_squared {
                continue;
            }
            let part = self.pair_within(z, n2);
            gradient += part.gradient;
            consensus += (pj - pi) * part.a;
        }
        gradient * self.c1 + consensus * self.c2
    }

    /// u_i^α of agent i of a swarm at positions `q` (m) and velocities `p` (m/s) whose neighbours are
    /// `ids` (in the order its sum runs).
    #[inline]
    pub(crate) fn value_of<const D: usize>(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        i: usize,
        ids: &[u32],
    ) -> Vector<D> {
        let neighbours = ids.iter().map(|&j| (q[j as usize], p[j as usize]));
        self.sum(q[i], p[i], neighbours)
    }
}

impl CompiledFormation {
    /// u_i^α of every agent of a swarm at positions `q` (m) and velocities `p` (m/s) with neighbour
    /// lists `lists` (sorted, symmetric), into `values`, in one pass over the agents: each pair's part
    /// is computed once, at (i, j) with j > i, kept in `parts` (one per storage slot) and taken,
    /// negated (see [`Self::pair`]), at (j, i). Each agent sums in its list's order: the same bits as
    /// [`Self::value_of`] for every agent, at about half the pairs' work.
    pub(crate) fn values_pairwise<const D: usize>(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        lists: &Neighbours,
        values: &mut Vec<Vector<D>>,
        parts: &mut Vec<PairPart<D>>,
    ) {
        values.clear();
        parts.clear();
        parts.resize(lists.slots(), PairPart::default());
        for (i, (&qi, &pi)) in q.iter().zip(p).enumerate() {
            let base = lists.slot(i);
            let (mut gradient, mut consensus) = (Vector::ZERO, Vector::ZERO);
            for (k, &j) in lists.of(i).iter().enumerate() {
                let j = j as usize;
                // The part of (j, i), at i's place in j's list, which came first.
                let earlier = (j < i)
                    .then(|| lists.of(j).binary_search(&(i as u32)).ok())
                    .flatten();
                let part = match earlier {
                    Some(place) => {
                        let part = parts[lists.slot(j) + place];
                        PairPart {
                            a: part.a,
                            gradient: -part.gradient,
                        }
                    }
                    None => self.pair(q[j] - qi),
                };
                parts[base + k] = part;
                gradient += part.gradient;
                consensus += (p[j] - pi) * part.a;
            }
            values.push(gradient * self.c1 + consensus * self.c2);
        }
    }
}

impl CompiledTerm for CompiledFormation {
    #[inline]
    fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        match agent.shared {
            Some(values) => values[agent.index],
            None => self.sum(agent.q, agent.p, agent.neighbours()),
        }
    }
}
