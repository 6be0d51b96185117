//! Opening the sensor: the Pi's I2C bus through `linux-embedded-hal`, or the simulator.

use std::path::Path;

use super::source::{DeviceSettings, FifoSource, MonotonicClock, OpenError};

/// The real ICM-20948 on a Linux I2C bus.
#[cfg(target_os = "linux")]
pub type HardwareSource =
    FifoSource<linux_embedded_hal::I2cdev, linux_embedded_hal::Delay, MonotonicClock>;

/// Opens the ICM-20948 on the Linux I2C bus `bus` (e.g. `/dev/i2c-1`).
///
/// # Errors
/// The bus cannot be opened (missing, or no permission: the message says what to do), or no
/// ICM-20948 answers.
#[cfg(target_os = "linux")]
pub fn open_hardware(bus: &Path, settings: &DeviceSettings) -> Result<HardwareSource, OpenError> {
    let name = bus.display().to_string();
    let i2c = linux_embedded_hal::I2cdev::new(bus).map_err(|e| {
        let text = e.to_string();
        let hint = if text.contains("ermission") {
            " (add yourself to the `i2c` group: sudo usermod -aG i2c $USER, then log in again)"
        } else if text.contains("No such file") {
            " (enable I2C: dtparam=i2c_arm=on in /boot/firmware/config.txt, then reboot; or use --sim SCENARIO)"
        } else {
            ""
        };
        OpenError(format!("no ICM-20948 at 0x{:02x} on {name}: cannot open the bus: {text}{hint}", settings.address))
    })?;
    FifoSource::open(
        i2c,
        linux_embedded_hal::Delay,
        MonotonicClock::new(),
        settings,
        &name,
        false,
    )
}
