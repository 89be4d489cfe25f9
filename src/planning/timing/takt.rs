//! Least energy within a takt time: every segment's duration as a decision.
//!
//! A segment's path and time-law shape are kept; its duration `T` chooses the law: the
//! time-optimal law ([`crate::planning::time_optimal_law`]; for a robot that leaves a limit unstated,
//! the shape at its shortest admissible duration) slowed uniformly to `T`, or, where it keeps
//! the robot's limits and the tipping margin ([`crate::planning::min_time_scale`]), the shape scaled
//! uniformly to `T` if it draws less energy — a uniform slow-down of an admissible law stays admissible,
//! because velocities scale by `1/k`, accelerations by `1/k²` and forces from their static
//! value by `1/k²` (see [`super::scaling`]). The fastest admissible `T` is that of the
//! time-optimal law.
//!
//! Durations are allocated by marginal energy: a move without regeneration pays its
//! kinetic energy on the way up and again on the way down, so its energy is close to
//! `g + κ/T²`; with `κ` fitted per segment at its current duration the Lagrangian
//! `Σ (g_i + κ_i/T_i²) + λ Σ T_i` gives `T_i = max(T_i,min, (2κ_i/λ)^{1/3})`, and `λ` is
//! chosen so that the durations fill the budget. The fit is repeated at the new durations;
//! the allocation with the least evaluated energy is kept. A segment whose energy does not
//! fall with time keeps its shortest duration, so a plan never spends time that costs energy:
//! the cycle may end before the takt.

use super::pareto::{ParetoCurve, ParetoPoint};
use super::scaling::{TIMING_SAMPLES, min_time_scale, q_hints, scaled};
use super::topp::time_optimal_law;
use crate::dynamics::ScaledEnergy;
use crate::job::Job;
use crate::planning::error::PlanError;
use crate::robot::RobotData;
use crate::trajectory::{Segment, segment_energy, segment_scaled_energy};
use nalgebra::Vector6;

/// Rounds of fitting and allocating.
const ROUNDS: usize = 4;
/// Factor of the second duration of each fit.
const FIT_STRETCH: f64 = 1.25;

/// One segment's laws as a function of its duration.
#[derive(Debug, Clone)]
pub struct DurationLaws {
    /// The segment with its own shape.
    shaped: Segment,
    /// Shortest duration at which the shape keeps the limits [s].
    shaped_min_s: f64,
    /// The time-optimal law on the same path.
    fastest: Segment,
    /// Arm configuration before the segment.
    hint: Vector6<f64>,
    /// The energies of `shaped` slowed from `shaped_min_s` on and of `fastest` slowed from
    /// [`Self::fastest_s`] on (`None`: evaluated segment by segment).
    shaped_energy: Option<ScaledEnergy>,
    fastest_energy: Option<ScaledEnergy>,
}

impl DurationLaws {
    fn new(
        job: &Job,
        data: &mut RobotData,
        segment: &Segment,
        hint: &Vector6<f64>,
        k: usize,
    ) -> Result<Self, PlanError> {
        let named = |reason: String| PlanError::Segment {
            segment: k,
            task: segment.task,
            kind: segment.kind,
            reason,
        };
        let time_optimal = |data: &mut RobotData| {
            let mut fastest = *segment;
            fastest.time_law = time_optimal_law(job, data, segment, hint)
                .map_err(|e| named(format!("no time-optimal law: {e}")))?;
            Ok::<_, PlanError>(fastest)
        };
        let (shaped, shaped_min_s, fastest) = if segment.time_law.is_profile() {
            let fastest = time_optimal(data)?;
            (fastest, fastest.time_law.duration_s(), fastest)
        } else {
            let scale = min_time_scale(job, data, segment, TIMING_SAMPLES, hint)
                .map_err(|e| named(format!("no duration keeps the robot's limits: {e}")))?;
            // The time-optimal law only where every limit is stated: elsewhere nothing bounds
            // its speed where a path leaves or reaches its ends, and the fastest law is the
            // shape itself at the shortest duration the stated limits and tipping allow.
            let fastest = if job.robot().limits.unstated().is_empty() {
                time_optimal(data)?
            } else {
                scaled(segment, scale)
            };
            (*segment, scale * segment.time_law.duration_s(), fastest)
        };
        let fastest_s = fastest.time_law.duration_s().min(shaped_min_s);
        let model = job.robot().as_ref();
        let mut table = |base: &Segment, from_s: f64| {
            segment_scaled_energy(model, data, base, hint, from_s / base.time_law.duration_s())
                .map_err(|e| named(format!("no energy: {e}")))
        };
        let shaped_energy = table(&shaped, shaped_min_s)?;
        let fastest_energy = table(&fastest, fastest_s)?;
        Ok(DurationLaws {
            shaped,
            shaped_min_s,
            fastest,
            hint: *hint,
            shaped_energy,
            fastest_energy,
        })
    }

    /// Shortest admissible duration [s].
    pub fn fastest_s(&self) -> f64 {
        self.fastest.time_law.duration_s().min(self.shaped_min_s)
    }

    /// The segment run in `duration_s` (at least [`Self::fastest_s`]) and its energy [J]:
    /// of the laws admissible at that duration — the time-optimal law slowed down, and the
    /// shape scaled once the duration allows it — the one drawing less energy, so that a
    /// longer duration never costs more than the slowed law of a shorter one.
    fn at(&self, job: &Job, data: &mut RobotData, duration_s: f64) -> (Segment, f64) {
        let model = job.robot().as_ref();
        let t = duration_s.max(self.fastest_s());
        let mut energy = |base: &Segment, table: &Option<ScaledEnergy>| {
            let k = t / base.time_law.duration_s();
            let segment = scaled(base, k);
            let e = match table {
                Some(table) => table.energy(k).total_j(),
                None => segment_energy(model, data, &segment, &self.hint)
                    .map_or(f64::INFINITY, |e| e.total_j()),
            };
            (segment, e)
        };
        let slowed = energy(&self.fastest, &self.fastest_energy);
        if t < self.shaped_min_s {
            return slowed;
        }
        let shaped = energy(&self.shaped, &self.shaped_energy);
        if shaped.1 <= slowed.1 { shaped } else { slowed }
    }

    fn energy_j(&self, job: &Job, data: &mut RobotData, duration_s: f64) -> f64 {
        self.at(job, data, duration_s).1
    }
}

/// The laws of every segment of a plan.
pub fn duration_laws(job: &Job, segments: &[Segment]) -> Result<Vec<DurationLaws>, PlanError> {
    let hints = q_hints(job, segments)?;
    let mut data = job.robot().create_data();
    segments
        .iter()
        .zip(&hints)
        .enumerate()
        .map(|(k, (s, h))| DurationLaws::new(job, &mut data, s, h, k))
        .collect()
}

/// The fastest cycle time of the laws [s].
pub fn fastest_cycle_s(laws: &[DurationLaws]) -> f64 {
    laws.iter().map(DurationLaws::fastest_s).sum()
}

/// The durations `max(lo_i, (2κ_i/λ)^{1/3})` whose sum is `budget_s` (or the shortest ones
/// where no segment gains from time).
fn fill(lo: &[f64], kappa: &[f64], budget_s: f64) -> Vec<f64> {
    let at = |lambda: f64| -> Vec<f64> {
        lo.iter()
            .zip(kappa)
            .map(|(&l, &k)| {
                if k > 0.0 {
                    l.max((2.0 * k / lambda).cbrt())
                } else {
                    l
                }
            })
            .collect()
    };
    let total = |t: &[f64]| t.iter().sum::<f64>();
    if kappa.iter().all(|&k| k <= 0.0) {
        return lo.to_vec();
    }
    // Σ T(λ) falls with λ; bisect log λ.
    let (mut a, mut b) = (-60.0f64, 60.0f64);
    if total(&at(a.exp2())) <= budget_s {
        return at(a.exp2());
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if total(&at(m.exp2())) > budget_s {
            a = m;
        } else {
            b = m;
        }
    }
    at(b.exp2())
}

/// An allocation of durations and its energy.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    pub durations_s: Vec<f64>,
    pub energy_j: f64,
}

impl Allocation {
    pub fn cycle_time_s(&self) -> f64 {
        self.durations_s.iter().sum()
    }
}

/// The least-energy durations found with a total of at most `budget_s`; `start_s` are the
/// durations to fit the energy model at first.
pub fn allocate(
    job: &Job,
    laws: &[DurationLaws],
    start_s: &[f64],
    budget_s: f64,
) -> Result<Allocation, PlanError> {
    let fastest = fastest_cycle_s(laws);
    if fastest > budget_s {
        return Err(PlanError::CycleTime {
            cycle_time_s: budget_s,
            fastest_s: fastest,
        });
    }
    let mut data = job.robot().create_data();
    let lo: Vec<f64> = laws.iter().map(DurationLaws::fastest_s).collect();
    let energy = |t: &[f64], data: &mut RobotData| -> f64 {
        laws.iter()
            .zip(t)
            .map(|(l, &t)| l.energy_j(job, data, t))
            .sum()
    };
    // Start: the given durations, compressed uniformly above the shortest ones if too long.
    let mut t: Vec<f64> = start_s.iter().zip(&lo).map(|(&s, &l)| s.max(l)).collect();
    let sum: f64 = t.iter().sum();
    if sum > budget_s {
        let (sum_lo, extra) = (fastest, sum - fastest);
        let keep = (budget_s - sum_lo) / extra;
        t = t
            .iter()
            .zip(&lo)
            .map(|(&x, &l)| l + (x - l) * keep)
            .collect();
    }
    let mut best = Allocation {
        energy_j: energy(&t, &mut data),
        durations_s: t.clone(),
    };
    for _ in 0..ROUNDS {
        let kappa: Vec<f64> = laws
            .iter()
            .zip(&t)
            .map(|(l, &ti)| {
                let e1 = l.energy_j(job, &mut data, ti);
                let t2 = ti * FIT_STRETCH;
                let e2 = l.energy_j(job, &mut data, t2);
                ((e1 - e2) / (ti.powi(-2) - t2.powi(-2))).max(0.0)
            })
            .collect();
        t = fill(&lo, &kappa, budget_s);
        let e = energy(&t, &mut data);
        if e < best.energy_j {
            best = Allocation {
                energy_j: e,
                durations_s: t.clone(),
            };
        }
    }
    Ok(best)
}

/// The segments run in the allocation's durations.
pub fn apply(job: &Job, laws: &[DurationLaws], allocation: &Allocation) -> Vec<Segment> {
    let mut data = job.robot().create_data();
    laws.iter()
        .zip(&allocation.durations_s)
        .map(|(l, &t)| l.at(job, &mut data, t).0)
        .collect()
}

/// `points` takt times (at least 2) from the fastest cycle to `slowest_s`, each with the least energy
/// found on the plan's paths and shapes. A plan for a shorter takt also keeps a longer
/// one, so each point's energy is at most that of every shorter takt.
pub fn pareto_curve(
    job: &Job,
    laws: &[DurationLaws],
    start_s: &[f64],
    points: usize,
    slowest_s: f64,
) -> Result<Vec<ParetoPoint>, PlanError> {
    let fastest = fastest_cycle_s(laws);
    let slowest = slowest_s.max(fastest * 1.5);
    let mut out: Vec<ParetoPoint> = Vec::with_capacity(points);
    for i in 0..points.max(2) {
        let takt = fastest + (slowest - fastest) * i as f64 / (points.max(2) - 1) as f64;
        let a = allocate(job, laws, start_s, takt * (1.0 + 1e-12))?;
        let mut p = ParetoPoint {
            cycle_time_s: takt,
            duration_s: a.cycle_time_s(),
            energy_j: a.energy_j,
        };
        if let Some(prev) = out.last()
            && prev.energy_j < p.energy_j
        {
            p.duration_s = prev.duration_s;
            p.energy_j = prev.energy_j;
        }
        out.push(p);
    }
    Ok(out)
}

/// The segments with the durations the job's objective and takt time ask for, on their
/// paths and shapes: `objective = time` gives each its time-optimal law (and fails when the
/// total exceeds `cycle_time_s`); `cycle_time_s` with `objective = energy` allocates the
/// durations ([`allocate`]); otherwise the segments are returned as they are.
pub fn retime(job: &Job, segments: Vec<Segment>) -> Result<Vec<Segment>, PlanError> {
    let takt = job.planner().cycle_time_s();
    retime_within(job, segments, takt)
}

/// [`retime`] with the takt time `cycle_s` instead of the job's.
pub fn retime_within(
    job: &Job,
    segments: Vec<Segment>,
    cycle_s: Option<f64>,
) -> Result<Vec<Segment>, PlanError> {
    let options = job.planner();
    match (options.objective(), cycle_s) {
        (crate::job::Objective::Time, cycle) => {
            let mut out = segments;
            crate::planning::time_optimal_all(job, &mut out)?;
            let total: f64 = out.iter().map(|s| s.time_law.duration_s()).sum();
            if let Some(b) = cycle
                && total > b
            {
                return Err(PlanError::CycleTime {
                    cycle_time_s: b,
                    fastest_s: total,
                });
            }
            Ok(out)
        }
        (crate::job::Objective::Energy, Some(b)) => {
            let laws = duration_laws(job, &segments)?;
            let start: Vec<f64> = segments.iter().map(|s| s.time_law.duration_s()).collect();
            let allocation = allocate(job, &laws, &start, b)?;
            Ok(apply(job, &laws, &allocation))
        }
        (crate::job::Objective::Energy, None) => Ok(segments),
    }
}

/// The curve of `job.planner().pareto_points()` points for a plan of `segments` (`None` when
/// the job asks for none), from the fastest cycle to 1.5 times the slower of the plan and
/// the benchmark.
pub fn pareto_for(
    job: &Job,
    segments: &[Segment],
    plan: &crate::planning::Plan,
    benchmark: Option<&crate::planning::Plan>,
) -> Result<Option<ParetoCurve>, PlanError> {
    let points = job.planner().pareto_points() as usize;
    if points == 0 {
        return Ok(None);
    }
    let laws = duration_laws(job, segments)?;
    let start: Vec<f64> = segments.iter().map(|s| s.time_law.duration_s()).collect();
    let slowest = 1.5 * plan.duration_s.max(benchmark.map_or(0.0, |b| b.duration_s));
    Ok(Some(ParetoCurve {
        points: pareto_curve(job, &laws, &start, points, slowest)?,
        fastest_cycle_s: fastest_cycle_s(&laws),
        plan_duration_s: plan.duration_s,
        plan_energy_j: plan.energy.total_j(),
        benchmark_duration_s: benchmark.map(|b| b.duration_s),
        benchmark_energy_j: benchmark.map(|b| b.energy.total_j()),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::plan_benchmark;
    use crate::planning::test_jobs::{benchmark_segments_of, case};

    #[test]
    fn a_move_given_more_time_never_costs_more_energy() {
        let job = case(2);
        let segments = benchmark_segments_of(&job);
        let laws = duration_laws(&job, &segments).unwrap();
        let mut data = job.robot().create_data();
        for (l, s) in laws.iter().zip(&segments) {
            let t0 = l.fastest_s();
            let budgets: Vec<f64> = (0..10).map(|k| t0 * (1.0 + 0.3 * k as f64)).collect();
            // A platform move on the flat floor: kinetic energy only, falling with 1/T².
            if s.kind == crate::trajectory::SegmentKind::PlatformMove {
                let e: Vec<f64> = budgets
                    .iter()
                    .map(|&t| l.energy_j(&job, &mut data, t))
                    .collect();
                for w in e.windows(2) {
                    assert!(w[1] <= w[0] + 1e-9, "{e:?}");
                }
            }
            // Every move, as the allocation uses it: more time never costs more.
            let e: Vec<f64> = budgets
                .iter()
                .map(|&b| {
                    allocate(&job, std::slice::from_ref(l), &[t0], b)
                        .unwrap()
                        .energy_j
                })
                .collect();
            for w in e.windows(2) {
                assert!(w[1] <= w[0] + 1e-9, "{:?}: {e:?}", s.kind);
            }
        }
        let start: Vec<f64> = segments.iter().map(|s| s.time_law.duration_s()).collect();
        let curve = pareto_curve(&job, &laws, &start, 8, 40.0).unwrap();
        for w in curve.windows(2) {
            assert!(w[1].energy_j <= w[0].energy_j + 1e-9, "{curve:?}");
            assert!(w[1].duration_s <= w[1].cycle_time_s * (1.0 + 1e-9));
        }
    }

    #[test]
    fn the_benchmark_given_its_own_cycle_time_draws_less_with_allocated_durations() {
        let job = case(2);
        let bench = plan_benchmark(&job).unwrap();
        let segments = benchmark_segments_of(&job);
        let laws = duration_laws(&job, &segments).unwrap();
        let start: Vec<f64> = segments.iter().map(|s| s.time_law.duration_s()).collect();
        let a = allocate(&job, &laws, &start, bench.duration_s).unwrap();
        eprintln!(
            "benchmark {} s {} J; allocated {} s {} J; fastest {} s",
            bench.duration_s,
            bench.energy.total_j(),
            a.cycle_time_s(),
            a.energy_j,
            fastest_cycle_s(&laws)
        );
        assert!(a.cycle_time_s() <= bench.duration_s * (1.0 + 1e-9));
        assert!(
            a.energy_j < 0.9 * bench.energy.total_j(),
            "{} J vs {} J",
            a.energy_j,
            bench.energy.total_j()
        );
        // Too short a takt names the fastest cycle.
        let fastest = fastest_cycle_s(&laws);
        assert!(fastest < 0.7 * bench.duration_s, "{fastest} s");
        match allocate(&job, &laws, &start, 0.9 * fastest) {
            Err(PlanError::CycleTime { fastest_s, .. }) => assert_eq!(fastest_s, fastest),
            other => panic!("{other:?}"),
        }
    }
}
