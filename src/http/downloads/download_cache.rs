//! Rendered downloads kept in memory. A succeeded job's result never changes, so each
//! representation (job, name such as `trajectory.csv`, and the parameter the name is rendered
//! with, such as a sampling rate) is rendered from the job's plan record
//! ([`crate::render`]), hashed and gzip-compressed once — on a blocking thread, not on the
//! async runtime — and later requests are answered from the cache: a lookup, an ETag
//! comparison and a reference-counted body. Concurrent first requests for one representation
//! render it once (moka's `try_get_with`). The cache is bounded by the bytes it holds
//! (`--download-cache-mb`); evicted entries are rendered again. The last few records are
//! kept too, shared with the worker, which adds each record it plans: a job planned here is
//! rendered from the record the planner made; another is read back once, its stored
//! document joined with its record by the engine.

use super::negotiate::{accepts_gzip, etag, none_match};
use crate::http::error::ApiError;
use crate::render::{PlanRecord, gzip};
use crate::runner::engine::PlanEngine;
use crate::runner::worker::PlannedRecords;
use crate::store::{JobId, Store};
use axum::body::Body;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::Response;
use bytes::Bytes;
use std::future::Future;
use std::sync::Arc;

/// One representation in both codings, with their strong ETags.
#[derive(Debug)]
pub struct Prepared {
    content_type: &'static str,
    identity: Bytes,
    identity_etag: String,
    gzip: Bytes,
    gzip_etag: String,
}

impl Prepared {
    /// Hash `body` and compress it (CPU work: call from a blocking thread for big bodies).
    pub fn new(content_type: &'static str, body: Vec<u8>) -> Self {
        let gzip = gzip(&body);
        Prepared {
            content_type,
            identity_etag: etag(&body, false),
            gzip_etag: etag(&body, true),
            identity: Bytes::from(body),
            gzip: Bytes::from(gzip),
        }
    }

    /// Bytes held (both codings).
    pub fn weight(&self) -> usize {
        self.identity.len() + self.gzip.len()
    }

    /// 200 with the coding `headers` accept, or 304 when `If-None-Match` has its ETag.
    pub fn respond(&self, headers: &HeaderMap) -> Response {
        let gzip = accepts_gzip(headers);
        let (tag, body) = if gzip {
            (&self.gzip_etag, &self.gzip)
        } else {
            (&self.identity_etag, &self.identity)
        };
        let builder = Response::builder()
            .header(
                header::ETAG,
                HeaderValue::from_str(tag).expect("hex is ASCII"),
            )
            .header(header::VARY, "Accept, Accept-Encoding")
            .header(header::CACHE_CONTROL, "no-cache");
        if none_match(headers, tag) {
            return builder
                .status(StatusCode::NOT_MODIFIED)
                .body(Body::empty())
                .expect("a valid response");
        }
        let mut builder = builder.header(header::CONTENT_TYPE, self.content_type);
        if gzip {
            builder = builder.header(header::CONTENT_ENCODING, "gzip");
        }
        builder
            .status(StatusCode::OK)
            .body(Body::from(body.clone()))
            .expect("a valid response")
    }
}

/// Which representation of a job: its name and the parameter it is rendered with (`None`
/// for none; a number's `f64::to_bits`, such as a sampling rate's).
pub type Variant = (&'static str, Option<u64>);

/// Cache of prepared downloads, keyed by job and [`Variant`].
#[derive(Clone)]
pub struct DownloadCache {
    cache: moka::future::Cache<(JobId, Variant), Arc<Prepared>>,
    records: PlannedRecords,
}

impl DownloadCache {
    /// A cache holding at most `max_bytes` of bodies (0: nothing is kept), reading records
    /// through `records`.
    pub fn new(max_bytes: u64, records: PlannedRecords) -> Self {
        DownloadCache {
            cache: moka::future::Cache::builder()
                .max_capacity(max_bytes)
                .weigher(|_, v: &Arc<Prepared>| u32::try_from(v.weight()).unwrap_or(u32::MAX))
                .build(),
            records,
        }
    }

    /// The prepared representation `name` of job `id`, produced by `body` (the uncompressed
    /// bytes) on a miss. Only succeeded jobs may be asked for: their results are immutable.
    pub async fn get_or_render<F>(
        &self,
        id: JobId,
        name: &'static str,
        content_type: &'static str,
        body: F,
    ) -> Result<Arc<Prepared>, ApiError>
    where
        F: Future<Output = Result<Vec<u8>, ApiError>>,
    {
        self.get_or_render_variant(id, (name, None), content_type, body)
            .await
    }

    /// [`Self::get_or_render`] of a representation rendered with a parameter.
    pub async fn get_or_render_variant<F>(
        &self,
        id: JobId,
        variant: Variant,
        content_type: &'static str,
        body: F,
    ) -> Result<Arc<Prepared>, ApiError>
    where
        F: Future<Output = Result<Vec<u8>, ApiError>>,
    {
        let init = async move {
            let body = body.await?;
            let prepared = tokio::task::spawn_blocking(move || Prepared::new(content_type, body))
                .await
                .map_err(|e| ApiError::Internal(format!("rendering task: {e}")))?;
            Ok::<_, ApiError>(Arc::new(prepared))
        };
        self.cache
            .try_get_with((id, variant), init)
            .await
            .map_err(|e: Arc<ApiError>| (*e).clone())
    }

    /// The plan record of succeeded job `id`: the one in memory, or the stored one, its job
    /// rebuilt by `engine` from the stored document (once while it is kept).
    pub async fn record(
        &self,
        store: &Store,
        engine: &Arc<dyn PlanEngine>,
        id: JobId,
    ) -> Result<Arc<PlanRecord>, ApiError> {
        let engine = engine.clone();
        self.records
            .try_get_with(id, async move {
                let stored = match store.stored_plan(id).await {
                    Ok(Some(stored)) => stored,
                    Ok(None) => {
                        return Err(ApiError::Internal(format!(
                            "succeeded job {id} has no stored plan record"
                        )));
                    }
                    Err(e) => return Err(ApiError::from(e)),
                };
                let decoded = tokio::task::spawn_blocking(move || {
                    let job = engine.stored_job(&stored.document).map_err(|e| {
                        ApiError::Internal(format!("the stored job of {id} no longer reads: {e}"))
                    })?;
                    stored.decode(job).map_err(ApiError::from)
                })
                .await
                .map_err(|e| ApiError::Internal(format!("decoding task: {e}")))??;
                Ok(Arc::new(decoded))
            })
            .await
            .map_err(|e: Arc<ApiError>| (*e).clone())
    }

    /// Representation `variant` of succeeded job `id`, rendered from its plan record by
    /// `render` on a miss.
    pub async fn rendered_variant(
        &self,
        store: &Store,
        engine: &Arc<dyn PlanEngine>,
        id: JobId,
        variant: Variant,
        content_type: &'static str,
        render: impl FnOnce(&PlanRecord) -> Result<Vec<u8>, ApiError> + Send + 'static,
    ) -> Result<Arc<Prepared>, ApiError> {
        self.get_or_render_variant(id, variant, content_type, async move {
            let record = self.record(store, engine, id).await?;
            tokio::task::spawn_blocking(move || render(&record))
                .await
                .map_err(|e| ApiError::Internal(format!("rendering task: {e}")))?
        })
        .await
    }

    /// Entries held now (for tests and metrics; moka counts lazily).
    pub async fn entry_count(&self) -> u64 {
        self.cache.run_pending_tasks().await;
        self.cache.entry_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(k.clone(), HeaderValue::from_str(v).unwrap());
        }
        h
    }

    #[tokio::test]
    async fn a_representation_is_rendered_once_and_then_served_from_memory() {
        let cache = DownloadCache::new(1 << 20, crate::runner::worker::planned_records());
        let renders = AtomicUsize::new(0);
        let id = JobId::new();
        for _ in 0..3 {
            let p = cache
                .get_or_render(id, "t.json", "application/json", async {
                    renders.fetch_add(1, Ordering::SeqCst);
                    Ok(b"{\"a\":1}".to_vec())
                })
                .await
                .unwrap();
            assert_eq!(p.identity.as_ref(), b"{\"a\":1}");
        }
        assert_eq!(renders.load(Ordering::SeqCst), 1);
        assert_eq!(cache.entry_count().await, 1);
    }

    #[tokio::test]
    async fn representations_rendered_with_different_parameters_are_cached_apart() {
        let cache = DownloadCache::new(1 << 20, crate::runner::worker::planned_records());
        let id = JobId::new();
        for (rate, body) in [
            (Some(50f64.to_bits()), "50"),
            (None, "stored"),
            (Some(100f64.to_bits()), "100"),
        ] {
            let p = cache
                .get_or_render_variant(id, ("t.csv", rate), "text/csv", async {
                    Ok(body.as_bytes().to_vec())
                })
                .await
                .unwrap();
            assert_eq!(p.identity.as_ref(), body.as_bytes());
        }
        let again = cache
            .get_or_render_variant(id, ("t.csv", Some(50f64.to_bits())), "text/csv", async {
                Ok(b"rendered again".to_vec())
            })
            .await
            .unwrap();
        assert_eq!(again.identity.as_ref(), b"50");
        assert_eq!(cache.entry_count().await, 3);
    }

    #[tokio::test]
    async fn the_gzip_coding_decompresses_to_the_identity_body_and_has_its_own_etag() {
        let body = b"x,y\n1,2\n".repeat(100);
        let p = Prepared::new("text/csv", body.clone());
        let plain = p.respond(&HeaderMap::new());
        let zipped = p.respond(&headers(&[(header::ACCEPT_ENCODING, "gzip")]));
        assert_eq!(zipped.headers()[header::CONTENT_ENCODING], "gzip");
        assert_ne!(
            plain.headers()[header::ETAG],
            zipped.headers()[header::ETAG]
        );
        let bytes = axum::body::to_bytes(zipped.into_body(), usize::MAX)
            .await
            .unwrap();
        let mut out = Vec::new();
        std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut out)
            .unwrap();
        assert_eq!(out, body);
        let tag = plain.headers()[header::ETAG].to_str().unwrap().to_owned();
        let again = p.respond(&headers(&[(header::IF_NONE_MATCH, &tag)]));
        assert_eq!(again.status(), StatusCode::NOT_MODIFIED);
    }

    #[tokio::test]
    async fn a_failed_render_is_an_error_and_is_not_cached() {
        let cache = DownloadCache::new(1 << 20, crate::runner::worker::planned_records());
        let id = JobId::new();
        let err = cache
            .get_or_render(id, "t.json", "application/json", async {
                Err(ApiError::Internal("no stored trajectory".into()))
            })
            .await
            .unwrap_err();
        assert!(err.to_string().contains("no stored trajectory"), "{err}");
        let ok = cache
            .get_or_render(id, "t.json", "application/json", async {
                Ok(b"1".to_vec())
            })
            .await;
        assert!(ok.is_ok());
    }
}
