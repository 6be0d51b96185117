//! Zero-velocity detection.
