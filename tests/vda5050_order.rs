//! Plans exported as VDA 5050 2.0.0 orders: every edge's NURBS follows the planned path
//! within the stated tolerance, the document has every required field of the published
//! schema at every level with the right types, and the graph is linked and numbered right.

use crate::vda5050_geometry;
use crate::vda5050_schema;

use crate::plan_fixtures;

use chrono::TimeZone;
use mmplan::fleet::{ExportError, ExportOptions, OrderIds, order_from_plan, order_from_plan_with};
use mmplan::job::Job;
use mmplan::planning::{Plan, plan_optimized};
use mmplan::trajectory::SegmentKind;
use nalgebra::Vector2;
use plan_fixtures::{benchmark_case_1, optimized_case_3_job};
use serde_json::Value;
use vda5050_geometry::{curve_of, distance_to_curve, distance_to_polyline, polyline_sagitta};

fn optimized_case_3() -> (Job, Plan) {
    let job = optimized_case_3_job();
    let plan = plan_optimized(&job, crate::shared_maps::control())
        .unwrap()
        .plan;
    (job, plan)
}

fn ids() -> OrderIds {
    OrderIds {
        header_id: 42,
        timestamp: chrono::Utc.with_ymd_and_hms(2024, 5, 17, 8, 30, 0).unwrap(),
        manufacturer: "VinciTech".into(),
        serial_number: "MM-0001".into(),
        order_id: "job-1".into(),
        order_update_id: 0,
        map_id: "hall-1".into(),
    }
}

/// Every edge's NURBS against its platform move's samples, both ways.
fn check_edges_follow_the_plan(doc: &Value, plan: &Plan) {
    let moves: Vec<_> = plan
        .segments
        .iter()
        .filter(|s| s.kind == SegmentKind::PlatformMove)
        .collect();
    let edges = doc["edges"].as_array().unwrap();
    let nodes = doc["nodes"].as_array().unwrap();
    assert_eq!(edges.len(), moves.len());
    for (k, (edge, seg)) in edges.iter().zip(&moves).enumerate() {
        let tol = nodes[k + 1]["nodePosition"]["allowedDeviationXY"]
            .as_f64()
            .unwrap();
        let curve = curve_of(edge);
        assert_eq!(curve.degree(), 3);
        let pts: Vec<Vector2<f64>> = plan.samples[seg.samples[0]..=seg.samples[1]]
            .iter()
            .map(|s| s.platform.xy())
            .collect();
        let grid = 20 * pts.len();
        for (i, p) in pts.iter().enumerate() {
            let d = distance_to_curve(&curve, grid, p);
            assert!(
                d <= tol,
                "edge {k}: sample {i} is {d} m from its NURBS (tolerance {tol} m)"
            );
        }
        let slack = polyline_sagitta(&pts) + 1e-6;
        for j in 0..=grid {
            let c = curve.point(j as f64 / grid as f64);
            let d = distance_to_polyline(&pts, &c);
            assert!(
                d <= tol + slack,
                "edge {k}: curve point {j} is {d} m from the path"
            );
        }
        // The curve starts and ends on its nodes.
        for (node, u) in [(&nodes[k], 0.0), (&nodes[k + 1], 1.0)] {
            let pos = Vector2::new(
                node["nodePosition"]["x"].as_f64().unwrap(),
                node["nodePosition"]["y"].as_f64().unwrap(),
            );
            assert!((curve.point(u) - pos).norm() <= 1e-9, "edge {k} end {u}");
        }
    }
}

/// Nodes even, edges odd, edge k from node k to node k+1, arm actions in plan order.
fn check_graph(doc: &Value, plan: &Plan) {
    let nodes = doc["nodes"].as_array().unwrap();
    let edges = doc["edges"].as_array().unwrap();
    assert_eq!(nodes.len(), edges.len() + 1);
    for (k, n) in nodes.iter().enumerate() {
        assert_eq!(n["sequenceId"].as_u64().unwrap(), 2 * k as u64);
    }
    for (k, e) in edges.iter().enumerate() {
        assert_eq!(e["sequenceId"].as_u64().unwrap(), 2 * k as u64 + 1);
        assert_eq!(e["startNodeId"], nodes[k]["nodeId"]);
        assert_eq!(e["endNodeId"], nodes[k + 1]["nodeId"]);
    }
    let arm: Vec<_> = plan
        .segments
        .iter()
        .filter(|s| s.kind != SegmentKind::PlatformMove)
        .collect();
    let actions: Vec<&Value> = nodes
        .iter()
        .flat_map(|n| n["actions"].as_array().unwrap())
        .collect();
    assert_eq!(actions.len(), arm.len());
    assert_eq!(arm.len(), 4 * plan.stops.len());
    for (a, seg) in actions.iter().zip(&arm) {
        assert_eq!(a["actionType"], "mmplan.armTrajectory");
        assert_eq!(a["blockingType"], "HARD");
        let param = |key: &str| {
            &a["actionParameters"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["key"] == key)
                .unwrap()["value"]
        };
        assert_eq!(
            param("segmentKind"),
            &serde_json::to_value(seg.kind).unwrap()
        );
        assert_eq!(param("jointNames").as_array().unwrap().len(), 6);
        let samples = &plan.samples[seg.samples[0]..=seg.samples[1]];
        let times = param("timeFromStart").as_array().unwrap();
        assert_eq!(times.len(), samples.len());
        assert_eq!(times[0].as_f64(), Some(0.0));
        let positions = param("positions").as_array().unwrap();
        let velocities = param("velocities").as_array().unwrap();
        for (i, s) in samples.iter().enumerate() {
            let row: Vec<f64> = positions[i]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            assert_eq!(row.as_slice(), s.q.as_slice());
            assert_eq!(velocities[i].as_array().unwrap().len(), 6);
        }
    }
}

fn check(job: &Job, plan: &Plan, options: &ExportOptions) {
    let order = order_from_plan_with(job, plan, &ids(), options).unwrap();
    let doc = serde_json::to_value(&order).unwrap();
    vda5050_schema::check_order(&doc);
    assert_eq!(doc["version"], "2.0.0");
    assert_eq!(doc["timestamp"], "2024-05-17T08:30:00.000Z");
    check_graph(&doc, plan);
    check_edges_follow_the_plan(&doc, plan);
}

#[test]
fn the_benchmark_plan_of_case_1_exports_as_a_schema_complete_order_whose_nurbs_follow_the_path() {
    let (job, plan) = benchmark_case_1();
    check(&job, &plan, &ExportOptions::default());
    let again = order_from_plan(&job, &plan, &ids()).unwrap();
    let first = order_from_plan(&job, &plan, &ids()).unwrap();
    assert_eq!(
        serde_json::to_string(&first).unwrap(),
        serde_json::to_string(&again).unwrap()
    );
}

#[test]
fn an_optimized_plan_of_case_3_exports_as_a_schema_complete_order_whose_nurbs_follow_the_path() {
    let (job, plan) = optimized_case_3();
    check(&job, &plan, &ExportOptions::default());
    // A tighter tolerance takes more control points and still holds.
    let tight = ExportOptions {
        tolerance_m: 0.001,
        ..ExportOptions::default()
    };
    check(&job, &plan, &tight);
    let cps = |o: &ExportOptions| -> usize {
        let order = order_from_plan_with(&job, &plan, &ids(), o).unwrap();
        order
            .edges
            .iter()
            .map(|e| e.trajectory.control_points().len())
            .sum()
    };
    assert!(cps(&tight) > cps(&ExportOptions::default()));
}

#[test]
fn bad_ids_and_broken_plans_are_reported_with_the_field() {
    let (job, plan) = benchmark_case_1();
    let mut bad = ids();
    bad.order_id = " ".into();
    let err = order_from_plan(&job, &plan, &bad).unwrap_err();
    assert_eq!(err.to_string(), "ids.order_id: must not be empty");
    let mut broken = plan.clone();
    broken.samples[17].qd[3] = f64::NAN;
    let err = order_from_plan(&job, &broken, &ids()).unwrap_err();
    assert_eq!(
        err,
        ExportError::NonFinite {
            index: 17,
            field: "qd"
        }
    );
    let mut broken = plan.clone();
    let n = broken.samples.len();
    broken.segments[2].samples = [n - 3, n + 5];
    let err = order_from_plan(&job, &broken, &ids()).unwrap_err();
    assert!(
        matches!(err, ExportError::SampleRange { segment: 2, .. }),
        "{err}"
    );
}
