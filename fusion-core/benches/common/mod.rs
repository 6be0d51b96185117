//! Inputs the benches share (each bench includes this module and uses part of it).

#![allow(dead_code, reason = "each bench uses a part of these helpers")]

use std::path::Path;

use host_sim::trace::ImuSample;
use nalgebra::Vector3;

/// One AHRS input: gyro rad/s, accel m/s², mag µT, period s.
#[derive(Debug, Clone, Copy)]
pub struct AhrsInput {
    pub gyro: Vector3<f32>,
    pub accel: Vector3<f32>,
    pub mag: Vector3<f32>,
    pub dt: f32,
}

impl AhrsInput {
    /// The ten values of a line of an AHRS input file, in order.
    pub fn values(&self) -> [f32; 10] {
        let (g, a, m) = (self.gyro, self.accel, self.mag);
        [g.x, g.y, g.z, a.x, a.y, a.z, m.x, m.y, m.z, self.dt]
    }
}

/// Reads an AHRS input file: `gx,gy,gz,ax,ay,az,mx,my,mz,dt` per line (rad/s, m/s², µT, s).
///
/// # Panics
/// The file cannot be read or a line is not ten numbers (naming file and line).
pub fn read_ahrs_inputs(path: &Path) -> Vec<AhrsInput> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            let v: Vec<f32> = line
                .split(',')
                .map(|x| {
                    x.trim()
                        .parse()
                        .unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), i + 1))
                })
                .collect();
            assert_eq!(
                v.len(),
                10,
                "{}:{}: expected 10 columns",
                path.display(),
                i + 1
            );
            AhrsInput {
                gyro: Vector3::new(v[0], v[1], v[2]),
                accel: Vector3::new(v[3], v[4], v[5]),
                mag: Vector3::new(v[6], v[7], v[8]),
                dt: v[9],
            }
        })
        .collect()
}

/// Simulated samples as the estimators take them: time ns, gyro rad/s, accel m/s², in `f32`.
pub fn f32_samples(imu: &[ImuSample]) -> Vec<(i64, [f32; 3], [f32; 3])> {
    imu.iter()
        .map(|s| {
            (
                s.t_ns,
                s.gyro_rad_s.map(|v| v as f32),
                s.accel_mps2.map(|v| v as f32),
            )
        })
        .collect()
}
