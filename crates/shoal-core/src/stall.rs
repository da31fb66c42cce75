//! No silent stall (docs/planning.md, "Stalls"): every AUV's progress toward its goal is watched, and
//! one that has not arrived and has gained less than `progress` m along its way over `window` s is
//! stalled. Stalled AUVs near each other are one stall event, reported with where, since when and its
//! likely cause (the narrowest passage on their way ahead: "in front of a 10.6 m gap between obstacles
//! 2 and 3"); with guidance the step's escape stage then tries to recover, by planning again with that
//! passage closed (see [`crate::planning::Guidance::replace_plan`]). A stall that lasts is examined again
//! after every further window without progress (what held it may have gone, or the AUV been carried
//! elsewhere); found held by another cause, its AUVs leave their event for a new one (from the same
//! `since_s`), and the old one ends; found held as before, the event stays one, its description (how many
//! AUVs hold it, which stall with it) brought up to date and a new recovery added to those tried. Only a
//! stall's first diagnosis closes a passage ([`Stalls::examined_before`]). What could not be recovered
//! is in the run's report; an AUV that is in at the end of the run is not stalled there, even if it came
//! in after the last check.
//!
//! Progress is measured along the AUV's way: the fall of the field's T between two checks under the
//! plan in force (with guidance), else of the straight distance to its goal. The checks run once a
//! second of simulated time, at fixed steps, in index order, so a run is the same for any thread
//! count; watching changes no trajectory.

use crate::error::{Result, Table};
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Stall detection as written in a world description (`"stall": {...}`); absent: its defaults.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StallSpec {
    /// The window (s), > 0: an AUV that gains less than `progress` along its way over this long is
    /// stalled.
    #[serde(default = "default_window")]
    pub window: f64,
    /// The least progress (m), > 0, over a window.
    #[serde(default = "default_progress")]
    pub progress: f64,
    /// Whether guidance recovers from a stall by planning again with the passage closed.
    #[serde(default = "default_recover")]
    pub recover: bool,
}

/// Default window (s).
pub const DEFAULT_WINDOW: f64 = 30.0;
/// Default least progress over a window (m).
pub const DEFAULT_PROGRESS: f64 = 2.0;
/// Interval between checks (s).
pub const CHECK_EVERY: f64 = 1.0;

fn default_window() -> f64 {
    DEFAULT_WINDOW
}

fn default_progress() -> f64 {
    DEFAULT_PROGRESS
}

fn default_recover() -> bool {
    true
}

impl Default for StallSpec {
    fn default() -> Self {
        StallSpec {
            window: DEFAULT_WINDOW,
            progress: DEFAULT_PROGRESS,
            recover: true,
        }
    }
}

impl StallSpec {
    /// Checks every value; errors name `stall.<field>`.
    pub fn validate(&self) -> Result<()> {
        let t = Table("stall");
        t.positive("window", self.window)?;
        t.positive("progress", self.progress)?;
        Ok(())
    }
}

/// One stall: which AUVs, where (their centroid when last examined, m), since when (s), its likely
/// cause (as last examined), what was done (each recovery tried, in turn, joined by "; then "), and when
/// it ended (s; None if it lasted to the end of the run).
#[derive(Clone, Debug, Serialize)]
pub struct StallEvent {
    pub auvs: Vec<u32>,
    pub position: Vec<f64>,
    pub since_s: f64,
    pub cause: String,
    pub recovery: String,
    pub ended_s: Option<f64>,
    /// What holds it, without the counts that change from window to window (see [`Cause::kind`]).
    #[serde(skip)]
    kind: String,
    /// The last recovery tried.
    #[serde(skip)]
    last_recovery: String,
}

/// The likely cause of a stall: what holds it (`kind`: which passage, or which sort of crowd; one lasting
/// stall is one event while its kind stays) and its description (`text`: with the counts and widths seen
/// at that examination).
#[derive(Clone, Debug, PartialEq)]
pub struct Cause {
    pub kind: String,
    pub text: String,
}

/// What stall detection reports: per AUV whether it was stalled at the end and since when (s; None if
/// not), and every stall event.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub stalled: Vec<bool>,
    pub stalled_since_s: Vec<Option<f64>>,
    pub events: Vec<StallEvent>,
}

/// Every AUV's watch.
#[derive(Clone, Debug)]
pub struct Stalls<const D: usize> {
    spec: StallSpec,
    /// Steps between checks.
    every: u64,
    dt: f64,
    /// Per AUV: where it was at the last check, the progress gained (m) since its window began, the step
    /// at which it began, the event it is stalled in, and the step at which it was last examined.
    last: Vec<Vector<D>>,
    gained: Vec<f64>,
    since: Vec<u64>,
    event: Vec<Option<u32>>,
    examined: Vec<u64>,
    pub events: Vec<StallEvent>,
}

impl<const D: usize> Stalls<D> {
    pub fn new(spec: &StallSpec, q: &[Vector<D>], dt: f64) -> Self {
        let n = q.len();
        Stalls {
            spec: spec.clone(),
            every: ((CHECK_EVERY / dt).round() as u64).max(1),
            dt,
            last: q.to_vec(),
            gained: vec![0.0; n],
            since: vec![0; n],
            event: vec![None; n],
            examined: vec![0; n],
            events: Vec::new(),
        }
    }

    pub fn spec(&self) -> &StallSpec {
        &self.spec
    }

    /// Whether AUV i's stall has been diagnosed already (it is being examined again).
    pub fn examined_before(&self, i: usize) -> bool {
        self.event[i].is_some()
    }

    /// Whether step `step` is one at which the AUVs are checked.
    pub fn checks(&self, step: u64) -> bool {
        step > 0 && step % self.every == 0
    }

    /// At a check (step `step`): each AUV's progress since the last one, `to_go(i, q)` being how far
    /// (m) AUV i at q still has to go along its way (None where that is not known: the straight distance
    /// to its goal `homes[i]` then) and `arrived[i]` whether it is within its safe area. Ends the stalls
    /// of AUVs that progress again or arrive. Returns the AUVs newly stalled and those whose stall has
    /// lasted another window since they were last examined, in index order.
    pub fn check(
        &mut self,
        step: u64,
        q: &[Vector<D>],
        homes: &[Vector<D>],
        arrived: impl Fn(usize) -> bool,
        to_go: impl Fn(usize, Vector<D>) -> Option<f64>,
    ) -> Vec<usize> {
        let window = (self.spec.window / self.dt).round() as u64;
        let mut newly = Vec::new();
        for i in 0..q.len() {
            let before = to_go(i, self.last[i]).zip(to_go(i, q[i]));
            let gain = match before {
                Some((a, b)) if a.is_finite() && b.is_finite() => a - b,
                _ => (self.last[i] - homes[i]).norm() - (q[i] - homes[i]).norm(),
            };
            self.last[i] = q[i];
            self.gained[i] = (self.gained[i] + gain).max(0.0);
            if arrived(i) || self.gained[i] >= self.spec.progress {
                self.gained[i] = 0.0;
                self.since[i] = step;
                if let Some(e) = self.event[i].take() {
                    self.end(e as usize, step);
                }
                continue;
            }
            let last = match self.event[i] {
                None => self.since[i],
                Some(_) => self.examined[i],
            };
            if step - last >= window {
                newly.push(i);
            }
        }
        newly
    }

    /// Records the stall of `auvs` (stalled since their windows began) at step `step`: where, the likely
    /// `cause`, the `recovery` tried. If some of them are in an event held by the same kind of cause (a
    /// stall examined again), that event goes on: all of them are in it, its description is the one seen
    /// now and a recovery other than the last is added; otherwise they leave their events for a new one.
    /// With `recovered` and a recovery new to an AUV, its watch starts again (a new way).
    pub fn record(
        &mut self,
        step: u64,
        q: &[Vector<D>],
        auvs: &[usize],
        cause: Cause,
        recovery: String,
        recovered: bool,
    ) {
        for &i in auvs {
            self.examined[i] = step;
        }
        let centre =
            auvs.iter().fold(Vector::<D>::ZERO, |a, &i| a + q[i]) * (1.0 / auvs.len() as f64);
        let since = auvs.iter().map(|&i| self.since[i]).min().unwrap_or(step) as f64 * self.dt;
        let going_on = auvs
            .iter()
            .filter_map(|&i| self.event[i])
            .filter(|&e| self.events[e as usize].kind == cause.kind)
            .min()
            .or_else(|| self.resumed(auvs, &cause.kind, since));
        let k = going_on.unwrap_or(self.events.len() as u32);
        for &i in auvs {
            let before = self.event[i].map(|e| self.events[e as usize].last_recovery.clone());
            if recovered && before.as_ref() != Some(&recovery) {
                // A new way: the event ends once they progress along it.
                self.gained[i] = 0.0;
            }
        }
        let left: Vec<u32> = auvs
            .iter()
            .filter_map(|&i| self.event[i].filter(|&e| e != k))
            .collect();
        for &i in auvs {
            self.event[i] = Some(k);
        }
        for e in left {
            self.end(e as usize, step);
        }
        let e = match going_on {
            Some(k) => &mut self.events[k as usize],
            None => {
                self.events.push(StallEvent {
                    auvs: Vec::new(),
                    position: Vec::new(),
                    since_s: since,
                    cause: String::new(),
                    recovery: String::new(),
                    ended_s: None,
                    kind: cause.kind.clone(),
                    last_recovery: String::new(),
                });
                self.events.last_mut().unwrap()
            }
        };
        for &i in auvs {
            if !e.auvs.contains(&(i as u32)) {
                e.auvs.push(i as u32);
            }
        }
        e.auvs.sort_unstable();
        e.position = centre.0.to_vec();
        e.since_s = e.since_s.min(since);
        e.cause = cause.text;
        if e.last_recovery != recovery {
            if !e.recovery.is_empty() {
                e.recovery.push_str("; then ");
            }
            e.recovery.push_str(&recovery);
            e.last_recovery = recovery;
        }
    }

    /// An event of some of `auvs` held by the same kind of cause that ended when this stall began (`since`,
    /// s): they crept forward by a window's progress and stalled again at once, which is the same stall
    /// going on. Reopened, so that a creeping AUV is one event, not one per window of creep.
    fn resumed(&mut self, auvs: &[usize], kind: &str, since: f64) -> Option<u32> {
        let e = self.events.iter().rposition(|e| {
            e.kind == kind
                && e.ended_s == Some(since)
                && e.auvs.iter().any(|&i| auvs.contains(&(i as usize)))
        })?;
        self.events[e].ended_s = None;
        Some(e as u32)
    }

    /// Ends event e at step `step` once none of its AUVs is stalled in it any more.
    fn end(&mut self, e: usize, step: u64) {
        if self.events[e].ended_s.is_none() && !self.event.contains(&Some(e as u32)) {
            self.events[e].ended_s = Some(step as f64 * self.dt);
        }
    }

    /// Groups `auvs` (indices) into stalls: AUVs within `range` (m) of each other, transitively.
    pub fn clusters(auvs: &[usize], q: &[Vector<D>], range: f64) -> Vec<Vec<usize>> {
        let mut group: Vec<usize> = (0..auvs.len()).collect();
        fn root(g: &mut [usize], mut a: usize) -> usize {
            while g[a] != a {
                g[a] = g[g[a]];
                a = g[a];
            }
            a
        }
        for a in 0..auvs.len() {
            for b in a + 1..auvs.len() {
                if (q[auvs[a]] - q[auvs[b]]).norm() <= range {
                    let (ra, rb) = (root(&mut group, a), root(&mut group, b));
                    group[ra.max(rb)] = ra.min(rb);
                }
            }
        }
        let mut out: Vec<Vec<usize>> = Vec::new();
        let mut index: Vec<Option<usize>> = vec![None; auvs.len()];
        for (a, &auv) in auvs.iter().enumerate() {
            let r = root(&mut group, a);
            let k = *index[r].get_or_insert_with(|| {
                out.push(Vec::new());
                out.len() - 1
            });
            out[k].push(auv);
        }
        out
    }

    /// What it reports at step `step`, `arrived[i]` being whether AUV i is within its safe area then:
    /// an AUV that has arrived since the last check is no longer stalled, and its event ends at `step`
    /// once none of its AUVs is left in it, as the next check would have found.
    pub fn report(&self, step: u64, arrived: impl Fn(usize) -> bool) -> Report {
        let mut now = self.clone();
        for i in 0..now.event.len() {
            if arrived(i) {
                if let Some(e) = now.event[i].take() {
                    now.end(e as usize, step);
                }
            }
        }
        Report {
            stalled: now.event.iter().map(Option::is_some).collect(),
            stalled_since_s: now
                .event
                .iter()
                .map(|e| e.map(|e| now.events[e as usize].since_s))
                .collect(),
            events: now.events,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cause whose kind is its text.
    fn cause(text: &str) -> Cause {
        Cause {
            kind: text.into(),
            text: text.into(),
        }
    }

    /// Two AUVs 100 m from their goal: one holds still, one closes in at 1 m/s. Checked once a second,
    /// only the one that holds still is stalled, once its window of no progress has passed.
    #[test]
    fn an_auv_that_holds_still_short_of_its_goal_is_stalled_after_the_window() {
        let dt = 0.5;
        let home = [Vector([100.0, 0.0]); 2];
        let mut q = vec![Vector([0.0, 0.0]), Vector([0.0, 10.0])];
        let mut stalls = Stalls::new(&StallSpec::default(), &q, dt);
        let mut first = None;
        for step in 1..=200u64 {
            q[1] = Vector([step as f64 * dt, 10.0]);
            if !stalls.checks(step) {
                continue;
            }
            let newly = stalls.check(step, &q, &home, |_| false, |_, _| None);
            if !newly.is_empty() {
                assert_eq!(newly, vec![0]);
                stalls.record(step, &q, &newly, cause("held"), "none".into(), false);
                first.get_or_insert(step as f64 * dt);
            }
        }
        assert_eq!(first, Some(DEFAULT_WINDOW));
        let report = stalls.report(200, |_| false);
        assert_eq!(report.stalled, vec![true, false]);
        assert_eq!(report.stalled_since_s, vec![Some(0.0), None]);
        assert_eq!(report.events.len(), 1);
        assert_eq!(report.events[0].ended_s, None);
    }

    /// A stall not recovered from is examined again after every further window: the same cause
    /// records nothing new; another cause (what held it has gone, or it was carried elsewhere) moves
    /// the AUV to a new event from the same start, and the old one ends.
    #[test]
    fn a_lasting_stall_is_examined_again_every_window() {
        let dt = 1.0;
        let home = [Vector([100.0, 0.0])];
        let q = vec![Vector([0.0, 0.0])];
        let mut stalls = Stalls::new(&StallSpec::default(), &q, dt);
        let mut examined = Vec::new();
        for step in 1..=100u64 {
            let newly = stalls.check(step, &q, &home, |_| false, |_, _| None);
            if newly.is_empty() {
                continue;
            }
            examined.push(step);
            let why = if step < 60 {
                "against obstacle 0"
            } else {
                "held among 3 AUVs"
            };
            stalls.record(step, &q, &newly, cause(why), "none".into(), false);
        }
        assert_eq!(examined, vec![30, 60, 90]);
        let report = stalls.report(100, |_| false);
        assert_eq!(report.events.len(), 2);
        assert_eq!(report.events[0].ended_s, Some(60.0));
        assert_eq!(report.events[1].cause, "held among 3 AUVs");
        assert_eq!(
            (report.events[1].since_s, report.events[1].ended_s),
            (0.0, None)
        );
        assert_eq!(report.stalled, vec![true]);
    }

    /// A run can end between two checks, once every AUV is in: one that was stalled and came in after
    /// the last check is not stalled at the end, and its event ends then, as the next check would have
    /// found; one still out stays stalled.
    #[test]
    fn an_auv_in_at_the_end_of_the_run_ends_its_stall_though_no_check_saw_it_arrive() {
        let dt = 1.0;
        let home = [Vector([100.0, 0.0]), Vector([0.0, 100.0])];
        let q = vec![Vector([0.0, 0.0]), Vector([0.0, 0.0])];
        let mut stalls = Stalls::new(&StallSpec::default(), &q, dt);
        for step in 1..=30u64 {
            let newly = stalls.check(step, &q, &home, |_| false, |_, _| None);
            if !newly.is_empty() {
                stalls.record(step, &q, &newly[..1], cause("held"), "none".into(), false);
                stalls.record(
                    step,
                    &q,
                    &newly[1..],
                    cause("pressed"),
                    "none".into(),
                    false,
                );
            }
        }
        assert_eq!(stalls.report(30, |_| false).events[0].ended_s, None);
        // Step 30.5 (between checks): AUV 0 is in.
        let report = stalls.report(31, |i| i == 0);
        assert_eq!(report.stalled, vec![false, true]);
        assert_eq!(report.stalled_since_s, vec![None, Some(0.0)]);
        let ended: Vec<_> = report.events.iter().map(|e| e.ended_s).collect();
        assert_eq!(ended, vec![Some(31.0), None]);
        // Only the report says so: the watch goes on as it was.
        assert!(stalls.examined_before(0));
    }

    /// One stall that lasts, held by the same kind of cause, is one event however the counts in its
    /// description change from window to window (it once made a new event at each: "held among 6",
    /// then 7, 8, ...): its description is the last seen, an AUV that joins it is in it, and each new
    /// recovery is added to the ones tried.
    #[test]
    fn a_lasting_stall_whose_counts_change_is_one_event() {
        let dt = 1.0;
        let home = [Vector([100.0, 0.0]), Vector([100.0, 5.0])];
        let q = vec![Vector([0.0, 0.0]), Vector([0.0, 5.0])];
        let mut stalls = Stalls::new(&StallSpec::default(), &q, dt);
        let mut examined = 0;
        for step in 1..=150u64 {
            let newly = stalls.check(step, &q, &home, |_| false, |_, _| None);
            if newly.is_empty() {
                continue;
            }
            examined += 1;
            // AUV 1 is found stalled with AUV 0 from the second examination on.
            let auvs: Vec<usize> = newly
                .into_iter()
                .filter(|&i| i == 0 || step >= 60)
                .collect();
            if auvs.is_empty() {
                continue;
            }
            let held = Cause {
                kind: "held among settled AUVs".into(),
                text: format!("held among {} AUVs", 5 + step / 30),
            };
            let recovery = if step < 90 { "let through" } else { "none" };
            stalls.record(step, &q, &auvs, held, recovery.into(), true);
        }
        assert!(examined >= 5);
        let report = stalls.report(150, |_| false);
        assert_eq!(report.events.len(), 1, "{:?}", report.events);
        let e = &report.events[0];
        assert_eq!(e.auvs, vec![0, 1]);
        assert_eq!((e.since_s, e.ended_s), (0.0, None));
        assert_eq!(e.cause, "held among 10 AUVs");
        assert_eq!(e.recovery, "let through; then none");
        assert_eq!(report.stalled, vec![true, true]);
    }

    /// An AUV held against an obstacle that creeps forward a window's progress and is held again at once
    /// is one stall (a user's AUV held 670 s against one obstacle was five events); held by something
    /// else after the creep, it is a new one.
    #[test]
    fn a_creeping_stall_is_one_event_unless_its_cause_changes() {
        for (after, events) in [("against obstacle 0", 1), ("held among 3 AUVs", 2)] {
            let dt = 1.0;
            let home = [Vector([100.0, 0.0])];
            let mut q = vec![Vector([0.0, 0.0])];
            let mut stalls = Stalls::new(&StallSpec::default(), &q, dt);
            for step in 1..=150u64 {
                if step == 45 {
                    q[0] = Vector([3.0, 0.0]); // crept 3 m: more than the window's 2 m
                }
                let newly = stalls.check(step, &q, &home, |_| false, |_, _| None);
                if !newly.is_empty() {
                    let why = if step < 45 {
                        "against obstacle 0"
                    } else {
                        after
                    };
                    stalls.record(step, &q, &newly, cause(why), "none".into(), false);
                }
            }
            let report = stalls.report(150, |_| false);
            assert_eq!(report.events.len(), events, "{:?}", report.events);
            assert_eq!(report.events[0].since_s, 0.0);
            let last = report.events.last().unwrap();
            assert_eq!((last.cause.as_str(), last.ended_s), (after, None));
        }
    }

    #[test]
    fn neighbours_stalled_together_are_one_stall() {
        let q = [Vector([0.0, 0.0]), Vector([5.0, 0.0]), Vector([100.0, 0.0])];
        let groups = Stalls::<2>::clusters(&[0, 1, 2], &q, 8.4);
        assert_eq!(groups, vec![vec![0, 1], vec![2]]);
    }
}
