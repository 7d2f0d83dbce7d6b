//! How every `relplan bench` figure is taken: repeats of the same work,
//! each timed on the wall clock and on the process's CPU clock, reported as
//! the median with the range of the repeats; and a goal's verdict that
//! says "not met" only when even the fastest repeat misses it.

use std::time::Instant;

/// The process's CPU time so far (user + system, all threads), in seconds.
pub fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a valid pointer to a timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Wall and CPU seconds of each repeat.
#[derive(Clone, Debug, Default)]
pub struct Timing {
    pub wall: Vec<f64>,
    pub cpu: Vec<f64>,
}

fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

impl Timing {
    /// Runs `f` `repeat` times (at least once), timing each.
    pub fn measure<T>(repeat: usize, mut f: impl FnMut() -> T) -> (Timing, T) {
        let mut t = Timing::default();
        let mut last = None;
        for _ in 0..repeat.max(1) {
            let (w, c) = (Instant::now(), cpu_seconds());
            last = Some(std::hint::black_box(f()));
            t.cpu.push(cpu_seconds() - c);
            t.wall.push(w.elapsed().as_secs_f64());
        }
        (t, last.expect("at least one repeat"))
    }

    /// Adds one repeat timed by the caller.
    pub fn push(&mut self, wall: f64, cpu: f64) {
        self.wall.push(wall);
        self.cpu.push(cpu);
    }

    pub fn median(&self) -> f64 {
        median(&self.wall)
    }

    pub fn median_cpu(&self) -> f64 {
        median(&self.cpu)
    }

    pub fn min(&self) -> f64 {
        self.wall.iter().copied().fold(f64::INFINITY, f64::min)
    }

    pub fn max(&self) -> f64 {
        self.wall.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// `12.3 ms (11.9–13.0 over 5 runs; CPU 12.1 ms)`, in units of `scale`
    /// seconds named `unit` (1e-3 and "ms").
    pub fn describe(&self, scale: f64, unit: &str) -> String {
        let n = self.wall.len();
        if n <= 1 {
            return format!(
                "{:.1} {unit} (1 run; CPU {:.1} {unit})",
                self.median() / scale,
                self.median_cpu() / scale
            );
        }
        format!(
            "{:.1} {unit} ({:.1}–{:.1} over {n} runs; CPU {:.1} {unit})",
            self.median() / scale,
            self.min() / scale,
            self.max() / scale,
            self.median_cpu() / scale
        )
    }

    /// Against a goal of at most `goal` seconds: met when every repeat
    /// meets it, not met when none does, and otherwise within the spread
    /// (the repeats cannot tell).
    pub fn verdict(&self, goal: f64) -> &'static str {
        if self.max() <= goal {
            "goal met"
        } else if self.min() > goal {
            "goal not met"
        } else {
            "goal within the spread of the runs"
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdict_needs_every_run_beyond_the_goal() {
        let t = |w: &[f64]| Timing {
            wall: w.to_vec(),
            cpu: w.to_vec(),
        };
        assert_eq!(t(&[0.4, 0.45, 0.49]).verdict(0.5), "goal met");
        assert_eq!(t(&[0.51, 0.6, 0.7]).verdict(0.5), "goal not met");
        assert_eq!(
            t(&[0.45, 0.55, 0.6]).verdict(0.5),
            "goal within the spread of the runs"
        );
        assert_eq!(t(&[1.0, 3.0, 2.0]).median(), 2.0);
        assert_eq!(t(&[1.0, 3.0]).median(), 2.0);
        assert_eq!(
            t(&[0.010, 0.012, 0.011]).describe(1e-3, "ms"),
            "11.0 ms (10.0–12.0 over 3 runs; CPU 11.0 ms)"
        );
    }

    #[test]
    fn cpu_time_advances_with_work() {
        let (t, _) = Timing::measure(1, || {
            (0..3_000_000u64).fold(0u64, |a, x| a ^ x.wrapping_mul(31))
        });
        assert!(t.cpu[0] > 0.0 && t.cpu[0].is_finite(), "{:?}", t.cpu);
    }
}
