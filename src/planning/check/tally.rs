//! What the feasibility pass keeps of the states it has checked: the worst violation per
//! check and the margins. Stretches of states are checked apart (in parallel) and their
//! tallies merged in plan order into exactly the tally of one pass over all of them.

use super::continuous::CLEARANCE_REPORT_CAP_M;
use super::kind::Check;
use super::report::{FeasibilityReport, Violation};
use crate::trajectory::{Sample, SegmentSummary};

/// The worst violation per check and the margins over a stretch of checked states.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tally {
    /// At most one violation per check: the first state where its amount was largest.
    worst: Vec<Violation>,
    /// Smallest σ_min(J) on the task lines [-].
    pub min_sigma: f64,
    /// Smallest normal force of a wheel edge [N].
    pub min_edge: f64,
    /// Largest deviation of the tool from its task line [m].
    pub max_dev: f64,
    /// Smallest certified robot–world distance [m].
    pub min_clearance: f64,
}

impl Default for Tally {
    /// The tally of no state: the identity of [`Tally::merge`].
    fn default() -> Self {
        Self {
            worst: Vec::new(),
            min_sigma: f64::INFINITY,
            min_edge: f64::INFINITY,
            max_dev: 0.0,
            min_clearance: f64::INFINITY,
        }
    }
}

impl Tally {
    /// Count a violation of `check` by `amount` at plan sample `sample` (state `s`, of the
    /// segment `s.segment` of `summaries`); keep it if it is the largest of its check so far.
    pub fn record(
        &mut self,
        summaries: &[SegmentSummary],
        check: Check,
        amount: f64,
        sample: usize,
        s: &Sample,
        detail: String,
    ) {
        let seg = &summaries[s.segment];
        self.keep(Violation {
            check,
            amount,
            unit: check.unit().into(),
            task: seg.task,
            segment: s.segment,
            kind: seg.kind,
            sample,
            t_s: s.t_s,
            detail,
            samples_violating: 1,
        });
    }

    /// Add `v` (standing for `v.samples_violating` violations after those tallied so far):
    /// it replaces the kept violation of its check only if its amount is strictly larger,
    /// so that the earliest of equal amounts stays.
    fn keep(&mut self, v: Violation) {
        match self.worst.iter_mut().find(|w| w.check == v.check) {
            Some(w) => {
                let count = w.samples_violating + v.samples_violating;
                if v.amount > w.amount {
                    *w = v;
                }
                w.samples_violating = count;
            }
            None => self.worst.push(v),
        }
    }

    /// The tally of this stretch followed by `later`.
    pub fn merge(&mut self, later: Tally) {
        for v in later.worst {
            self.keep(v);
        }
        self.min_sigma = self.min_sigma.min(later.min_sigma);
        self.min_edge = self.min_edge.min(later.min_edge);
        self.max_dev = self.max_dev.max(later.max_dev);
        self.min_clearance = self.min_clearance.min(later.min_clearance);
    }

    /// The report over `samples_checked` states that had to keep `required_clearance_m`;
    /// violations in the order of [`Check`].
    pub fn into_report(
        mut self,
        samples_checked: usize,
        required_clearance_m: f64,
    ) -> FeasibilityReport {
        self.worst.sort_by_key(|v| v.check as u8);
        let finite_or_zero = |x: f64| if x.is_finite() { x } else { 0.0 };
        FeasibilityReport {
            feasible: self.worst.is_empty(),
            samples_checked,
            violations: self.worst,
            min_sigma_on_task_lines: finite_or_zero(self.min_sigma),
            min_edge_force_n: finite_or_zero(self.min_edge),
            max_task_line_deviation_m: self.max_dev,
            min_clearance_m: Some(self.min_clearance.min(CLEARANCE_REPORT_CAP_M)),
            required_clearance_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::SegmentKind;
    use proptest::prelude::*;

    fn sample(segment: usize, t_s: f64) -> Sample {
        Sample {
            t_s,
            platform: Default::default(),
            platform_velocity: Default::default(),
            platform_acceleration: Default::default(),
            q: Default::default(),
            qd: Default::default(),
            qdd: Default::default(),
            tool_position_m: Default::default(),
            tool_zyz_rad: Default::default(),
            power_arm_w: 0.0,
            power_platform_w: 0.0,
            segment,
        }
    }

    fn summaries() -> Vec<SegmentSummary> {
        (0..3)
            .map(|k| SegmentSummary {
                task: k,
                kind: SegmentKind::PlatformMove,
                start_s: 0.0,
                duration_s: 1.0,
                energy: Default::default(),
                lower_bound_j: 0.0,
                min_clearance_m: None,
                samples: [0, 1],
            })
            .collect()
    }

    /// One recorded state: (check, amount, segment), or a margin update.
    #[derive(Debug, Clone)]
    enum Event {
        Violation(Check, f64, usize),
        Margins(f64, f64, f64, f64),
    }

    fn apply(t: &mut Tally, summaries: &[SegmentSummary], k: usize, e: &Event) {
        match *e {
            Event::Violation(check, amount, segment) => {
                let s = sample(segment, k as f64);
                t.record(summaries, check, amount, k, &s, format!("state {k}"));
            }
            Event::Margins(sigma, edge, dev, clearance) => {
                t.min_sigma = t.min_sigma.min(sigma);
                t.min_edge = t.min_edge.min(edge);
                t.max_dev = t.max_dev.max(dev);
                t.min_clearance = t.min_clearance.min(clearance);
            }
        }
    }

    fn event() -> impl Strategy<Value = Event> {
        let check = prop_oneof![
            Just(Check::Tipping),
            Just(Check::JointLimits),
            Just(Check::Clearance)
        ];
        // Few distinct amounts, so that ties occur.
        let amount = (1u32..4).prop_map(|a| f64::from(a) * 0.5);
        prop_oneof![
            (check, amount, 0usize..3).prop_map(|(c, a, s)| Event::Violation(c, a, s)),
            (0.0..1.0f64, 0.0..100.0f64, 0.0..0.01f64, 0.0..0.6f64)
                .prop_map(|(a, b, c, d)| Event::Margins(a, b, c, d)),
        ]
    }

    proptest! {
        #[test]
        fn tallies_of_consecutive_stretches_merge_into_the_tally_of_one_pass(
            events in proptest::collection::vec(event(), 0..60),
            cuts in proptest::collection::vec(0usize..60, 0..5),
        ) {
            let summaries = summaries();
            let mut whole = Tally::default();
            for (k, e) in events.iter().enumerate() {
                apply(&mut whole, &summaries, k, e);
            }
            let mut bounds: Vec<usize> = cuts.into_iter().map(|c| c.min(events.len())).collect();
            bounds.push(0);
            bounds.push(events.len());
            bounds.sort_unstable();
            let mut merged = Tally::default();
            for w in bounds.windows(2) {
                let mut part = Tally::default();
                for (k, e) in events.iter().enumerate().take(w[1]).skip(w[0]) {
                    apply(&mut part, &summaries, k, e);
                }
                merged.merge(part);
            }
            prop_assert_eq!(merged.into_report(events.len(), 0.02), whole.into_report(events.len(), 0.02));
        }
    }

    #[test]
    fn the_earliest_of_equal_worst_amounts_is_kept_and_every_violation_counted() {
        let summaries = summaries();
        let s = |segment: usize| sample(segment, 0.0);
        let mut first = Tally::default();
        first.record(&summaries, Check::Tipping, 2.0, 4, &s(0), "a".into());
        let mut second = Tally::default();
        second.record(&summaries, Check::Tipping, 1.0, 7, &s(1), "b".into());
        second.record(&summaries, Check::Tipping, 2.0, 9, &s(2), "c".into());
        first.merge(second);
        let report = first.into_report(10, 0.02);
        assert!(!report.feasible);
        let v = &report.violations[0];
        assert_eq!(
            (v.sample, v.segment, v.task, v.samples_violating),
            (4, 0, 0, 3)
        );
        assert_eq!(v.detail, "a");
        assert_eq!(report.min_clearance_m, Some(CLEARANCE_REPORT_CAP_M));
    }
}
