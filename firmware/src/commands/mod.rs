//! One module per subcommand: its arguments and its `run`.

pub mod allan;
pub mod calibrate;
pub mod convert;
pub mod demo;
pub mod monitor;
pub mod record;
pub mod replay;
pub mod run;
pub mod sim;
pub mod tilt;
