//! A job served in another order than its document's is planned as the job of its tasks in
//! that order ([`crate::job::Job::in_order`]), whose planners name the tasks by their place in
//! it. What they produce is renamed here to the document's indices: task k of the served job
//! is task `order[k]` of the document, in every field and in every `tasks[k]` of a message.

use super::error::PlanError;
use super::optimized::ConvergenceHistory;
use super::plan::Plan;

/// `text` with every `tasks[k]` naming task `order[k]` instead.
pub fn relabel_text(text: &str, order: &[usize]) -> String {
    const KEY: &str = "tasks[";
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(KEY) {
        let (before, after) = rest.split_at(at + KEY.len());
        out.push_str(before);
        let digits = after.bytes().take_while(u8::is_ascii_digit).count();
        let index = after[..digits].parse::<usize>().ok();
        match index.and_then(|k| order.get(k)) {
            Some(i) if after[digits..].starts_with(']') => out.push_str(&i.to_string()),
            _ => out.push_str(&after[..digits]),
        }
        rest = &after[digits..];
    }
    out.push_str(rest);
    out
}

/// The plan of the served job named by the document's task indices (`order`: document index
/// of each served task); its `order` becomes the document indices in serving order.
pub fn relabel_plan(plan: &mut Plan, order: &[usize]) {
    let at = |k: usize| order[k];
    for s in &mut plan.stops {
        s.task = at(s.task);
    }
    for s in &mut plan.segments {
        s.task = at(s.task);
    }
    for m in &mut plan.motion {
        m.task = at(m.task);
    }
    for v in &mut plan.feasibility.violations {
        v.task = at(v.task);
        v.detail = relabel_text(&v.detail, order);
    }
    if let Some(o) = &mut plan.optimization {
        for s in &mut o.segments {
            s.task = at(s.task);
        }
        o.fallback = o.fallback.as_deref().map(|f| relabel_text(f, order));
    }
    plan.order = plan.order.iter().map(|&k| at(k)).collect();
}

/// The convergence histories of the served job named by the document's task indices.
pub fn relabel_history(history: &mut ConvergenceHistory, order: &[usize]) {
    for s in &mut history.segments {
        s.task = order[s.task];
    }
}

/// The error of the served job naming the document's tasks.
pub fn relabel_error(error: PlanError, order: &[usize]) -> PlanError {
    let text = |reason: String| relabel_text(&reason, order);
    match error {
        PlanError::Task { task, reason } => PlanError::Task {
            task: order[task],
            reason: text(reason),
        },
        PlanError::Blocked {
            task,
            check,
            amount,
            reason,
        } => PlanError::Blocked {
            task: order[task],
            check,
            amount,
            reason: text(reason),
        },
        PlanError::Segment {
            segment,
            task,
            kind,
            reason,
        } => PlanError::Segment {
            segment,
            task: order[task],
            kind,
            reason: text(reason),
        },
        PlanError::End { reason } => PlanError::End {
            reason: text(reason),
        },
        other @ (PlanError::CycleTime { .. } | PlanError::Cancelled | PlanError::TimeBudget(_)) => {
            other
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_task_named_in_a_message_is_renamed_and_nothing_else() {
        let order = [2, 0, 1];
        assert_eq!(
            relabel_text(
                "tasks[0]: blocked by obstacles[1]; tasks[2], segments[0], tasks[7], tasks[",
                &order
            ),
            "tasks[2]: blocked by obstacles[1]; tasks[1], segments[0], tasks[7], tasks["
        );
        assert_eq!(relabel_text("tasks[1x]", &order), "tasks[1x]");
    }
}
