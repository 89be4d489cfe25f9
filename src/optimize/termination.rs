//! Why a run stopped, and the stopping parameters.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};
use std::time::Duration;

/// Why a search stopped, tagged by `kind`: `{"kind": "converged", "unchanged_iterations": n}`,
/// `{"kind": "stalled", "iterations": n}`, `{"kind": "iteration_cap"}`,
/// `{"kind": "time_budget"}` or `{"kind": "cancelled"}`. Only `converged` and `stalled` imply
/// that the best solution found is feasible (for a segment, its `feasible` tells for the
/// others).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub enum TerminationReason {
    /// The best solution is feasible and was unchanged for `unchanged_iterations` (= n_stop)
    /// consecutive iterations — the thesis' stopping criterion (4.3.3).
    Converged { unchanged_iterations: u32 },
    /// The best solution is feasible and its cost fell by less than the stall rule's
    /// relative improvement over the last `iterations` iterations (stage 2: 0.2 % over 50).
    Stalled { iterations: u32 },
    /// `n_max` iterations ran without convergence (or, with a penalized best,
    /// `n_max_infeasible`) — in the thesis' use, no feasible solution was found ("the
    /// algorithm has to stop searching after n_max iterations").
    IterationCap,
    /// A time budget ran out (checked after every iteration; at least one iteration
    /// always runs): the run was cut short.
    TimeBudget,
    /// The job was cancelled (checked once per iteration, before it starts).
    Cancelled,
}

/// The forms a stored termination reason may take.
mod stored {
    use super::TerminationReason as T;
    use serde::Deserialize;

    #[derive(Deserialize)]
    #[serde(tag = "kind", rename_all = "snake_case")]
    pub(super) enum Tagged {
        Converged { unchanged_iterations: u32 },
        Stalled { iterations: u32 },
        IterationCap,
        TimeBudget,
        Cancelled,
    }

    #[derive(Deserialize)]
    pub(super) enum External {
        Converged { unchanged_iterations: u32 },
        Stalled { iterations: u32 },
        IterationCap,
        TimeBudget,
        Cancelled,
    }

    impl From<Tagged> for T {
        fn from(t: Tagged) -> T {
            match t {
                Tagged::Converged {
                    unchanged_iterations,
                } => T::Converged {
                    unchanged_iterations,
                },
                Tagged::Stalled { iterations } => T::Stalled { iterations },
                Tagged::IterationCap => T::IterationCap,
                Tagged::TimeBudget => T::TimeBudget,
                Tagged::Cancelled => T::Cancelled,
            }
        }
    }

    impl From<External> for T {
        fn from(e: External) -> T {
            match e {
                External::Converged {
                    unchanged_iterations,
                } => T::Converged {
                    unchanged_iterations,
                },
                External::Stalled { iterations } => T::Stalled { iterations },
                External::IterationCap => T::IterationCap,
                External::TimeBudget => T::TimeBudget,
                External::Cancelled => T::Cancelled,
            }
        }
    }
}

/// Stored records may also hold the externally tagged form (`{"Converged":
/// {"unchanged_iterations": n}}`, `{"Stalled": {"iterations": n}}`, `"IterationCap"`,
/// `"TimeBudget"`, `"Cancelled"`): both forms read, only the tagged one is written. An object
/// with `kind` reads as the tagged form (its errors name that form's fields and kinds),
/// anything else as the externally tagged form.
impl<'de> Deserialize<'de> for TerminationReason {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let value = serde_json::Value::deserialize(deserializer)?;
        if value.get("kind").is_some() {
            stored::Tagged::deserialize(value)
                .map(Into::into)
                .map_err(D::Error::custom)
        } else {
            stored::External::deserialize(value)
                .map(Into::into)
                .map_err(|e| {
                    D::Error::custom(format!(
                        "a termination reason is an object with `kind` (converged, stalled, \
                         iteration_cap, time_budget or cancelled): {e}"
                    ))
                })
        }
    }
}

/// Default iteration cap. The thesis leaves `n_max` open (NOTES "left open").
pub const DEFAULT_N_MAX: u64 = 1_000;
/// The thesis' stopping criterion: 40 iterations with an unchanged feasible best.
pub const DEFAULT_N_STOP: u32 = 40;

/// Stopping parameters of the executor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExecutorConfig {
    /// Hard cap on iterations (the initial evaluation is iteration 0 and does not count).
    pub n_max: u64,
    /// Cap on iterations while no feasible candidate has been found, when higher than
    /// `n_max`: a run whose best is still penalized at `n_max` searches on up to this many
    /// (and stops at `n_max` as soon as its best is feasible). `None`: `n_max` alone.
    pub n_max_infeasible: Option<u64>,
    /// Unchanged iterations of a feasible best before the run has converged.
    pub n_stop: u32,
    /// Wall-clock budget of the run, if any.
    pub time_budget: Option<Duration>,
    /// Stop a feasible run whose cost no longer falls by a relative amount, if set.
    pub stall: Option<StallRule>,
}

/// A feasible run stops when its best cost has fallen by less than `relative_improvement`
/// of itself over the last `iterations` iterations: the search still creeps (a few grid
/// steps per iteration) but what is left cannot matter at that scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StallRule {
    pub iterations: u32,
    pub relative_improvement: f64,
}

impl Default for ExecutorConfig {
    fn default() -> Self {
        Self {
            n_max: DEFAULT_N_MAX,
            n_max_infeasible: None,
            n_stop: DEFAULT_N_STOP,
            time_budget: None,
            stall: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_stopping_criterion_is_the_thesis_40_iterations() {
        let c = ExecutorConfig::default();
        assert_eq!(
            (c.n_stop, c.n_max, c.time_budget),
            (40, DEFAULT_N_MAX, None)
        );
    }

    fn every_reason() -> [TerminationReason; 5] {
        [
            TerminationReason::Converged {
                unchanged_iterations: 40,
            },
            TerminationReason::Stalled { iterations: 50 },
            TerminationReason::IterationCap,
            TerminationReason::TimeBudget,
            TerminationReason::Cancelled,
        ]
    }

    #[test]
    fn a_termination_reason_is_written_tagged_by_kind_and_reads_back() {
        let written: Vec<_> = every_reason()
            .iter()
            .map(|r| serde_json::to_value(r).unwrap())
            .collect();
        assert_eq!(
            serde_json::Value::Array(written.clone()),
            serde_json::json!([
                { "kind": "converged", "unchanged_iterations": 40 },
                { "kind": "stalled", "iterations": 50 },
                { "kind": "iteration_cap" },
                { "kind": "time_budget" },
                { "kind": "cancelled" },
            ])
        );
        for (value, reason) in written.into_iter().zip(every_reason()) {
            assert_eq!(
                serde_json::from_value::<TerminationReason>(value).unwrap(),
                reason
            );
        }
    }

    #[test]
    fn a_termination_reason_of_an_old_record_still_reads() {
        let old = r#"[{"Converged": {"unchanged_iterations": 40}}, {"Stalled": {"iterations": 50}},
            "IterationCap", "TimeBudget", "Cancelled"]"#;
        let read: Vec<TerminationReason> = serde_json::from_str(old).unwrap();
        assert_eq!(read, every_reason());
    }

    #[test]
    fn a_termination_reason_of_neither_form_is_refused_naming_what_is_wrong() {
        let err = serde_json::from_str::<TerminationReason>(r#"{"kind": "done"}"#)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("unknown variant `done`") && err.contains("iteration_cap"),
            "{err}"
        );
        let err = serde_json::from_str::<TerminationReason>(r#"{"kind": "stalled"}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("missing field `iterations`"), "{err}");
        let err = serde_json::from_str::<TerminationReason>(r#""Done""#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("an object with `kind`"), "{err}");
    }
}
