use super::*;
use crate::robot::RobotModel;
use crate::trajectory::segment_state;

fn platform_move(time_law: TimeLaw) -> Segment {
    Segment {
        task: 1,
        kind: SegmentKind::PlatformMove,
        motion: SegmentMotion::Platform {
            path: QuarticPath::with_shape(
                Vector3::new(1.0, 1.0, 0.4),
                Vector3::new(2.2, 2.6, -0.3),
                Vector3::new(0.1, -0.2, 0.05),
                -0.7,
            ),
            q: RobotModel::vincitech().q_rest,
        },
        time_law,
    }
}

/// A profile run slower: its knot times are not those `SpeedProfile::new` would compute
/// from its speeds, so only carrying both reads it back exactly.
fn scaled_profile() -> TimeLaw {
    let x = std::array::from_fn(|i| 0.2 + 0.3 * (i as f64 / 17.0).sin().powi(2));
    TimeLaw::profile(SpeedProfile::new(x).unwrap()).scaled(1.37)
}

fn through_json(form: &MotionSegment) -> MotionSegment {
    serde_json::from_str(&serde_json::to_string(form).unwrap()).unwrap()
}

#[test]
fn a_segment_comes_back_bit_for_bit_from_its_form_through_json() {
    for law in [
        TimeLaw::new(2.3, 0.4),
        scaled_profile(),
        TimeLaw::smooth(1.9, -0.35),
    ] {
        let segment = platform_move(law);
        let form = MotionSegment::of(&segment, 4.25);
        let back = through_json(&form);
        assert_eq!(back, form);
        assert_eq!(back.segment(0).unwrap(), segment);
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let tf = segment.time_law.duration_s();
        for t in [0.0, 0.1 * tf, 0.5 * tf, 0.77 * tf, tf] {
            let a = segment_state(&model, &mut data, &segment, t, &model.q_rest).unwrap();
            let b = segment_state(
                &model,
                &mut data,
                &back.segment(0).unwrap(),
                t,
                &model.q_rest,
            )
            .unwrap();
            assert_eq!(a, b, "t = {t}");
        }
    }
}

#[test]
fn the_form_names_its_path_and_time_law_by_type() {
    let form = MotionSegment::of(&platform_move(TimeLaw::linear(2.0)), 0.0);
    let json = serde_json::to_value(&form).unwrap();
    assert_eq!(json["kind"], "platform_move");
    assert_eq!(json["path"]["type"], "platform");
    assert_eq!(
        json["path"]["quartic"]["q0"],
        serde_json::json!([1.0, 1.0, 0.4])
    );
    assert_eq!(json["time_law"]["type"], "quadratic");
    assert_eq!(json["time_law"]["b2_per_s"], 0.5);
    assert_eq!(json["duration_s"], 2.0);
}

#[test]
fn a_form_breaking_a_rule_is_refused_naming_its_field() {
    let good = MotionSegment::of(&platform_move(scaled_profile()), 0.0);
    let mut short = good.clone();
    if let TimeLawForm::Profile { knot_times_s, .. } = &mut short.time_law {
        knot_times_s.pop();
    }
    let err = short.segment(3).unwrap_err().to_string();
    assert!(
        err.starts_with("motion[3].time_law: knot_times_s must have 101"),
        "{err}"
    );
    let mut wrong_duration = good.clone();
    wrong_duration.duration_s += 1.0;
    assert!(wrong_duration.segment(0).is_err());
    let mut before_the_plan = good.clone();
    before_the_plan.start_s = -1.0;
    let err = before_the_plan.segment(0).unwrap_err().to_string();
    assert!(err.starts_with("motion[0].start_s"), "{err}");
    let mut bad_path = good;
    if let MotionPath::Platform { quartic, .. } = &mut bad_path.path {
        quartic.p5.push(0.0);
    }
    let err = bad_path.segment(0).unwrap_err().to_string();
    assert!(
        err.contains("path.quartic: each coefficient must be 3"),
        "{err}"
    );
}
