//! The lab's own dead-reckoning models (`seed` presets), reproduced exactly.
