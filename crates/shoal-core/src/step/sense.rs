//! sense: what every AUV knows at the current state, as one percept per AUV, so that the stages after it
//! have a single path whatever the AUVs know:
//!
//! - **the truth**: its own state, and its neighbours within range as they are;
//! - **estimates** (drifting navigation): its own estimate, and its neighbours' estimates within range
//!   of its own;
//! - **what it heard** (acoustic links): its own state or estimate, and the states its neighbours last
//!   sent it, old and noisy.
//!
//! The true neighbour lists are found in any case, for the measures.

use super::Work;
use crate::acoustic::{Broadcast, Heard};
use crate::control::Neighbourhood;
use crate::metrics::Metrics;
use crate::navigation::Navigation;
use crate::neighbors::Neighbours;
use crate::safety::Seen;
use crate::state::State;
use crate::vector::Vector;
use crate::world::World;

pub(super) fn run<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    x: &mut Work<D>,
    _: &mut Metrics,
) {
    let (law, range) = (&w.law, w.sensing_range());
    let knows_truth = s.links.is_none() && s.navigation.is_none();
    // Commands given from outside (a policy's) take the law's place: its values would go unread.
    x.shares_formation = false;
    if knows_truth && !x.given {
        x.shares_formation = law.search_neighbours(
            &mut x.search,
            &s.q,
            &s.p,
            range,
            &mut x.neighbours,
            &mut x.shared,
        );
    } else {
        x.search.update(&s.q, range, &mut x.neighbours);
    }
    let uncertainty = s.navigation.as_ref().and_then(filter_room);
    let (q, p) = own_state(&s.q, &s.p, &s.navigation);
    match &mut s.links {
        Some(links) => {
            links.update(s.step, &s.q, Broadcast { q, p, uncertainty });
            let acceleration = w.filter.as_ref().map_or(0.0, |f| f.assumed_acceleration());
            x.heard.fill(links, s.step, w.dt, acceleration);
        }
        None if s.navigation.is_some() && !x.given => {
            x.shares_formation = law.search_neighbours(
                &mut x.believed_search,
                q,
                p,
                range,
                &mut x.believed,
                &mut x.shared,
            );
        }
        None if s.navigation.is_some() => {
            x.believed_search.update(q, range, &mut x.believed);
        }
        None => {}
    }
}

/// Each AUV's own position (m) and velocity (m/s) as it knows them: its estimates with drifting
/// navigation, else the truth.
fn own_state<'a, const D: usize>(
    q: &'a [Vector<D>],
    p: &'a [Vector<D>],
    navigation: &'a Option<Navigation<D>>,
) -> (&'a [Vector<D>], &'a [Vector<D>]) {
    match navigation {
        Some(nav) => (&nav.q, &nav.p),
        None => (q, p),
    }
}

/// The bounds (m) on the AUVs' position errors, when the filter keeps room for them.
fn filter_room<const D: usize>(nav: &Navigation<D>) -> Option<&[f64]> {
    nav.filter_uncertainty().then_some(&nav.uncertainty[..])
}

/// What every AUV knows at the current state, as the stages after sensing read it.
pub struct Percepts<'a, const D: usize> {
    /// Each AUV's own position (m) and velocity (m/s) as it knows them.
    pub q: &'a [Vector<D>],
    pub p: &'a [Vector<D>],
    /// The bound (m) on each AUV's position error that the filter keeps room for; None: exact.
    uncertainty: Option<&'a [f64]>,
    neighbours: Known<'a, D>,
    /// The lists of the positions the AUVs act on (their estimates, or the truth): the guidance keeps
    /// neighbours on one way with them.
    pub lists: &'a Neighbours,
}

/// How the AUVs know their neighbours.
enum Known<'a, const D: usize> {
    /// By lists over the swarm's own arrays, with the formation term's values the search computed,
    /// if it did.
    Lists {
        lists: &'a Neighbours,
        shared: Option<&'a [Vector<D>]>,
    },
    /// By what each has heard.
    Heard(&'a Heard<D>),
}

impl<'a, const D: usize> Percepts<'a, D> {
    /// What the AUVs of state `s` know, as the sense stage left it in `x`.
    pub fn of(s: &'a State<D>, x: &'a Work<D>) -> Self {
        Self::from_parts(&s.q, &s.p, &s.navigation, s.links.is_some(), x)
    }

    /// As [`Self::of`], from the parts of a state (so that a stage may write the others).
    pub(super) fn from_parts(
        q: &'a [Vector<D>],
        p: &'a [Vector<D>],
        navigation: &'a Option<Navigation<D>>,
        linked: bool,
        x: &'a Work<D>,
    ) -> Self {
        let (own_q, own_p) = own_state(q, p, navigation);
        let lists = if navigation.is_some() && !linked {
            &x.believed
        } else {
            &x.neighbours
        };
        let neighbours = if linked {
            Known::Heard(&x.heard)
        } else {
            Known::Lists {
                lists,
                shared: x.shares_formation.then(|| x.shared.formation()),
            }
        };
        Percepts {
            q: own_q,
            p: own_p,
            uncertainty: navigation.as_ref().and_then(filter_room),
            neighbours,
            lists,
        }
    }

    /// A swarm that knows the truth: at `q`, `p` with neighbour lists `lists` (and the formation term's
    /// value of every agent for them, if computed).
    pub fn truth(
        q: &'a [Vector<D>],
        p: &'a [Vector<D>],
        lists: &'a Neighbours,
        shared: Option<&'a [Vector<D>]>,
    ) -> Self {
        Percepts {
            q,
            p,
            uncertainty: None,
            neighbours: Known::Lists { lists, shared },
            lists,
        }
    }

    /// AUV i's neighbourhood, as the control law reads it.
    #[inline(always)]
    pub fn neighbourhood(&self, i: usize) -> Neighbourhood<'a, D> {
        match &self.neighbours {
            Known::Lists { lists, shared } => Neighbourhood::Swarm {
                index: i,
                q: self.q,
                p: self.p,
                lists,
                shared: *shared,
            },
            Known::Heard(heard) => {
                let range = heard.range(i);
                Neighbourhood::Listed {
                    q: &heard.q[range.clone()],
                    p: &heard.p[range],
                }
            }
        }
    }

    /// The bound (m) on AUV i's own position error.
    #[inline]
    pub fn uncertainty(&self, i: usize) -> f64 {
        self.uncertainty.map_or(0.0, |b| b[i])
    }

    /// AUV i's neighbours as the safety filter sees them; each listed neighbour j also as it moves along
    /// its guidance's heading at its own speed (`commanded[j]`, a REMUS's reference velocity, m/s, which
    /// its hull is still turning to) where that differs: the pair's barriers then hold for every course
    /// either of the two may take between hull and reference, the same in both AUVs' programs. With no
    /// `commanded` (empty), each once as it moves; a neighbour heard keeps what was heard of it.
    pub fn seen(&self, i: usize, commanded: &'a [Vector<D>]) -> impl Iterator<Item = Seen<D>> + '_ {
        let (listed, heard): (&[u32], &[Seen<D>]) = match &self.neighbours {
            Known::Lists { lists, .. } => (lists.of(i), &[]),
            Known::Heard(heard) => (&[], &heard.seen[heard.range(i)]),
        };
        let listed = listed.iter().flat_map(move |&j| {
            let j = j as usize;
            let (q, p) = (self.q[j], self.p[j]);
            let uncertainty = self.uncertainty(j);
            let turning = commanded
                .get(j)
                .map(|c| c.unit_or_zero() * p.norm())
                .filter(|t| (*t - p).norm() > 1e-9 * (1.0 + p.norm()));
            std::iter::once(Seen { q, p, uncertainty }).chain(turning.map(|p| Seen {
                q,
                p,
                uncertainty,
            }))
        });
        listed.chain(heard.iter().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbors::Neighbours;

    #[test]
    fn a_neighbour_still_turning_to_its_reference_is_seen_along_both_courses() {
        let q = [Vector([0.0, 0.0]), Vector([5.0, 0.0]), Vector([0.0, 5.0])];
        let p = [Vector([1.0, 0.0]), Vector([0.0, 0.8]), Vector([0.5, 0.0])];
        // AUV 1's reference has turned a quarter turn (and slowed); AUV 2's lies along its hull's course.
        let commanded = [Vector([1.0, 0.0]), Vector([-0.5, 0.0]), Vector([0.9, 0.0])];
        let lists = Neighbours::brute_force(&q, 10.0);
        let seen = Percepts::truth(&q, &p, &lists, None);
        let got: Vec<_> = seen.seen(0, &commanded).map(|s| (s.q, s.p)).collect();
        // AUV 1 along its hull and along its reference's heading at its own speed; AUV 2 once.
        assert_eq!(
            got,
            [(q[1], p[1]), (q[1], Vector([-0.8, 0.0])), (q[2], p[2])]
        );
        let plain: Vec<_> = seen.seen(0, &[]).map(|s| (s.q, s.p)).collect();
        assert_eq!(plain, [(q[1], p[1]), (q[2], p[2])]);
    }
}
