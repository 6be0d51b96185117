//! Workspace-level integration tests for reckon live in `tests/`; this library only holds
//! helpers they share.

use std::path::PathBuf;

/// The lab's shared data folder (`../shared` beside the workspace, or `$RECKON_SHARED_DIR`),
/// if it exists. Tests that need it are `#[ignore]`d and named `shared_*`.
#[must_use]
pub fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("RECKON_SHARED_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"),
        PathBuf::from,
    );
    dir.is_dir().then_some(dir)
}
