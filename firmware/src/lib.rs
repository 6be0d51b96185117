//! reckon: a calibrated inertial sensor from a Raspberry Pi 4 and a Waveshare Sense HAT (B)
//! (TDK ICM-20948).
//!
//! The `reckon` binary is a thin wrapper around [`cli::main`]; every subcommand lives in
//! [`commands`] so tests can drive it without a process. The pieces they share:
//!
//! - [`estimate`]: what `reckon run` emits;
//! - [`stream`]: the text, CSV, JSON-lines and binary formats of the stream, and its decoder.

#![deny(unsafe_code, missing_docs)]

pub mod allan;
pub mod cli;
pub mod commands;
pub mod config;
pub mod dead_reckoning;
pub mod estimate;
pub mod io;
pub mod legacy;
pub mod pipeline;
pub mod plots;
pub mod provenance;
pub mod score;
pub mod stream;
