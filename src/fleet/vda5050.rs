//! The VDA 5050 **order** message, version 2.0.0, as typed serde structs.
//!
//! Source of the field names and of the required lists: the order JSON schema published with
//! the standard, `json_schemas/order.schema` of the VDA 5050 repository
//! (github.com/VDA5050/VDA5050), read in the fork `janne-slamcore/VDA5050` at commit
//! `ebae8d5853f626ddf0726440bd0dda245bf41c6a`, whose `VDA5050_EN.md` is "Version 2.0.0".
//! Its `required` lists are:
//! * order: headerId, timestamp, version, manufacturer, serialNumber, orderId, orderUpdateId,
//!   nodes, edges;
//! * node: nodeId, sequenceId, released, actions; nodePosition: x, y, mapId;
//! * edge: edgeId, sequenceId, released, startNodeId, endNodeId, actions;
//!   trajectory: degree, knotVector, controlPoints; controlPoint: x, y;
//! * action: actionId, actionType, blockingType (enum NONE, SOFT, HARD);
//!   actionParameter: key, value (value of type array, boolean, number or string).
//!
//! Ranges the schema sets and this module keeps: theta and orientation in [−π, π] (we write
//! (−π, π]), allowedDeviationXY ≥ 0, knots in [0, 1], weights ≥ 0, sequenceId ≥ 0.
//! (The newer schema on the repository's main branch renamed maxSpeed to maximumSpeed and
//! made allowedDeviationXY an ellipse; this module writes 2.0.0.)

use super::nurbs::Nurbs;
use serde::Serialize;

/// The protocol version this module writes.
pub const VDA5050_VERSION: &str = "2.0.0";

/// An order from master control to the vehicle (VDA 5050 §6.7).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema), schema(as = Vda5050Order))]
#[serde(rename_all = "camelCase")]
pub struct Order {
    pub header_id: u32,
    /// ISO 8601 UTC, `YYYY-MM-DDTHH:mm:ss.sssZ`.
    pub timestamp: String,
    pub version: String,
    pub manufacturer: String,
    pub serial_number: String,
    pub order_id: String,
    pub order_update_id: u32,
    pub nodes: Vec<Node>,
    pub edges: Vec<Edge>,
}

/// A node of the order graph: where the vehicle stands and what it does there.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "camelCase")]
pub struct Node {
    pub node_id: String,
    /// Even numbers 0, 2, 4, …: nodes and edges share one sequence.
    pub sequence_id: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node_description: Option<String>,
    pub released: bool,
    pub node_position: NodePosition,
    pub actions: Vec<Action>,
}

/// The pose of a node on the map [m, rad].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "camelCase")]
pub struct NodePosition {
    pub x: f64,
    pub y: f64,
    /// Platform heading in (−π, π] [rad].
    pub theta: f64,
    /// Radius within which the node counts as reached [m]: the NURBS fit tolerance.
    #[serde(rename = "allowedDeviationXY")]
    pub allowed_deviation_xy: f64,
    /// Allowed heading deviation [rad].
    pub allowed_deviation_theta: f64,
    pub map_id: String,
}

/// A directed edge between two consecutive nodes, with its trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "camelCase")]
pub struct Edge {
    pub edge_id: String,
    /// Odd numbers 1, 3, 5, …, between the sequenceIds of its start and end node.
    pub sequence_id: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge_description: Option<String>,
    pub released: bool,
    pub start_node_id: String,
    pub end_node_id: String,
    /// Largest planned speed of the platform centre on the edge [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Heading to reach on the edge [rad], (−π, π], relative to the map (`GLOBAL`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orientation_type: Option<OrientationType>,
    /// Whether the heading changes along the edge (the platform is omnidirectional).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation_allowed: Option<bool>,
    /// Length of the planned path [m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    pub trajectory: Nurbs,
    pub actions: Vec<Action>,
}

/// How an edge's orientation is meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum OrientationType {
    Global,
    Tangential,
}

/// An action at a node or on an edge.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "camelCase")]
pub struct Action {
    pub action_type: String,
    pub action_id: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub action_description: Option<String>,
    pub blocking_type: BlockingType,
    pub action_parameters: Vec<ActionParameter>,
}

/// Whether an action lets the vehicle drive or run other actions meanwhile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum BlockingType {
    /// Parallel to driving and other actions.
    None,
    /// Parallel to other actions, not to driving.
    Soft,
    /// The only thing happening.
    Hard,
}

/// A key and a value of one of the schema's types (array, boolean, number, string).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ActionParameter {
    pub key: String,
    pub value: ParameterValue,
}

/// The value of an action parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(untagged)]
pub enum ParameterValue {
    Bool(bool),
    Number(f64),
    Integer(u64),
    String(String),
    Strings(Vec<String>),
    Numbers(Vec<f64>),
    /// One row per sample, e.g. six joint positions.
    Rows(Vec<Vec<f64>>),
}

impl ActionParameter {
    pub fn new(key: &str, value: ParameterValue) -> Self {
        ActionParameter {
            key: key.to_string(),
            value,
        }
    }
}
