//! The stored form of a finished plan: its [`PlanResult`] as one gzip-compressed JSON
//! document (the job is stored once, as its canonical document, beside it). This is where a result is encoded, so this is where
//! it is checked: every number must be finite (serde_json would write NaN and ∞ as `null`
//! and the record would not read back), which the encoder proves by decoding what it wrote
//! and comparing it with what it was given. Only on failure are paths formatted.

use crate::job::Job;
use crate::planning::PlanResult;
use flate2::Compression;
use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};

/// A job and the result of planning it: the input of every representation.
#[derive(Debug, Clone)]
pub struct PlanRecord {
    pub job: Job,
    pub result: PlanResult,
}

/// Why a record cannot be encoded or read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// A number is NaN or infinite (`path` names it where serde can tell).
    #[error("the plan result holds a non-finite number at {path}")]
    NonFinite { path: String },
    /// The stored bytes are not a record of this version.
    #[error("the stored plan record cannot be read: {0}")]
    Corrupt(String),
}

/// A record encoded for storage, with the figures a store indexes it by.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodedRecord {
    /// gzip of the record's JSON.
    pub gzip: Vec<u8>,
    /// Bytes of the JSON before compression.
    pub json_bytes: usize,
}

/// The stored form: the result alone. The job is stored once, as the job's canonical
/// document, and joins the result again when the record is read ([`PlanRecord::decode`]);
/// a record written with a copy of the job (`"job"`) still reads, the copy skipped.
#[derive(Serialize)]
struct RecordOut<'a> {
    result: &'a PlanResult,
}

#[derive(Deserialize)]
struct RecordIn {
    result: PlanResult,
}

impl PlanRecord {
    /// Encode for storage; refuses a result with a non-finite number.
    pub fn encode(&self) -> Result<EncodedRecord, RecordError> {
        let json = serde_json::to_vec(&RecordOut {
            result: &self.result,
        })
        .map_err(|e| RecordError::Corrupt(format!("serialising: {e}")))?;
        // NaN != NaN, and a NaN written as `null` reads back as an error or as `None`.
        let exact =
            serde_json::from_slice::<RecordIn>(&json).is_ok_and(|r| r.result == self.result);
        if !exact {
            return Err(RecordError::NonFinite {
                path: non_finite_path(&json),
            });
        }
        Ok(EncodedRecord {
            gzip: gzip(&json),
            json_bytes: json.len(),
        })
    }

    /// Read a stored record back, joined with the `job` it is the result of.
    pub fn decode(gzip_bytes: &[u8], job: Job) -> Result<PlanRecord, RecordError> {
        let json = gunzip(gzip_bytes).map_err(|e| RecordError::Corrupt(e.to_string()))?;
        let stored: RecordIn =
            serde_json::from_slice(&json).map_err(|e| RecordError::Corrupt(e.to_string()))?;
        Ok(PlanRecord {
            job,
            result: stored.result,
        })
    }
}

/// Where a NaN written as `null` breaks the record: the path of the first number that does
/// not read back (a non-finite optional number reads back as absent and is named generally).
fn non_finite_path(json: &[u8]) -> String {
    let de = &mut serde_json::Deserializer::from_slice(json);
    match serde_path_to_error::deserialize::<_, RecordIn>(de) {
        Err(e) => e.path().to_string(),
        Ok(_) => "an optional number of the result".to_string(),
    }
}

/// gzip at the fast level (results are written once and read rarely).
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = GzEncoder::new(Vec::with_capacity(bytes.len() / 4), Compression::fast());
    enc.write_all(bytes).expect("writing to memory");
    enc.finish().expect("writing to memory")
}

/// The bytes of a gzip stream.
pub fn gunzip(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    GzDecoder::new(bytes).read_to_end(&mut out)?;
    Ok(out)
}

/// The record of thesis case 1 planned by the benchmark planner (for tests).
#[cfg(test)]
pub(crate) fn case1_benchmark_record() -> PlanRecord {
    let text = include_str!("../../examples/thesis-case1.json");
    let mut document = Job::from_json_str(text, &crate::job::JobLimits::default())
        .unwrap()
        .document();
    document.planner.kind = crate::job::PlannerKind::Benchmark;
    let job = Job::from_document(document, &crate::job::JobLimits::default()).unwrap();
    let result = crate::planning::plan(&job, crate::planning::PlanControl::default()).unwrap();
    PlanRecord { job, result }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case1_benchmark() -> PlanRecord {
        case1_benchmark_record()
    }

    #[test]
    fn a_record_reads_back_exactly_as_it_was_written() {
        let record = case1_benchmark();
        let encoded = record.encode().unwrap();
        assert!(encoded.gzip.len() < encoded.json_bytes);
        let back = PlanRecord::decode(&encoded.gzip, record.job.clone()).unwrap();
        assert_eq!(back.result, record.result);
        let json = gunzip(&encoded.gzip).unwrap();
        let stored: serde_json::Value = serde_json::from_slice(&json).unwrap();
        assert!(
            stored.get("job").is_none(),
            "the job is stored once, beside the record"
        );
    }

    #[test]
    fn a_non_finite_number_is_refused_with_its_path() {
        let mut record = case1_benchmark();
        record.result.plan.samples[3].q[2] = f64::NAN;
        let err = record.encode().unwrap_err();
        assert_eq!(
            err,
            RecordError::NonFinite {
                path: "result.plan.samples[3].q[2]".into()
            }
        );
        let mut record = case1_benchmark();
        record.result.plan.energy.arm_j = f64::INFINITY;
        let err = record.encode().unwrap_err().to_string();
        assert!(err.contains("result.plan.energy.arm_j"), "{err}");
    }

    /// The termination reason in its externally tagged form (`{"Converged": {…}}`,
    /// `"IterationCap"`) for every tagged one (`{"kind": "converged", …}`) in `v`; how many.
    fn untag_terminations(v: &mut serde_json::Value) -> usize {
        use serde_json::{Value, json};
        match v {
            Value::Object(map) => {
                let mut n = 0;
                if let Some(t) = map.get_mut("termination") {
                    let mut fields = t.as_object().unwrap().clone();
                    let kind = fields.remove("kind").unwrap();
                    let name: String = kind
                        .as_str()
                        .unwrap()
                        .split('_')
                        .map(|w| w[..1].to_uppercase() + &w[1..])
                        .collect();
                    *t = if fields.is_empty() {
                        json!(name)
                    } else {
                        json!({ name: fields })
                    };
                    n += 1;
                }
                n + map.values_mut().map(untag_terminations).sum::<usize>()
            }
            Value::Array(items) => items.iter_mut().map(untag_terminations).sum(),
            _ => 0,
        }
    }

    #[test]
    fn a_record_stored_with_externally_tagged_termination_reasons_still_reads() {
        let text = include_str!("../../examples/thesis-case1.json");
        let mut document = Job::from_json_str(text, &crate::job::JobLimits::default())
            .unwrap()
            .document();
        document.tasks.truncate(1);
        document.planner.kind = crate::job::PlannerKind::Optimized;
        document.planner.max_iterations = 5;
        let job = Job::from_document(document, &crate::job::JobLimits::default()).unwrap();
        let result = crate::planning::plan(&job, crate::planning::PlanControl::default()).unwrap();
        let record = PlanRecord { job, result };
        let encoded = record.encode().unwrap();
        let mut stored: serde_json::Value =
            serde_json::from_slice(&gunzip(&encoded.gzip).unwrap()).unwrap();
        let rewritten = untag_terminations(&mut stored);
        assert!(rewritten > 1, "{rewritten}");
        let old = stored.to_string();
        assert!(
            old.contains(r#""termination":{"Converged":{"unchanged_iterations":"#)
                || old.contains(r#""termination":"IterationCap""#),
            "{old}"
        );
        let back = PlanRecord::decode(&gzip(old.as_bytes()), record.job.clone()).unwrap();
        assert_eq!(back.result, record.result);
    }

    #[test]
    fn a_record_written_with_a_copy_of_its_job_still_reads() {
        let record = case1_benchmark();
        let old = serde_json::json!({
            "job": record.job.document(),
            "result": record.result,
        });
        let back =
            PlanRecord::decode(&gzip(old.to_string().as_bytes()), record.job.clone()).unwrap();
        assert_eq!(back.result, record.result);
    }

    #[test]
    fn bytes_that_are_not_a_record_are_corrupt() {
        let job = case1_benchmark().job;
        assert!(matches!(
            PlanRecord::decode(b"not gzip", job.clone()),
            Err(RecordError::Corrupt(_))
        ));
        assert!(matches!(
            PlanRecord::decode(&gzip(b"{\"job\": 1}"), job),
            Err(RecordError::Corrupt(_))
        ));
    }
}
