//! The database: its two backends and their pools, batched submissions on SQLite's one
//! writer, the storage's health and the [`Store`](handle::Store) handle.

#[macro_use]
pub(super) mod backend;
pub(super) mod group_commit;
pub(super) mod handle;
pub(super) mod health;
