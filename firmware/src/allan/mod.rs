//! Allan-deviation analysis of files: what `reckon allan` does, as a library.
//!
//! - [`input`]: reads a canonical trace (every IMU axis, the magnetometer when present) or a
//!   one-column text file;
//! - [`compute`]: the batch curve (deviation, term count, noise type, EDF, confidence
//!   interval per tau; parallel over taus), on [`fusion_core::allan`];
//! - [`report`]: every axis's curve and noise fit ([`fusion_core::allan::identify`]), and what
//!   is made of them: [`json`] (the Allan JSON, shared contract 3, and its conversion to
//!   [`fusion_core::noise::ImuNoise`]), Kalibr's `imu.yaml`, the [`table`], the [`plot`]s;
//! - [`live`]: a running white-noise estimate for `reckon record`.
//!
//! ```no_run
//! use reckon::allan::{Input, Options, analyze};
//!
//! let input = Input::read("still.csv".as_ref(), None, false)?;
//! let report = analyze(input, &Options::default());
//! print!("{}", report.table());
//! report.write_outputs("still_allan".as_ref())?;
//! let noise = report.imu_noise(); // for the Kalman filters
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod compute;
pub mod input;
pub mod json;
pub mod live;
pub mod plot;
pub mod report;
pub mod table;

pub use compute::{Curve, CurvePoint, Taus, curve};
pub use input::{Input, Sensor, Series};
pub use json::{AllanJson, NoiseJson, SeriesJson};
pub use live::LiveNoise;
pub use report::{Axis, Options, Report, analyze};
