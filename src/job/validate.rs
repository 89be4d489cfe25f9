//! Validation of a [`JobDocument`] into a [`Job`]. Every broken rule is reported with the
//! path of the field it concerns, in document order as far as the cross-field checks allow.

use super::document::JobDocument;
use super::domain::{
    BoxObstacle, Job, PlannerOptions, Task, TaskOrder, Workspace, check_safe_distance,
};
use super::footprint::{Rect, obstacle_rect, platform_rect, workspace_rect};
use super::limits::{GEOMETRY_TOLERANCE_M, MAX_OBSTACLES, MAX_TASKS};
use super::precedence::Precedence;
use super::reach::{footprint_fits, reach_shortfall_m};
use crate::kinematics::forward_kinematics;
use crate::robot::{ModelRegistry, RobotModel};
use crate::validation::{FieldError, ValidationErrors, Validator};
use nalgebra::Vector3;
use std::sync::{Arc, OnceLock};

/// Size limits of one job (a service protects itself with them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JobLimits {
    /// Most tasks a job may have; default [`MAX_TASKS`].
    pub max_tasks: usize,
    /// Most obstacles a job may have; default [`MAX_OBSTACLES`].
    pub max_obstacles: usize,
}

impl Default for JobLimits {
    fn default() -> Self {
        JobLimits {
            max_tasks: MAX_TASKS,
            max_obstacles: MAX_OBSTACLES,
        }
    }
}

/// Why a job document was refused.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// Not JSON: the text breaks JSON's syntax or ends before the document does.
    #[error("job document is not JSON: {message}")]
    Syntax {
        /// serde_json's description, ending in "at line L column C".
        message: String,
        line: usize,
        column: usize,
    },
    /// JSON of the wrong shape: unknown field, wrong type, missing field.
    #[error("malformed job document at `{path}`: {message}")]
    Malformed {
        /// Path of the offending field, e.g. `tasks[2].position_m` (for a missing field, the
        /// path of the field that is missing, e.g. `tasks[0].heading_rad`); `$` for the root.
        path: String,
        /// serde's description, ending in "at line L column C".
        message: String,
        line: usize,
        column: usize,
    },
    /// Well-formed, but values break the rules.
    #[error("invalid job document: {0}")]
    Invalid(#[from] ValidationErrors),
}

/// The path of the document's root in [`JobError::Malformed`].
pub const ROOT_PATH: &str = "$";

impl JobError {
    fn of_json(error: serde_path_to_error::Error<serde_json::Error>) -> JobError {
        let path = error.path().to_string();
        let inner = error.into_inner();
        let (message, line, column) = (inner.to_string(), inner.line(), inner.column());
        match inner.classify() {
            serde_json::error::Category::Data => {
                // serde reports a missing field at the object that lacks it.
                let path = match missing_field(&message) {
                    Some(field) => join_path(&path, field),
                    None if path.is_empty() || path == "." => ROOT_PATH.to_string(),
                    None => path,
                };
                JobError::Malformed {
                    path,
                    message,
                    line,
                    column,
                }
            }
            serde_json::error::Category::Syntax
            | serde_json::error::Category::Eof
            | serde_json::error::Category::Io => JobError::Syntax {
                message,
                line,
                column,
            },
        }
    }
}

/// The field named by serde's "missing field `name`" message.
fn missing_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("missing field `")?;
    rest.split_once('`').map(|(field, _)| field)
}

fn join_path(parent: &str, field: &str) -> String {
    if parent.is_empty() || parent == "." {
        field.to_string()
    } else {
        format!("{parent}.{field}")
    }
}

/// The built-in robot, built once and shared by every job that does not bring its own.
pub fn default_robot() -> Arc<RobotModel> {
    static DEFAULT: OnceLock<Arc<RobotModel>> = OnceLock::new();
    DEFAULT
        .get_or_init(|| Arc::new(RobotModel::vincitech()))
        .clone()
}

impl Job {
    /// Parse and validate a JSON job document.
    pub fn from_json_str(json: &str, limits: &JobLimits) -> Result<Job, JobError> {
        Ok(Job::from_document(parse_document(json)?, limits)?)
    }

    /// [`Job::from_json_str`] with the robot model taken from (or added to) `models`.
    pub fn from_json_str_with(
        json: &str,
        limits: &JobLimits,
        models: &ModelRegistry,
    ) -> Result<Job, JobError> {
        Ok(Job::from_document_with(
            parse_document(json)?,
            limits,
            models,
        )?)
    }

    /// Validate a parsed document against `limits`.
    pub fn from_document(doc: JobDocument, limits: &JobLimits) -> Result<Job, ValidationErrors> {
        Job::validate(doc, limits, None)
    }

    /// [`Job::from_document`] with the robot model taken from (or added to) `models`.
    pub fn from_document_with(
        doc: JobDocument,
        limits: &JobLimits,
        models: &ModelRegistry,
    ) -> Result<Job, ValidationErrors> {
        Job::validate(doc, limits, Some(models))
    }

    fn validate(
        mut doc: JobDocument,
        limits: &JobLimits,
        models: Option<&ModelRegistry>,
    ) -> Result<Job, ValidationErrors> {
        let mut v = Validator::new();
        let workspace = absorb(&mut v, "workspace", Workspace::try_from(doc.workspace));
        let robot = resolve_robot(doc.robot.take(), models);
        let model = robot.as_ref().ok().cloned();
        // Checks that need the robot are skipped when the workspace does not fit it.
        let room = match (&workspace, &model) {
            (Some(ws), Some(m)) => check_room(&mut v, ws, m),
            _ => None,
        };
        let start = Start::of(&doc, room);
        let obstacles = validate_obstacles(&mut v, &doc, limits, workspace.as_ref(), &start);
        validate_start(&mut v, &doc, room, &start, &obstacles);
        let tasks = validate_tasks(&mut v, &doc, limits, room);
        let precedence = validate_precedence(&mut v, &doc, tasks.len());
        let end = validate_end(&mut v, &doc, room, &obstacles);
        let robot = absorb(&mut v, "", robot);
        let planner = absorb(&mut v, "planner", PlannerOptions::try_from(doc.planner));
        if let (Some(p), Some(precedence)) = (&planner, &precedence) {
            check_given_order(&mut v, p, precedence);
        }
        if let (Some(p), Some(ws)) = (&planner, &workspace) {
            check_safe_distance(&mut v, p, ws);
        }
        if let (Some(p), Some(m)) = (&planner, &robot) {
            check_time_needs_limits(&mut v, p, m);
        }
        match (v.is_ok(), workspace, robot, planner, precedence) {
            (true, Some(workspace), Some(robot), Some(planner), Some(precedence)) => {
                let start_clearance_m = super::domain::start_clearance_m(
                    &workspace,
                    &obstacles,
                    &robot,
                    &start.platform,
                );
                let job = Job {
                    workspace,
                    obstacles,
                    start_platform: start.platform,
                    tasks,
                    precedence,
                    end_platform: end,
                    robot,
                    planner,
                    start_clearance_m,
                };
                check_end_clearance(&mut v, &job);
                v.finish(job)
            }
            _ => Err(ValidationErrors(v.into_errors())),
        }
    }
}

/// A workspace that fits the robot's footprint, with the robot: what the checks that need
/// both work from.
type Room<'a> = Option<(&'a Workspace, &'a RobotModel)>;

/// The robot of the document, or the built-in one when it brings none.
fn resolve_robot(
    spec: Option<crate::robot::RobotSpec>,
    models: Option<&ModelRegistry>,
) -> Result<Arc<RobotModel>, ValidationErrors> {
    let built = match (spec, models) {
        (None, _) => return Ok(default_robot()),
        (Some(spec), Some(models)) => models.model(spec),
        (Some(spec), None) => RobotModel::from_spec(spec).map(Arc::new),
    };
    built.map_err(|e| e.prefixed("robot"))
}

/// The document in `json`, parsed in one pass. Text that is not JSON is refused as such,
/// whatever its shape up to the first syntax error (or its end) would have been.
fn parse_document(json: &str) -> Result<JobDocument, JobError> {
    let syntax = |e: serde_json::Error| JobError::Syntax {
        message: e.to_string(),
        line: e.line(),
        column: e.column(),
    };
    let de = &mut serde_json::Deserializer::from_str(json);
    match serde_path_to_error::deserialize::<_, JobDocument>(&mut *de) {
        Ok(doc) => {
            de.end().map_err(syntax)?;
            Ok(doc)
        }
        Err(e) => {
            serde_json::from_str::<serde::de::IgnoredAny>(json).map_err(syntax)?;
            Err(JobError::of_json(e))
        }
    }
}

/// The workspace must hold the platform footprint.
fn check_room<'a>(v: &mut Validator, ws: &'a Workspace, m: &'a RobotModel) -> Room<'a> {
    let fits = footprint_fits(ws, m);
    v.check(
        fits,
        "workspace",
        format!(
            "must be large enough for the platform footprint ({:.2} × {:.2} m)",
            2.0 * m.platform.half_x_m,
            2.0 * m.platform.half_y_m
        ),
    );
    fits.then_some((ws, m))
}

/// The start pose, whether it is finite, and the platform footprint there (when the
/// workspace fits the robot).
struct Start {
    platform: Vector3<f64>,
    finite: bool,
    rect: Option<Rect>,
}

impl Start {
    fn of(doc: &JobDocument, room: Room<'_>) -> Self {
        let s = doc.start;
        let platform = Vector3::new(s.x_m, s.y_m, s.theta_rad);
        Start {
            platform,
            finite: [s.x_m, s.y_m, s.theta_rad].iter().all(|x| x.is_finite()),
            rect: room.map(|(_, m)| platform_rect(m, &platform)),
        }
    }
}

/// At most `limits.max_obstacles` boxes, each valid, inside or overlapping the workspace
/// and clear of the platform at the start.
fn validate_obstacles(
    v: &mut Validator,
    doc: &JobDocument,
    limits: &JobLimits,
    workspace: Option<&Workspace>,
    start: &Start,
) -> Vec<BoxObstacle> {
    let mut obstacles = Vec::new();
    if !v.check(
        doc.obstacles.len() <= limits.max_obstacles,
        "obstacles",
        too_many(limits.max_obstacles, doc.obstacles.len()),
    ) {
        return obstacles;
    }
    for (i, o) in doc.obstacles.iter().enumerate() {
        let field = format!("obstacles[{i}]");
        let Some(b) = absorb(v, &field, BoxObstacle::try_from(*o)) else {
            continue;
        };
        let rect = obstacle_rect(&b);
        if let Some(ws) = workspace {
            v.check(
                rect.overlap_m(&workspace_rect(ws)) >= 0.0,
                field.clone(),
                "must lie inside or overlap the workspace",
            );
        }
        if let (true, Some(platform)) = (start.finite, &start.rect) {
            v.check(
                platform.overlap_m(&rect) <= 0.0,
                field,
                "overlaps the platform at the start pose",
            );
        }
        obstacles.push(b);
    }
    obstacles
}

/// A finite start pose with the platform footprint inside the workspace and the arm at rest
/// clear of everything (checked only when every obstacle is valid).
fn validate_start(
    v: &mut Validator,
    doc: &JobDocument,
    room: Room<'_>,
    start: &Start,
    obstacles: &[BoxObstacle],
) {
    let s = doc.start;
    v.finite("start.x_m", s.x_m);
    v.finite("start.y_m", s.y_m);
    v.finite("start.theta_rad", s.theta_rad);
    let (true, Some((ws, m)), Some(rect)) = (start.finite, room, &start.rect) else {
        return;
    };
    let outside = rect
        .corners()
        .iter()
        .map(|c| ws.distance_outside_xy_m(c.x, c.y))
        .fold(0.0, f64::max);
    let inside = v.check(
        outside <= GEOMETRY_TOLERANCE_M,
        "start",
        format!(
            "the platform footprint must lie entirely inside the workspace \
             ({outside:.3} m outside)"
        ),
    );
    if inside && obstacles.len() == doc.obstacles.len() {
        check_rest_pose_at(v, "start", m, ws, obstacles, &start.platform);
    }
}

/// From 1 to `limits.max_tasks` tasks, each valid and reachable from some platform
/// position inside the workspace.
fn validate_tasks(
    v: &mut Validator,
    doc: &JobDocument,
    limits: &JobLimits,
    room: Room<'_>,
) -> Vec<Task> {
    let mut tasks = Vec::new();
    let n = doc.tasks.len();
    if !(v.check(n >= 1, "tasks", "must have at least 1 element")
        && v.check(
            n <= limits.max_tasks,
            "tasks",
            too_many(limits.max_tasks, n),
        ))
    {
        return tasks;
    }
    for (i, t) in doc.tasks.iter().enumerate() {
        let Some(task) = absorb(v, &format!("tasks[{i}]"), Task::try_from(t.clone())) else {
            continue;
        };
        if let Some((ws, m)) = room {
            let beyond = reach_shortfall_m(m, ws, &task);
            v.check(
                beyond <= GEOMETRY_TOLERANCE_M,
                format!("tasks[{i}].position_m"),
                format!(
                    "unreachable from every platform position inside the workspace \
                     ({beyond:.2} m beyond reach)"
                ),
            );
        }
        tasks.push(task);
    }
    tasks
}

/// `tasks[i].after`: indices of other tasks, without a cycle (`None` when the task list
/// itself is refused).
fn validate_precedence(v: &mut Validator, doc: &JobDocument, n: usize) -> Option<Precedence> {
    if n != doc.tasks.len() {
        return None;
    }
    let lists: Vec<Vec<usize>> = doc.tasks.iter().map(|t| t.after.clone()).collect();
    absorb(v, "", Precedence::parse(&lists))
}

/// With `planner.order` given, the document's order must serve every task after the tasks
/// it must follow.
fn check_given_order(v: &mut Validator, p: &PlannerOptions, precedence: &Precedence) {
    if p.order() != TaskOrder::Given {
        return;
    }
    let given: Vec<usize> = (0..precedence.len()).collect();
    if let Some((i, j)) = precedence.first_violation(&given) {
        v.fail(
            format!("tasks[{i}].after"),
            format!(
                "tasks[{i}] must follow tasks[{j}], which comes later in the document; with \
                 planner.order \"given\" the document's order must keep every `after` \
                 (reorder the tasks or set planner.order to \"optimize\")"
            ),
        );
    }
}

/// The end pose: finite, the platform footprint inside the workspace and clear of every
/// obstacle, the arm at rest clear of everything (checked only when every obstacle is valid).
fn validate_end(
    v: &mut Validator,
    doc: &JobDocument,
    room: Room<'_>,
    obstacles: &[BoxObstacle],
) -> Option<Vector3<f64>> {
    let e = doc.end?;
    let finite = v.finite("end.x_m", e.x_m)
        & v.finite("end.y_m", e.y_m)
        & v.finite("end.theta_rad", e.theta_rad);
    let pose = Vector3::new(e.x_m, e.y_m, e.theta_rad);
    let (true, Some((ws, m))) = (finite, room) else {
        return Some(pose);
    };
    let rect = platform_rect(m, &pose);
    let outside = rect
        .corners()
        .iter()
        .map(|c| ws.distance_outside_xy_m(c.x, c.y))
        .fold(0.0, f64::max);
    if !v.check(
        outside <= GEOMETRY_TOLERANCE_M,
        "end",
        format!(
            "the platform footprint must lie entirely inside the workspace \
             ({outside:.3} m outside)"
        ),
    ) {
        return Some(pose);
    }
    for (i, o) in obstacles.iter().enumerate() {
        v.check(
            rect.overlap_m(&obstacle_rect(o)) <= 0.0,
            "end",
            format!("the platform at the end pose overlaps obstacles[{i}]"),
        );
    }
    if obstacles.len() == doc.obstacles.len() {
        check_rest_pose_at(v, "end", m, ws, obstacles, &pose);
    }
    Some(pose)
}

/// The robot at rest at the end pose must keep the clearance the whole plan keeps: its last
/// state is that pose.
fn check_end_clearance(v: &mut Validator, job: &Job) {
    let Some(end) = job.end_platform else {
        return;
    };
    let distance =
        super::domain::start_clearance_m(&job.workspace, &job.obstacles, &job.robot, &end);
    let required = job.required_clearance_m();
    v.check(
        distance >= required,
        "end",
        format!(
            "the robot at rest at the end pose is {distance:.3} m from the walls and \
             obstacles, closer than the {required:.3} m the plan keeps (planner.clearance_m)"
        ),
    );
}

impl TryFrom<JobDocument> for Job {
    type Error = ValidationErrors;
    /// Validate with the default [`JobLimits`].
    fn try_from(doc: JobDocument) -> Result<Job, ValidationErrors> {
        Job::from_document(doc, &JobLimits::default())
    }
}

/// The arm starts (and ends) in its rest pose: it must not meet a wall, an obstacle, the
/// floor or the platform there (the tucked tool hangs outside the footprint of the built-in
/// robot). `field` names the pose.
fn check_rest_pose_at(
    v: &mut Validator,
    field: &str,
    model: &RobotModel,
    ws: &Workspace,
    obstacles: &[BoxObstacle],
    platform: &Vector3<f64>,
) {
    let world = super::domain::collision_world(ws, obstacles);
    let mut data = model.create_data();
    forward_kinematics(model, &mut data, platform, &model.q_rest);
    let p = world.arm_penetration(model, &data);
    if let Some(hit) = p.hit {
        v.fail(
            field,
            format!(
                "the arm in its rest pose collides ({}, {:.3} m deep)",
                hit.describe(model),
                p.depth_m
            ),
        );
    }
}

/// The fastest plan (`objective: "time"`) and the energy–cycle-time curve, whose fast end
/// is the fastest plan, describe motions a drive can deliver only when the robot states
/// every motion limit; the thesis requires that the robot "should not be actuated beyond
/// the limits of the actuators", and without a stated limit that bound is unknown.
fn check_time_needs_limits(v: &mut Validator, p: &PlannerOptions, robot: &RobotModel) {
    let unstated = robot.limits.unstated();
    if unstated.is_empty() {
        return;
    }
    let asks = if p.objective() == super::Objective::Time {
        Some("objective \"time\"")
    } else if p.pareto_points() > 0 {
        Some("planner.pareto_points")
    } else {
        None
    };
    if let Some(asks) = asks {
        v.fail(
            "robot.limits",
            format!(
                "{asks} needs every motion limit of the robot stated; missing: {}",
                unstated.join(", ")
            ),
        );
    }
}

fn too_many(max: usize, has: usize) -> String {
    format!("must have at most {max} elements (has {has})")
}

/// Move the errors of a sub-document into `v` under `prefix` (none when empty).
fn absorb<T>(v: &mut Validator, prefix: &str, r: Result<T, ValidationErrors>) -> Option<T> {
    match r {
        Ok(t) => Some(t),
        Err(errors) => {
            for FieldError { field, rule } in errors.0 {
                let field = if prefix.is_empty() {
                    field
                } else {
                    format!("{prefix}.{field}")
                };
                v.fail(field, rule);
            }
            None
        }
    }
}
