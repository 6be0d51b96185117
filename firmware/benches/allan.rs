//! The Rust half of the side-by-side speed comparison with allantools
//! (`bench/allantools/run.sh speed` runs both on the same data).
//!
//! ```text
//! cargo bench -p firmware --bench allan -- octave FILE.f64 RATE_HZ
//! cargo bench -p firmware --bench allan -- all FILE.f64 RATE_HZ
//! ```
//!
//! `FILE.f64` holds rate samples as little-endian `f64`. Prints one JSON object: the best of
//! a few runs of each variant in wall-clock time (`*_s`) and in CPU time of the process
//! (`*_cpu_s`: on a loaded machine wall-clock time also counts the waits for a core), the
//! curve (for the agreement check), and the peak resident memory.
//!
//! - `octave`: what `allantools.oadev(y, rate, data_type='freq', taus='octave')` computes
//!   (phase integration in place, the deviation and term count at each octave tau), on one
//!   thread; then the same with reckon's full batch curve (noise type, EDF and confidence
//!   interval per tau, rayon).
//! - `all`: every tau, with rayon on all cores and on one thread.

use std::time::Instant;

use fusion_core::allan::{Statistic, ci, phase::freq_to_phase_in_place, taus::TauSet};
use nix::time::{ClockId, clock_gettime};
use reckon::allan::{Taus, curve};

/// CPU time consumed by this process so far (all its threads), seconds.
fn cpu_s() -> f64 {
    let t = clock_gettime(ClockId::CLOCK_PROCESS_CPUTIME_ID).expect("the process CPU clock");
    t.tv_sec() as f64 + t.tv_nsec() as f64 * 1e-9
}

/// Best wall-clock and best CPU time of `runs` runs of `f`, and its last result.
fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (Timing, T) {
    let mut best = Timing {
        wall_s: f64::INFINITY,
        cpu_s: f64::INFINITY,
    };
    let mut out = None;
    for _ in 0..runs {
        let (t, c) = (Instant::now(), cpu_s());
        let r = f();
        best.cpu_s = best.cpu_s.min(cpu_s() - c);
        best.wall_s = best.wall_s.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}

#[derive(Clone, Copy)]
struct Timing {
    wall_s: f64,
    cpu_s: f64,
}

/// Peak resident set size of this process, bytes (Linux).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let [mode, file, rate] = args.as_slice() else {
        eprintln!("usage: cargo bench -p firmware --bench allan -- octave|all FILE.f64 RATE_HZ");
        std::process::exit(2);
    };
    let rate_hz: f64 = rate.parse().expect("RATE_HZ");
    let bytes = std::fs::read(file).expect("FILE.f64");
    let samples: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    drop(bytes);
    let data_bytes = samples.len() * 8;

    // The input buffer is reused for every run: copy the samples back, integrate in place.
    // (`samples` is a second copy kept only to reload it; the computation itself needs the
    // buffer and O(number of taus) more, which `extra_rss_bytes` shows.)
    let mut buf = Vec::with_capacity(samples.len() + 1);
    let load = |buf: &mut Vec<f64>| {
        buf.clear();
        buf.extend_from_slice(&samples);
        buf.push(0.0);
    };
    load(&mut buf);
    let baseline_rss = peak_rss_bytes();
    let result = match mode.as_str() {
        "octave" => {
            let (plain_s, points) = best_of(5, || {
                load(&mut buf);
                freq_to_phase_in_place(&mut buf, rate_hz);
                TauSet::Octave
                    .factors(buf.len())
                    .filter_map(|m| Statistic::Oadev.point(&buf, rate_hz, m))
                    .collect::<Vec<_>>()
            });
            let (full_s, full) = best_of(5, || {
                load(&mut buf);
                freq_to_phase_in_place(&mut buf, rate_hz);
                curve(
                    &buf,
                    rate_hz,
                    Statistic::Oadev,
                    &Taus::default(),
                    ci::ONE_SIGMA,
                )
            });
            serde_json::json!({
                "mode": "octave",
                "samples": samples.len(),
                "oadev_s": plain_s.wall_s,
                "oadev_cpu_s": plain_s.cpu_s,
                "full_curve_s": full_s.wall_s,
                "full_curve_cpu_s": full_s.cpu_s,
                "tau_s": points.iter().map(|p| p.tau_s).collect::<Vec<_>>(),
                "adev": points.iter().map(|p| p.dev).collect::<Vec<_>>(),
                "n_terms": points.iter().map(|p| p.n_terms).collect::<Vec<_>>(),
                "full_points": full.points.len(),
            })
        }
        "all" => {
            load(&mut buf);
            freq_to_phase_in_place(&mut buf, rate_hz);
            let all = Taus::Set(TauSet::All);
            let (par_s, c) = best_of(1, || {
                curve(&buf, rate_hz, Statistic::Oadev, &all, ci::ONE_SIGMA)
            });
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .expect("a one-thread pool");
            let (single_s, _) = best_of(1, || {
                one.install(|| curve(&buf, rate_hz, Statistic::Oadev, &all, ci::ONE_SIGMA))
            });
            serde_json::json!({
                "mode": "all",
                "samples": samples.len(),
                "threads": rayon::current_num_threads(),
                "all_taus_s": par_s.wall_s,
                "all_taus_one_thread_s": single_s.wall_s,
                "all_taus_one_thread_cpu_s": single_s.cpu_s,
                "tau_s": c.points.iter().map(|p| p.point.tau_s).collect::<Vec<_>>(),
                "adev": c.points.iter().map(|p| p.point.dev).collect::<Vec<_>>(),
                "n_terms": c.points.iter().map(|p| p.point.n_terms).collect::<Vec<_>>(),
            })
        }
        other => {
            eprintln!("unknown mode {other:?}: octave or all");
            std::process::exit(2);
        }
    };
    let mut result = result;
    result["data_bytes"] = data_bytes.into();
    let peak = peak_rss_bytes();
    result["peak_rss_bytes"] = peak.into();
    result["extra_rss_bytes"] = peak
        .zip(baseline_rss)
        .map(|(p, b)| p.saturating_sub(b))
        .into();
    println!("{result}");
}
