//! Counting contact detections against known contact windows, as Table 1.1 of the thesis
//! does, and the fit of the expected-error model on the contact-free samples.
//!
//! Input: one joint's per-step samples (time, detection flag, ε, ε_exp) and the time
//! intervals during which a contact was applied. Every sample is classified by its time:
//! - **in a window** `[start, end]` (both ends included): a detection there is the
//!   window's; a window with at least one detection is one true positive (TP), however
//!   long or often the flag is up inside it; a window without any is one false negative
//!   (FN);
//! - **in the grace** `(end, end + grace]` after a window (and in no window): ignored. When
//!   a strong contact is released, the joint springs back to its command and |r| briefly
//!   exceeds δ (thesis §1.5: "such cases of exceeding the threshold are not considered as
//!   false positives"); the median filter also holds a detection ⌊n/2⌋ samples after r
//!   falls back;
//! - **contact-free** otherwise: a detection there is a false-positive (FP) sample; each
//!   maximal run of consecutive FP samples is one FP episode (one rising edge), which is
//!   what `fp` counts, as the thesis counts events.
//!
//! Consequences (pinned by the tests): a detection that starts before a window and lasts
//! into it is one FP episode (the part before the window) *and* a TP with latency 0; a
//! detection that bridges two windows close together is a TP for each; when windows
//! overlap, a sample in both belongs to both.
//!
//! The latency of a TP window is counted in samples from the window's first sample to its
//! first detected sample. The fit is NRMSE-fit = 100·(1 − ‖ε − ε_exp‖ / ‖ε − mean(ε)‖) over
//! the contact-free samples only (a touch makes ε differ from ε_exp on purpose).

use serde::Serialize;

/// Default grace after each window end (s).
///
/// Why 0.4 s: when a push on a Pepper arm is released, the low-gain servo snaps the joint
/// back and it overshoots its command (the rebound the thesis does not count as FP), and
/// the median filter (11 samples at 12 ms) keeps the flag up ⌊11/2⌋ = 5 samples (60 ms)
/// longer. Measured on the simulator (LShoulderRoll, still stance, 8 and 12 N pushes on
/// the elbow ramped out over 0.1 s): the last over-threshold sample comes 0.14–0.32 s
/// after the window end; 0.4 s keeps a margin of a few samples, short against the ≥ 1.8 s
/// between the pushes of the Table 1.1 scenarios.
pub const DEFAULT_GRACE: f64 = 0.4;

/// Slack (s) on window bounds: sample times are sums of control periods and touch times
/// are decimal literals, so `k·dt` may miss a bound by a rounding error.
const TIME_TOLERANCE: f64 = 1e-9;

/// A time interval during which a contact is applied (s), ends included.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Window {
    /// First instant of the contact (s).
    pub start: f64,
    /// Last instant of the contact (s).
    pub end: f64,
}

impl Window {
    /// The window `[start, start + duration]`.
    pub fn from_start_duration(start: f64, duration: f64) -> Self {
        Self {
            start,
            end: start + duration,
        }
    }

    fn contains(&self, t: f64) -> bool {
        t >= self.start - TIME_TOLERANCE && t <= self.end + TIME_TOLERANCE
    }

    fn in_grace(&self, t: f64, grace: f64) -> bool {
        t > self.end + TIME_TOLERANCE && t <= self.end + grace + TIME_TOLERANCE
    }
}

/// What happened during one window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WindowOutcome {
    /// The window.
    pub window: Window,
    /// Whether a detection occurred in it (TP) or not (FN).
    pub detected: bool,
    /// Samples from the window's first sample to its first detection (TP only).
    pub latency_steps: Option<usize>,
    /// How many samples fell in the window.
    pub samples: usize,
}

/// Table 1.1 counts of one joint over one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DetectionCounts {
    /// Contact windows.
    pub windows: usize,
    /// Windows with a detection.
    pub tp: usize,
    /// Windows without a detection.
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// False-positive episodes: runs of consecutive detections on contact-free samples.
    pub fp: usize,
    /// Detections on contact-free samples.
    pub fp_samples: usize,
    /// Samples in no window and no grace.
    pub contact_free_samples: usize,
    /// All samples.
    pub samples: usize,
    /// Per window, in the order given.
    pub outcomes: Vec<WindowOutcome>,
}

impl DetectionCounts {
    /// FP samples over contact-free samples; `None` without contact-free samples.
    pub fn fp_rate_per_sample(&self) -> Option<f64> {
        (self.contact_free_samples > 0)
            .then(|| self.fp_samples as f64 / self.contact_free_samples as f64)
    }

    /// Mean latency (samples) over the TP windows; `None` without a TP.
    pub fn mean_latency_steps(&self) -> Option<f64> {
        let l: Vec<usize> = self
            .outcomes
            .iter()
            .filter_map(|o| o.latency_steps)
            .collect();
        (!l.is_empty()).then(|| l.iter().sum::<usize>() as f64 / l.len() as f64)
    }

    /// Sum of the latencies (samples) over the TP windows (to pool runs).
    pub fn latency_sum_steps(&self) -> usize {
        self.outcomes.iter().filter_map(|o| o.latency_steps).sum()
    }
}

/// Where a sample lies relative to the windows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    InWindow,
    Grace,
    Free,
}

fn place(t: f64, windows: &[Window], grace: f64) -> Place {
    if windows.iter().any(|w| w.contains(t)) {
        Place::InWindow
    } else if windows.iter().any(|w| w.in_grace(t, grace)) {
        Place::Grace
    } else {
        Place::Free
    }
}

/// The samples (by index) that lie in no window and no grace: where ε should match ε_exp.
pub fn contact_free_mask(times: &[f64], windows: &[Window], grace: f64) -> Vec<bool> {
    times
        .iter()
        .map(|&t| place(t, windows, grace) == Place::Free)
        .collect()
}

/// Counts detections `flags` (one per sample at `times`) against `windows`, ignoring the
/// `grace` seconds after each window end; see the module documentation.
///
/// Panics if `times` and `flags` differ in length, `grace` is negative or not finite, or
/// a window is not finite or ends before it starts (callers validate user input first).
pub fn count_detections(
    times: &[f64],
    flags: &[bool],
    windows: &[Window],
    grace: f64,
) -> DetectionCounts {
    assert_eq!(times.len(), flags.len(), "one flag per sample");
    assert!(
        grace.is_finite() && grace >= 0.0,
        "grace must be finite and ≥ 0"
    );
    for w in windows {
        assert!(
            w.start.is_finite() && w.end.is_finite() && w.end >= w.start,
            "invalid window {w:?}"
        );
    }
    let mut outcomes: Vec<WindowOutcome> = windows
        .iter()
        .map(|&window| WindowOutcome {
            window,
            detected: false,
            latency_steps: None,
            samples: 0,
        })
        .collect();
    let (mut fp, mut fp_samples, mut free) = (0, 0, 0);
    let mut previous_fp = false;
    for (&t, &flag) in times.iter().zip(flags) {
        let mut is_fp = false;
        match place(t, windows, grace) {
            Place::InWindow => {
                for o in outcomes.iter_mut().filter(|o| o.window.contains(t)) {
                    if flag && !o.detected {
                        o.detected = true;
                        o.latency_steps = Some(o.samples);
                    }
                    o.samples += 1;
                }
            }
            Place::Grace => {}
            Place::Free => {
                free += 1;
                if flag {
                    is_fp = true;
                    fp_samples += 1;
                    if !previous_fp {
                        fp += 1;
                    }
                }
            }
        }
        previous_fp = is_fp;
    }
    let tp = outcomes.iter().filter(|o| o.detected).count();
    DetectionCounts {
        windows: windows.len(),
        tp,
        fn_: windows.len() - tp,
        fp,
        fp_samples,
        contact_free_samples: free,
        samples: times.len(),
        outcomes,
    }
}

/// NRMSE fit (%) of `expected` against `measured`: 100·(1 − ‖m − e‖ / ‖m − mean(m)‖).
///
/// 100 is a perfect fit, 0 is no better than the mean, negative is worse. `None` when
/// empty or when `measured` is constant (the fit is undefined).
pub fn fit_nrmse_percent(measured: &[f64], expected: &[f64]) -> Option<f64> {
    assert_eq!(measured.len(), expected.len(), "one prediction per sample");
    if measured.is_empty() {
        return None;
    }
    let mean = measured.iter().sum::<f64>() / measured.len() as f64;
    let err: f64 = measured
        .iter()
        .zip(expected)
        .map(|(m, e)| (m - e).powi(2))
        .sum::<f64>()
        .sqrt();
    let spread: f64 = measured
        .iter()
        .map(|m| (m - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    (spread > 0.0).then(|| 100.0 * (1.0 - err / spread))
}

/// One joint's recorded run: per sample the time, the detection flag, ε and ε_exp.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointTrace {
    /// Controller time of each sample (s).
    pub times: Vec<f64>,
    /// Detection flag |median(r)| > δ.
    pub flags: Vec<bool>,
    /// Measured tracking error ε (rad).
    pub error: Vec<f64>,
    /// Expected free-motion error ε_exp (rad).
    pub expected: Vec<f64>,
}

impl JointTrace {
    /// Appends one sample.
    pub fn push(&mut self, time: f64, flag: bool, error: f64, expected: f64) {
        self.times.push(time);
        self.flags.push(flag);
        self.error.push(error);
        self.expected.push(expected);
    }
}

/// Counts and model fit of one joint over one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// The detection counts.
    #[serde(flatten)]
    pub counts: DetectionCounts,
    /// NRMSE fit (%) of ε_exp against ε on the contact-free samples.
    pub fit_nrmse_percent: Option<f64>,
}

/// Evaluates `trace` against `windows` with `grace`: counts and fit.
pub fn evaluate(trace: &JointTrace, windows: &[Window], grace: f64) -> Evaluation {
    let counts = count_detections(&trace.times, &trace.flags, windows, grace);
    let free = contact_free_mask(&trace.times, windows, grace);
    let pick = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&free)
            .filter(|(_, &f)| f)
            .map(|(x, _)| *x)
            .collect()
    };
    let fit = fit_nrmse_percent(&pick(&trace.error), &pick(&trace.expected));
    Evaluation {
        counts,
        fit_nrmse_percent: fit,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples at 0, 1, …, n − 1 s (unit steps keep the hand counts readable).
    fn times(n: usize) -> Vec<f64> {
        (0..n).map(|k| k as f64).collect()
    }

    /// Flags from a string: '1' detected, '0' not (one char per sample).
    fn flags(s: &str) -> Vec<bool> {
        s.chars().map(|c| c == '1').collect()
    }

    fn w(start: f64, end: f64) -> Window {
        Window { start, end }
    }

    #[test]
    fn one_detected_one_missed_window_and_one_false_positive() {
        // Windows [2, 4] and [10, 12]; detections at 3–4 (in the first), nothing in the
        // second, and 7–8 outside: 1 TP (latency: sample 3 is the 2nd of the window → 1),
        // 1 FN, 1 FP episode of 2 samples. Contact-free: 15 samples − 6 in windows = 9.
        let f = flags("000110011000000");
        let c = count_detections(&times(15), &f, &[w(2.0, 4.0), w(10.0, 12.0)], 0.0);
        assert_eq!((c.tp, c.fn_, c.fp, c.fp_samples), (1, 1, 1, 2));
        assert_eq!(c.contact_free_samples, 9);
        assert_eq!(c.outcomes[0].latency_steps, Some(1));
        assert_eq!(c.outcomes[1].latency_steps, None);
        assert_eq!(c.mean_latency_steps(), Some(1.0));
        assert_eq!(c.fp_rate_per_sample(), Some(2.0 / 9.0));
    }

    #[test]
    fn many_detections_in_one_window_are_one_true_positive() {
        // Flag toggling inside [1, 6]: still one window, one TP, no FP.
        let f = flags("01010100");
        let c = count_detections(&times(8), &f, &[w(1.0, 6.0)], 0.0);
        assert_eq!((c.tp, c.fn_, c.fp, c.fp_samples), (1, 0, 0, 0));
        assert_eq!(c.outcomes[0].latency_steps, Some(0));
    }

    #[test]
    fn detection_starting_before_a_window_is_an_fp_episode_and_a_tp() {
        // Window [4, 6]; flag up from 2 to 5: samples 2, 3 are before the window (one FP
        // episode of 2 samples), the window's first sample is already detected (latency 0).
        let f = flags("00111100");
        let c = count_detections(&times(8), &f, &[w(4.0, 6.0)], 0.0);
        assert_eq!((c.tp, c.fn_, c.fp, c.fp_samples), (1, 0, 1, 2));
        assert_eq!(c.outcomes[0].latency_steps, Some(0));
    }

    #[test]
    fn two_windows_close_together_bridged_by_one_detection() {
        // Windows [2, 3] and [5, 6], one sample (4) between them; the flag is up 3–6.
        // Each window has a detection (two TPs); sample 4 is contact-free with grace 0,
        // so it is one FP sample, one episode; with grace 1 it is the first window's
        // grace and there is no FP.
        let f = flags("000111100");
        let ws = [w(2.0, 3.0), w(5.0, 6.0)];
        let c = count_detections(&times(9), &f, &ws, 0.0);
        assert_eq!((c.tp, c.fn_, c.fp, c.fp_samples), (2, 0, 1, 1));
        assert_eq!(c.outcomes[0].latency_steps, Some(1));
        assert_eq!(c.outcomes[1].latency_steps, Some(0));
        let c = count_detections(&times(9), &f, &ws, 1.0);
        assert_eq!((c.tp, c.fn_, c.fp, c.fp_samples), (2, 0, 0, 0));
        // Contact-free with grace 1: samples 0, 1, 8 (7 is the second window's grace).
        assert_eq!(c.contact_free_samples, 3);
    }

    #[test]
    fn rebound_after_the_window_is_ignored_within_the_grace_only() {
        // Window [2, 4]; the flag is up 3–4 (contact), down at 5, up again 6–7 (rebound
        // on release). Grace 3 s covers 5–7: no FP. Grace 2 s covers 5–6 only: sample 7 is
        // one FP episode of one sample. Grace 0: 6–7 is one FP episode of 2 samples.
        let f = flags("0001101100");
        let ws = [w(2.0, 4.0)];
        for (grace, fp, fp_samples, free) in [(3.0, 0, 0, 4), (2.0, 1, 1, 5), (0.0, 1, 2, 7)] {
            let c = count_detections(&times(10), &f, &ws, grace);
            assert_eq!(c.tp, 1, "grace {grace}");
            assert_eq!((c.fp, c.fp_samples), (fp, fp_samples), "grace {grace}");
            assert_eq!(c.contact_free_samples, free, "grace {grace}");
        }
    }

    #[test]
    fn separate_false_positive_runs_are_separate_episodes() {
        // No window: three runs of detections → 3 episodes, 6 samples, rate 6/12.
        let f = flags("110011101000");
        let c = count_detections(&times(12), &f, &[], 0.3);
        assert_eq!(
            (c.windows, c.tp, c.fn_, c.fp, c.fp_samples),
            (0, 0, 0, 3, 6)
        );
        assert_eq!(c.fp_rate_per_sample(), Some(0.5));
        assert_eq!(c.mean_latency_steps(), None);
    }

    #[test]
    fn a_window_interrupts_an_fp_run() {
        // Window [3, 3]: flag up 1–5. Samples 1–2 and 4–5 are two FP episodes (the window
        // sample between them breaks the run), and the window is a TP.
        let f = flags("0111110");
        let c = count_detections(&times(7), &f, &[w(3.0, 3.0)], 0.0);
        assert_eq!((c.tp, c.fp, c.fp_samples), (1, 2, 4));
    }

    #[test]
    fn overlapping_windows_share_their_samples() {
        // Windows [1, 4] and [3, 6]; the first detection is at 3, in both: two TPs with
        // latencies 2 (3rd sample of the first) and 0.
        let f = flags("00010000");
        let c = count_detections(&times(8), &f, &[w(1.0, 4.0), w(3.0, 6.0)], 0.0);
        assert_eq!((c.tp, c.fn_, c.fp), (2, 0, 0));
        assert_eq!(c.outcomes[0].latency_steps, Some(2));
        assert_eq!(c.outcomes[1].latency_steps, Some(0));
        assert_eq!(c.mean_latency_steps(), Some(1.0));
    }

    #[test]
    fn window_ends_are_inclusive_with_real_control_periods() {
        // 12 ms samples; window [0.120, 0.240] holds samples 10..=20 (11 samples), even
        // with the rounding of k·0.012 (the window is built the same way as the times).
        let dt = 0.012;
        let t: Vec<f64> = (0..40).map(|k| k as f64 * dt).collect();
        let win = Window::from_start_duration(10.0 * dt, 10.0 * dt);
        let mut f = vec![false; 40];
        f[16] = true;
        let c = count_detections(&t, &f, &[win], 0.0);
        assert_eq!(c.outcomes[0].samples, 11);
        assert_eq!(c.outcomes[0].latency_steps, Some(6));
        assert_eq!(c.contact_free_samples, 29);
    }

    #[test]
    fn nrmse_fit_of_known_signals() {
        // Perfect prediction: 100 %. Predicting the mean: 0 %. ε = [1, −1, 1, −1] (mean 0,
        // ‖ε − mean‖ = 2) against ε_exp = [0.5, −0.5, 0.5, −0.5]: ‖ε − ε_exp‖ = 1 → 50 %.
        let m = [1.0, -1.0, 1.0, -1.0];
        assert_eq!(fit_nrmse_percent(&m, &m), Some(100.0));
        assert_eq!(fit_nrmse_percent(&m, &[0.0; 4]), Some(0.0));
        assert_eq!(fit_nrmse_percent(&m, &[0.5, -0.5, 0.5, -0.5]), Some(50.0));
        // Worse than the mean: ε_exp = −ε, ‖ε − ε_exp‖ = 4 → −100 %.
        assert_eq!(fit_nrmse_percent(&m, &[-1.0, 1.0, -1.0, 1.0]), Some(-100.0));
        assert_eq!(fit_nrmse_percent(&[0.5; 5], &[0.5; 5]), None);
        assert_eq!(fit_nrmse_percent(&[], &[]), None);
    }

    #[test]
    fn evaluate_fits_only_the_contact_free_samples() {
        // ε follows ε_exp except inside the window [2, 3] and its 1 s grace (sample 4),
        // where a touch adds 10: the fit over the contact-free samples is perfect, and
        // would not be if the window counted.
        let mut trace = JointTrace::default();
        for k in 0..8 {
            let t = k as f64;
            let base = if k % 2 == 0 { 1.0 } else { -1.0 };
            let touch = if (2..=4).contains(&k) { 10.0 } else { 0.0 };
            trace.push(t, touch > 0.0, base + touch, base);
        }
        let e = evaluate(&trace, &[w(2.0, 3.0)], 1.0);
        assert_eq!(e.fit_nrmse_percent, Some(100.0));
        assert_eq!((e.counts.tp, e.counts.fp), (1, 0));
        let all = fit_nrmse_percent(&trace.error, &trace.expected).unwrap();
        assert!(all < 50.0, "{all}");
    }

    #[test]
    fn json_names_match_table_1_1() {
        let c = count_detections(&times(3), &flags("010"), &[w(1.0, 1.0)], 0.0);
        let v = serde_json::to_value(&c).unwrap();
        assert_eq!(v["tp"], 1);
        assert_eq!(v["fn"], 0);
        assert_eq!(v["fp"], 0);
    }
}
