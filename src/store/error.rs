//! Errors of the storage layer.

/// Errors of the storage layer.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    #[error("database migration failed: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A value that would be stored is NaN/∞ (it would become `null`).
    #[error("refusing to store a non-finite number: {0}")]
    NonFinite(String),
    /// A value that would be stored breaks a rule of the schema.
    #[error("refusing to store an invalid value: {0}")]
    Invalid(String),
    /// A stored row cannot be decoded.
    #[error("corrupt row in {table}: {detail}")]
    Corrupt { table: &'static str, detail: String },
}

pub type StoreResult<T> = Result<T, StoreError>;
