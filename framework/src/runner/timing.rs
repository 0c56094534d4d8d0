//! Per-phase timings of the control cycles, kept without allocating per cycle.

/// Bins per factor of ten: a bin is 10^(1/200) ≈ 1.2 % wide, so a median or p99 read off
/// the histogram is within 0.6 % of the true sample.
const BINS_PER_DECADE: usize = 200;
/// Smallest time kept apart (µs): 10 ns, below the resolution of `Instant` on Linux.
const MIN_US: f64 = 1e-2;
/// Decades covered above `MIN_US`: up to 10⁸ µs (100 s); longer samples share the last bin.
const DECADES: usize = 10;
const BINS: usize = BINS_PER_DECADE * DECADES;

/// A histogram of durations on a logarithmic scale, sized once.
#[derive(Clone, Debug)]
pub struct Samples {
    counts: Box<[u32]>,
    total: u64,
}

impl Default for Samples {
    fn default() -> Self {
        Samples {
            counts: vec![0; BINS].into_boxed_slice(),
            total: 0,
        }
    }
}

impl Samples {
    /// Records one duration (µs).
    pub fn push(&mut self, us: f64) {
        let bin = if us.is_finite() && us > MIN_US {
            ((us / MIN_US).log10() * BINS_PER_DECADE as f64) as usize
        } else {
            0
        };
        self.counts[bin.min(BINS - 1)] += 1;
        self.total += 1;
    }

    /// Number of samples.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The `q`-quantile (0 ≤ q ≤ 1) in µs, as the geometric centre of its bin; 0 without
    /// samples.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.total == 0 {
            return 0.0;
        }
        // The same rank as a sorted list's `(len − 1) q` rounded.
        let rank = ((self.total - 1) as f64 * q).round() as u64;
        let mut seen = 0u64;
        for (bin, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen > rank {
                let exponent = (bin as f64 + 0.5) / BINS_PER_DECADE as f64;
                return MIN_US * 10f64.powf(exponent);
            }
        }
        0.0
    }

    /// Median and 99th percentile (µs).
    pub fn median_p99(&self) -> (f64, f64) {
        (self.quantile(0.5), self.quantile(0.99))
    }
}

/// The phases of one control cycle, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The interface reads the sensors into the robots.
    Read,
    /// The observers estimate.
    Observers,
    /// The FSM runs its active state(s).
    Fsm,
    /// Kinematics, task and constraint updates and QP assembly.
    Build,
    /// The QP solve.
    Solve,
    /// The checks of the solution, integration and desired torques.
    Integrate,
    /// The interface sends the commands (and, in simulation, advances the plant).
    Write,
    /// The log row.
    Log,
    /// The whole cycle.
    Cycle,
}

impl Phase {
    /// Every phase, in cycle order (the whole cycle last).
    pub const ALL: [Phase; 9] = [
        Phase::Read,
        Phase::Observers,
        Phase::Fsm,
        Phase::Build,
        Phase::Solve,
        Phase::Integrate,
        Phase::Write,
        Phase::Log,
        Phase::Cycle,
    ];

    /// The phase's name in summaries and JSON (`build`, `solve`, …).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Read => "read",
            Phase::Observers => "observers",
            Phase::Fsm => "fsm",
            Phase::Build => "build",
            Phase::Solve => "solve",
            Phase::Integrate => "integrate",
            Phase::Write => "write",
            Phase::Log => "log",
            Phase::Cycle => "cycle",
        }
    }
}

/// One histogram per phase.
#[derive(Clone, Debug, Default)]
pub struct PhaseTimes {
    samples: [Samples; 9],
}

impl PhaseTimes {
    /// Records one duration (µs) of `phase`.
    pub fn push(&mut self, phase: Phase, us: f64) {
        self.samples[phase as usize].push(us);
    }

    /// The samples of `phase`.
    pub fn get(&self, phase: Phase) -> &Samples {
        &self.samples[phase as usize]
    }

    /// Median and p99 (µs) of every phase that has samples, in cycle order.
    pub fn summary(&self) -> Vec<PhaseTiming> {
        Phase::ALL
            .iter()
            .filter(|p| !self.get(**p).is_empty())
            .map(|&p| {
                let (median_us, p99_us) = self.get(p).median_p99();
                PhaseTiming {
                    phase: p.name(),
                    median_us,
                    p99_us,
                    samples: self.get(p).len(),
                }
            })
            .collect()
    }
}

/// Median and p99 of one phase over a run.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseTiming {
    /// The phase's name (see [`Phase::name`]).
    pub phase: &'static str,
    /// Median (µs).
    pub median_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// Cycles timed.
    pub samples: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_within_a_bin_of_the_sorted_samples() {
        let mut s = Samples::default();
        // 1, 2, …, 1000 µs: the median (rank 500 of 0..999 rounded) is 501 µs, p99 990 µs.
        for k in 1..=1000 {
            s.push(k as f64);
        }
        let (m, p) = s.median_p99();
        // Half a bin: 10^(0.5/200) − 1 ≈ 0.58 %.
        assert!((m / 501.0 - 1.0).abs() < 0.006, "{m}");
        assert!((p / 990.0 - 1.0).abs() < 0.006, "{p}");
        assert_eq!(Samples::default().median_p99(), (0.0, 0.0));
    }
}
