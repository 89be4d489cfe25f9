//! A plan as a VDA 5050 order: a node at the start pose and at the end of every platform
//! move, an edge per platform move whose trajectory is the cubic B-spline fitted to the
//! planned centre path, and the arm motions as HARD-blocking actions at the nodes where the
//! platform stands while the arm moves.

use super::fit::{DEFAULT_TOLERANCE_M, FitError, fit_cubic_bspline};
use super::params::{arm_action, platform_action};
use super::vda5050::{Edge, Node, NodePosition, Order, OrientationType, VDA5050_VERSION};
use crate::job::Job;
use crate::math::wrap_pi;
use crate::planning::Plan;
use crate::trajectory::{Sample, SegmentKind, SegmentSummary};
use chrono::{DateTime, SecondsFormat, Utc};
use nalgebra::Vector2;

/// Who the order is for and how it is identified (VDA 5050 header and order ids).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderIds {
    pub header_id: u32,
    pub timestamp: DateTime<Utc>,
    pub manufacturer: String,
    pub serial_number: String,
    pub order_id: String,
    pub order_update_id: u32,
    pub map_id: String,
}

/// Export tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    /// Largest distance of an edge's NURBS from the planned path [m]; written as every
    /// node's `allowedDeviationXY`.
    pub tolerance_m: f64,
    /// Written as every node's `allowedDeviationTheta` [rad].
    pub allowed_deviation_theta_rad: f64,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            tolerance_m: DEFAULT_TOLERANCE_M,
            allowed_deviation_theta_rad: 0.01,
        }
    }
}

/// Why a plan could not be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    #[error("ids.{field}: {rule}")]
    Ids {
        field: &'static str,
        rule: &'static str,
    },
    #[error("options.{field}: must be finite and positive, got {value}")]
    Options { field: &'static str, value: f64 },
    #[error("plan.segments[{segment}].samples = [{first}, {last}]: {rule}")]
    SampleRange {
        segment: usize,
        first: usize,
        last: usize,
        rule: String,
    },
    #[error("plan.samples[{index}].{field}: must be finite")]
    NonFinite { index: usize, field: &'static str },
    #[error("plan.segments[{segment}].{field}: must be finite")]
    SegmentNonFinite { segment: usize, field: &'static str },
    #[error("plan.samples[0].platform: the plan starts at {plan:?}, the job at {job:?}")]
    StartMismatch { plan: [f64; 3], job: [f64; 3] },
    #[error("plan.segments[{segment}] (edge {edge}): {source}")]
    Fit {
        segment: usize,
        edge: usize,
        source: FitError,
    },
}

/// The order of `plan` (made for `job`) with the default tolerances.
pub fn order_from_plan(job: &Job, plan: &Plan, ids: &OrderIds) -> Result<Order, ExportError> {
    order_from_plan_with(job, plan, ids, &ExportOptions::default())
}

/// The order of `plan` (made for `job`) with the given tolerances.
pub fn order_from_plan_with(
    job: &Job,
    plan: &Plan,
    ids: &OrderIds,
    options: &ExportOptions,
) -> Result<Order, ExportError> {
    check_ids(ids)?;
    for (field, value) in [
        ("tolerance_m", options.tolerance_m),
        (
            "allowed_deviation_theta_rad",
            options.allowed_deviation_theta_rad,
        ),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(ExportError::Options { field, value });
        }
    }
    for (index, s) in plan.samples.iter().enumerate() {
        check_sample(index, s)?;
    }
    let start = job.start_platform();
    if let Some(first) = plan.samples.first()
        && (first.platform - start).abs().max() > 1e-6
    {
        return Err(ExportError::StartMismatch {
            plan: first.platform.into(),
            job: start.into(),
        });
    }
    let node = |k: usize, pose: &nalgebra::Vector3<f64>| Node {
        node_id: format!("n{k}"),
        sequence_id: 2 * k as u32,
        node_description: None,
        released: true,
        node_position: NodePosition {
            x: pose.x,
            y: pose.y,
            theta: wrap_pi(pose.z),
            allowed_deviation_xy: options.tolerance_m,
            allowed_deviation_theta: options.allowed_deviation_theta_rad,
            map_id: ids.map_id.clone(),
        },
        actions: Vec::new(),
    };
    let mut nodes = vec![node(0, &start)];
    nodes[0].node_description = Some("start".into());
    let mut edges = Vec::new();
    for (index, seg) in plan.segments.iter().enumerate() {
        let samples = segment_samples(plan, index, seg)?;
        if seg.kind == SegmentKind::PlatformMove {
            let k = edges.len();
            let end = samples[samples.len() - 1].platform;
            let edge = platform_edge(ids, options, index, k, seg, samples)?;
            edges.push(edge);
            nodes.push(node(k + 1, &end));
        } else {
            let here = nodes.last_mut().expect("the start node exists");
            here.node_description = Some(format!("stop of task {}", seg.task));
            here.actions
                .push(arm_action(&ids.order_id, index, seg, samples));
        }
    }
    Ok(Order {
        header_id: ids.header_id,
        timestamp: ids.timestamp.to_rfc3339_opts(SecondsFormat::Millis, true),
        version: VDA5050_VERSION.to_string(),
        manufacturer: ids.manufacturer.clone(),
        serial_number: ids.serial_number.clone(),
        order_id: ids.order_id.clone(),
        order_update_id: ids.order_update_id,
        nodes,
        edges,
    })
}

fn check_ids(ids: &OrderIds) -> Result<(), ExportError> {
    for (field, value) in [
        ("manufacturer", &ids.manufacturer),
        ("serial_number", &ids.serial_number),
        ("order_id", &ids.order_id),
        ("map_id", &ids.map_id),
    ] {
        if value.trim().is_empty() {
            return Err(ExportError::Ids {
                field,
                rule: "must not be empty",
            });
        }
    }
    Ok(())
}

fn check_sample(index: usize, s: &Sample) -> Result<(), ExportError> {
    let fields: [(&'static str, bool); 5] = [
        ("t_s", s.t_s.is_finite()),
        ("platform", s.platform.iter().all(|v| v.is_finite())),
        (
            "platform_velocity",
            s.platform_velocity.iter().all(|v| v.is_finite()),
        ),
        ("q", s.q.iter().all(|v| v.is_finite())),
        ("qd", s.qd.iter().all(|v| v.is_finite())),
    ];
    match fields.into_iter().find(|(_, ok)| !ok) {
        Some((field, _)) => Err(ExportError::NonFinite { index, field }),
        None => Ok(()),
    }
}

fn segment_samples<'a>(
    plan: &'a Plan,
    segment: usize,
    seg: &SegmentSummary,
) -> Result<&'a [Sample], ExportError> {
    if !(seg.duration_s.is_finite() && seg.start_s.is_finite()) {
        let field = if seg.start_s.is_finite() {
            "duration_s"
        } else {
            "start_s"
        };
        return Err(ExportError::SegmentNonFinite { segment, field });
    }
    let [first, last] = seg.samples;
    let rule = if first > last {
        Some("first must not exceed last".to_string())
    } else if last >= plan.samples.len() {
        Some(format!(
            "must lie within the {} samples",
            plan.samples.len()
        ))
    } else {
        None
    };
    match rule {
        Some(rule) => Err(ExportError::SampleRange {
            segment,
            first,
            last,
            rule,
        }),
        None => Ok(&plan.samples[first..=last]),
    }
}

fn platform_edge(
    ids: &OrderIds,
    options: &ExportOptions,
    segment: usize,
    k: usize,
    seg: &SegmentSummary,
    samples: &[Sample],
) -> Result<Edge, ExportError> {
    let path: Vec<Vector2<f64>> = samples.iter().map(|s| s.platform.xy()).collect();
    let fit = fit_cubic_bspline(&path, options.tolerance_m).map_err(|source| ExportError::Fit {
        segment,
        edge: k,
        source,
    })?;
    let length_m: f64 = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let max_speed = samples
        .iter()
        .map(|s| s.platform_velocity.xy().norm())
        .fold(0.0, f64::max);
    let theta0 = samples[0].platform.z;
    let turns = samples.iter().any(|s| (s.platform.z - theta0).abs() > 1e-9);
    Ok(Edge {
        edge_id: format!("e{k}"),
        sequence_id: 2 * k as u32 + 1,
        edge_description: Some(format!("platform move of task {}", seg.task)),
        released: true,
        start_node_id: format!("n{k}"),
        end_node_id: format!("n{}", k + 1),
        max_speed: (max_speed > 1e-9).then_some(max_speed),
        orientation: Some(wrap_pi(samples[samples.len() - 1].platform.z)),
        orientation_type: Some(OrientationType::Global),
        rotation_allowed: Some(turns),
        length: Some(length_m),
        trajectory: fit.curve,
        actions: vec![platform_action(&ids.order_id, segment, samples)],
    })
}
