use super::*;
use crate::job::PlannerKind;
use crate::planning::assemble_plan;
use crate::planning::test_jobs::{benchmark_segments_of, case};
use crate::trajectory::{QuarticPath, SpeedProfile, TimeLaw, motion_of};
use nalgebra::Vector3;

/// Thesis case 3 (task lines included), planned from the benchmark's segments.
fn case3_plan() -> (crate::job::Job, Vec<Segment>, Plan) {
    let job = case(3);
    let segments = benchmark_segments_of(&job);
    let plan = assemble_plan(
        &job,
        PlannerKind::Benchmark,
        &segments,
        &job.collision_world(),
    )
    .unwrap();
    (job, segments, plan)
}

fn rate(hz: f64) -> SampleRate {
    SampleRate::new(hz).unwrap()
}

fn assert_close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs())),
        "{what}: {a} vs {b}"
    );
}

fn assert_same_state(a: &Sample, b: &Sample, what: &str) {
    assert_eq!(a.segment, b.segment, "{what}");
    assert_close(a.t_s, b.t_s, what);
    let vectors = [
        (a.platform.as_slice(), b.platform.as_slice()),
        (
            a.platform_velocity.as_slice(),
            b.platform_velocity.as_slice(),
        ),
        (
            a.platform_acceleration.as_slice(),
            b.platform_acceleration.as_slice(),
        ),
        (a.q.as_slice(), b.q.as_slice()),
        (a.qd.as_slice(), b.qd.as_slice()),
        (a.qdd.as_slice(), b.qdd.as_slice()),
        (a.tool_position_m.as_slice(), b.tool_position_m.as_slice()),
        (a.tool_zyz_rad.as_slice(), b.tool_zyz_rad.as_slice()),
        (
            &[a.power_arm_w, a.power_platform_w],
            &[b.power_arm_w, b.power_platform_w],
        ),
    ];
    for (x, y) in vectors {
        for (u, v) in x.iter().zip(y) {
            assert_close(*u, *v, what);
        }
    }
}

#[test]
fn rates_outside_1_to_1000_hz_are_refused() {
    for bad in [0.0, 0.999, 1000.5, -5.0, f64::NAN, f64::INFINITY] {
        assert!(SampleRate::new(bad).is_err(), "{bad}");
    }
    assert_eq!(SampleRate::new(1.0).unwrap().hz(), 1.0);
    assert_eq!(SampleRate::new(1000.0).unwrap().hz(), 1000.0);
    assert_eq!(SampleRate::new(62.5).unwrap().hz(), 62.5);
}

#[test]
fn a_duration_on_the_grid_ends_on_its_own_grid_point_without_a_duplicate() {
    // k/4 < 2 for k = 0..7, then the end: 9 instants.
    assert_eq!(rate(4.0).instant_count(2.0), 9);
    assert_eq!(rate(4.0).instant_count(2.01), 10);
    assert_eq!(rate(1.0).instant_count(0.0), 1);
    // 0.1 · 3 rounds above 0.3: k = 3 is still below 0.30000000000000004.
    assert_eq!(rate(10.0).instant_count(0.1 + 0.2), 5);
    // An absurd duration is counted as many, at once.
    assert!(rate(1000.0).instant_count(1e300) > MAX_RATE_SAMPLES);
}

#[test]
fn the_rate_samples_lie_exactly_on_the_grid_and_end_at_the_duration() {
    let (job, _, plan) = case3_plan();
    for hz in [1.0, 7.3, 100.0, 1000.0] {
        let samples = sample_at_rate(job.robot(), &plan, rate(hz)).unwrap();
        let (last, grid) = samples.split_last().unwrap();
        assert_eq!(last.t_s, plan.duration_s, "{hz} Hz");
        assert_eq!(last.segment, plan.segments.len() - 1);
        for (k, s) in grid.iter().enumerate() {
            assert_eq!(s.t_s, k as f64 / hz, "{hz} Hz, sample {k}");
            assert!(s.t_s < plan.duration_s);
        }
        assert_eq!(
            grid.len(),
            (plan.duration_s * hz).ceil() as usize,
            "{hz} Hz"
        );
        // Each sample in the segment starting last at or before it.
        for s in &samples[..samples.len() - 1] {
            let seg = &plan.segments[s.segment];
            assert!(seg.start_s <= s.t_s && s.t_s < seg.start_s + seg.duration_s);
        }
    }
}

#[test]
fn a_rate_sample_at_a_stored_samples_instant_equals_the_stored_sample() {
    let (job, segments, plan) = case3_plan();
    let mut at = Vec::new();
    let instants = plan.samples.iter().map(|s| s.t_s);
    sample_at_instants(job.robot(), &plan.motion, &segments, instants, &mut at).unwrap();
    assert_eq!(at.len(), plan.samples.len());
    // A stored boundary sample holds the ending segment's state, the evaluation the
    // starting one's: only their positions agree.
    let mut compared = 0;
    for (k, (a, stored)) in at.iter().zip(&plan.samples).enumerate() {
        if a.segment == stored.segment {
            assert_same_state(a, stored, &format!("sample {k}"));
            compared += 1;
        } else {
            assert_eq!(a.segment, stored.segment + 1, "sample {k}");
            assert_close((a.q - stored.q).norm(), 0.0, "boundary q");
        }
    }
    assert!(
        compared >= plan.samples.len() - plan.segments.len(),
        "{compared}"
    );
}

#[test]
fn on_a_platform_move_with_the_linear_law_the_rate_samples_follow_the_closed_form_cubic() {
    let job = case(1);
    let model = job.robot().as_ref();
    let (from, to) = (Vector3::new(1.0, 1.0, 0.4), Vector3::new(2.2, 2.6, 0.1));
    let tf = 2.5;
    let segments = [Segment {
        task: 0,
        kind: SegmentKind::PlatformMove,
        motion: SegmentMotion::Platform {
            path: QuarticPath::new(from, to, Vector3::zeros()),
            q: model.q_rest,
        },
        time_law: TimeLaw::linear(tf),
    }];
    let motion = motion_of(&segments);
    let samples = sample_segments_at_rate(model, &motion, &segments, rate(40.0)).unwrap();
    assert_eq!(samples.len(), 101);
    let d = to - from;
    for s in &samples {
        // x = x0 + Δ (3τ² − 2τ³), τ = t/tf (4.12) with p5 = 0 and s = t/tf.
        let tau = s.t_s / tf;
        let x = from + d * (3.0 * tau * tau - 2.0 * tau * tau * tau);
        let v = d * ((6.0 * tau - 6.0 * tau * tau) / tf);
        let a = d * ((6.0 - 12.0 * tau) / (tf * tf));
        for i in 0..3 {
            assert!((s.platform[i] - x[i]).abs() < 1e-12, "t = {}", s.t_s);
            assert!((s.platform_velocity[i] - v[i]).abs() < 1e-12);
            assert!((s.platform_acceleration[i] - a[i]).abs() < 1e-12);
        }
        assert_eq!(s.q, model.q_rest);
        assert_eq!(s.qd, Vector6::zeros());
    }
}

#[test]
fn the_continuous_form_read_back_from_json_evaluates_to_identical_states() {
    let job = case(3);
    let model = job.robot().as_ref();
    let mut segments = benchmark_segments_of(&job);
    // Every other segment on a speed profile run slower than it was built (its knot times
    // then differ from those its speeds alone would give).
    for seg in segments.iter_mut().step_by(2) {
        let tf = seg.time_law.duration_s();
        let x = std::array::from_fn(|i| (1.0 + 0.5 * (i as f64 * 0.1).sin()) / (tf * tf));
        seg.time_law = TimeLaw::profile(SpeedProfile::new(x).unwrap()).scaled(1.1);
    }
    let motion = motion_of(&segments);
    let text = serde_json::to_string(&motion).unwrap();
    let back: Vec<MotionSegment> = serde_json::from_str(&text).unwrap();
    assert_eq!(back, motion);
    let read: Vec<Segment> = back
        .iter()
        .enumerate()
        .map(|(k, m)| m.segment(k).unwrap())
        .collect();
    assert_eq!(read, segments);
    let original = sample_segments_at_rate(model, &motion, &segments, rate(250.0)).unwrap();
    let again = sample_segments_at_rate(model, &back, &read, rate(250.0)).unwrap();
    assert_eq!(original, again);
}

#[test]
fn a_plan_at_a_rate_spans_each_segment_with_its_sample_range() {
    let (job, _, plan) = case3_plan();
    let at = plan_at_rate(job.robot(), &plan, rate(20.0)).unwrap();
    assert_eq!(
        at.samples,
        sample_at_rate(job.robot(), &plan, rate(20.0)).unwrap()
    );
    assert_eq!(at.motion, plan.motion);
    for seg in &at.segments {
        let [first, last] = seg.samples;
        assert!(at.samples[first].t_s <= seg.start_s);
        assert!(at.samples[last].t_s >= seg.start_s + seg.duration_s - 1e-12);
        assert!(first == 0 || at.samples[first + 1].t_s > seg.start_s);
    }
}

#[test]
fn a_plan_stored_without_its_motion_reads_back_and_cannot_be_sampled_at_a_rate() {
    let (job, _, plan) = case3_plan();
    let mut json = serde_json::to_value(&plan).unwrap();
    json.as_object_mut().unwrap().remove("motion");
    let old: Plan = serde_json::from_value(json).unwrap();
    assert!(old.motion.is_empty());
    assert_eq!(
        sample_at_rate(job.robot(), &old, rate(10.0)),
        Err(RateError::NoMotion)
    );
}

#[test]
fn too_many_samples_and_starts_out_of_order_are_refused_before_any_sample_is_computed() {
    let (job, _, mut plan) = case3_plan();
    for m in &mut plan.motion {
        m.start_s *= 1000.0;
    }
    let err = sample_at_rate(job.robot(), &plan, rate(1000.0)).unwrap_err();
    assert!(matches!(err, RateError::TooManySamples { .. }), "{err}");
    // Read back from a document, a start out of order is refused naming the segment.
    plan.motion[2].start_s = plan.motion[1].start_s - 1.0;
    let err = sample_at_rate(job.robot(), &plan, rate(10.0)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "motion[2].start_s: must not precede the start of the segment before"
    );
}
