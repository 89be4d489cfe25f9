//! Bad-input tests of the task order, the precedence and the end pose: each asserts the
//! exact field path and rule.

use super::*;

/// Thesis case 3 (Table 5.1 tasks, Table 5.3 obstacles) with the task order optimized.
fn case3() -> JobDocument {
    let text = include_str!("../../examples/thesis-case3.json");
    let mut doc: JobDocument = serde_json::from_str(text).unwrap();
    doc.planner.order = TaskOrder::Optimize;
    doc
}

fn errors_after(edit: impl FnOnce(&mut JobDocument)) -> Vec<String> {
    let mut doc = case3();
    edit(&mut doc);
    match Job::from_document(doc, &JobLimits::default()) {
        Ok(_) => vec![],
        Err(e) => e.0.iter().map(|e| e.to_string()).collect(),
    }
}

fn end_at(x_m: f64, y_m: f64, theta_rad: f64) -> Option<EndDoc> {
    Some(EndDoc {
        x_m,
        y_m,
        theta_rad,
    })
}

#[test]
fn the_order_defaults_to_the_documents_and_is_written_only_when_optimized() {
    let text = include_str!("../../examples/thesis-case3.json");
    let job = Job::from_json_str(text, &JobLimits::default()).unwrap();
    assert_eq!(job.planner().order(), TaskOrder::Given);
    assert!(job.precedence().is_unconstrained());
    assert_eq!(job.end_platform(), None);
    let canonical = serde_json::to_value(job.document()).unwrap();
    assert!(canonical["planner"].get("order").is_none(), "{canonical}");
    assert!(canonical.get("end").is_none());
    assert!(canonical["tasks"][0].get("after").is_none());
}

#[test]
fn precedence_order_and_end_survive_the_canonical_document() {
    let mut doc = case3();
    doc.tasks[0].after = vec![2, 1, 2];
    doc.end = end_at(-2.25, 3.0, 0.0);
    let job = Job::try_from(doc).unwrap();
    assert_eq!(job.precedence().after(0), [1, 2]);
    assert_eq!(
        job.end_platform(),
        Some(nalgebra::Vector3::new(-2.25, 3.0, 0.0))
    );
    let canonical = job.document();
    assert_eq!(canonical.tasks[0].after, [1, 2]);
    assert_eq!(canonical.planner.order, TaskOrder::Optimize);
    let again = Job::try_from(canonical.clone()).unwrap();
    assert_eq!(again.document(), canonical);
}

#[test]
fn a_precedence_cycle_is_refused_naming_the_tasks_on_it() {
    assert_eq!(
        errors_after(|d| {
            d.tasks[0].after = vec![2];
            d.tasks[2].after = vec![1];
            d.tasks[1].after = vec![0];
        }),
        [
            "tasks[0].after: precedence cycle: tasks[0] after tasks[2] after tasks[1] after \
          tasks[0] — no order serves each of these tasks after the next; remove one of these \
          `after` entries"
        ]
    );
}

#[test]
fn a_precedence_entry_must_name_another_task_of_the_job() {
    assert_eq!(
        errors_after(|d| d.tasks[1].after = vec![0, 3, 1]),
        [
            "tasks[1].after[1]: must be the index of a task of the job, below 3 (is 3)",
            "tasks[1].after[2]: must not name the task itself",
        ]
    );
}

#[test]
fn with_the_given_order_the_document_must_keep_the_precedence() {
    let given = |d: &mut JobDocument| d.planner.order = TaskOrder::Given;
    assert!(
        errors_after(|d| {
            given(d);
            d.tasks[2].after = vec![0, 1];
        })
        .is_empty()
    );
    assert_eq!(
        errors_after(|d| {
            given(d);
            d.tasks[0].after = vec![2];
        }),
        [
            "tasks[0].after: tasks[0] must follow tasks[2], which comes later in the document; \
          with planner.order \"given\" the document's order must keep every `after` (reorder \
          the tasks or set planner.order to \"optimize\")"
        ]
    );
    // The planner may choose an order that keeps it.
    assert!(errors_after(|d| d.tasks[0].after = vec![2]).is_empty());
}

#[test]
fn the_end_pose_is_checked_like_the_start() {
    assert!(errors_after(|d| d.end = end_at(-2.25, 3.0, 1.5)).is_empty());
    assert_eq!(
        errors_after(|d| d.end = end_at(f64::NAN, 3.0, 0.0)),
        ["end.x_m: must be finite"]
    );
    assert_eq!(
        errors_after(|d| d.end = end_at(2.9, 3.0, 0.0)),
        ["end: the platform footprint must lie entirely inside the workspace (0.250 m outside)"]
    );
    // Case 3's first obstacle stands at (-1, 4.5).
    let on_box = errors_after(|d| d.end = end_at(-1.0, 4.3, 0.0));
    assert_eq!(
        on_box[0], "end: the platform at the end pose overlaps obstacles[0]",
        "{on_box:?}"
    );
}

#[test]
fn an_end_pose_closer_to_a_wall_than_the_clearance_is_refused_with_the_distances() {
    // Heading 0: the footprint's 0.45 m half width along y; 1 cm from the south wall.
    let e = errors_after(|d| d.end = end_at(0.0, -1.0 + 0.45 + 0.01, 0.0));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].starts_with("end: the robot at rest at the end pose is 0.010 m from the walls"),
        "{e:?}"
    );
}
