//! The live azimuth tracker against the analytic azimuth of synthetic pulse trains and against
//! the batch derivation (`spectral::azimuth_from_pulses`, the policy of `daq channels`).
//!
//! The pulse channel is a sawtooth `s = frac(ψ(t)/2π)` V, threshold 0.5 V: its rising crossings
//! are the passages `ψ = 2π(i + 1/2)`, and linear interpolation between two samples of one ramp
//! is exact when `ψ` is linear in time (constant speed); under a constant angular acceleration
//! `a` it misses the crossing time by at most `a dt²/(8Ω)`, i.e. `a dt²/8` rad.

use std::f64::consts::TAU;

use crate::daq::*;
use crate::spectral::azimuth_from_pulses;

const FS: f64 = 1000.0;

/// The sawtooth of `psi(t)` at `n` samples, and the true azimuth at each.
fn train(n: usize, psi: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let truth: Vec<f64> = (0..n).map(|k| psi(k as f64 / FS)).collect();
    let saw = truth.iter().map(|p| (p / TAU).rem_euclid(1.0)).collect();
    (saw, truth)
}

fn track(signal: &[f64], spec: PulseTrackerSpec) -> (PulseTracker, Vec<AzimuthSample>) {
    let mut t = PulseTracker::new(spec).unwrap();
    let mut out = Vec::with_capacity(signal.len());
    t.push_all(signal, |s| out.push(*s));
    (t, out)
}

/// ψ of the first passage through 2π(i + 1/2) in `truth`: the tracker's ψ = 0.
fn first_pulse_psi(truth: &[f64]) -> f64 {
    let p0 = truth[0] / TAU - 0.5;
    TAU * (p0.floor() + 1.5)
}

#[test]
fn constant_speed_gives_the_analytic_azimuth_and_the_batch_one_after_two_pulses() {
    // 7.3 Hz (45.87 rad/s), 137 samples a revolution, not an integer.
    let omega = TAU * 7.3;
    let (saw, truth) = train(3000, |t| 0.4 + omega * t);
    let (tracker, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    let psi_first = first_pulse_psi(&truth);
    let batch = azimuth_from_pulses(&saw, FS, Some(0.5)).unwrap();
    let second = out
        .iter()
        .position(|s| s.state == TrackState::Locked)
        .unwrap();
    // Before the second pulse: not locked, NaN.
    assert!(out[..second]
        .iter()
        .all(|s| s.state == TrackState::NotLocked && s.psi_rad.is_nan() && s.speed_hz.is_nan()));
    // Locked at the second pulse, 1 + 1/7.3 revolutions after the first sample at the latest.
    assert!(out[second].pulse);
    assert!(second < (FS / 7.3 * 2.2) as usize, "{second}");
    let last_pulse = out.iter().rposition(|s| s.pulse).unwrap();
    for (k, s) in out.iter().enumerate().skip(second) {
        let exact = truth[k] - psi_first;
        // Rounding of the pulse times (ψ of order 100 rad): 1e-9 rad.
        assert!(
            (s.psi_rad - exact).abs() < 1e-9,
            "{k}: {} vs {exact}",
            s.psi_rad
        );
        assert!((s.speed_rad_s - omega).abs() < 1e-9 * omega);
        assert!((s.speed_hz - 7.3).abs() < 1e-9 * 7.3);
        // The batch azimuth counts its pulses from the same first pulse: identical between
        // pulses (the extrapolation after the last pulse too, at constant speed).
        if k <= last_pulse {
            assert!((s.psi_rad - batch[k]).abs() < 1e-9, "{k}");
        }
    }
    // Passages through 2π(i + 1/2) after the first sample.
    let expected = (truth[2999] / TAU - 0.5).floor() - (truth[0] / TAU - 0.5).floor();
    assert_eq!(tracker.pulses(), expected as u64);
    assert_eq!(
        (
            tracker.missed_pulses(),
            tracker.speed_jumps(),
            tracker.unlocks()
        ),
        (0, 0, 0)
    );
}

#[test]
fn a_ramping_speed_stays_within_the_extrapolation_bound_a_t_squared() {
    // ψ = 0.2 + Ω₀ t + a t²/2: from 6 Hz, a = 6 rad/s² (+0.95 Hz/s), 4 s.
    let (w0, a) = (TAU * 6.0, 6.0);
    let (saw, truth) = train(4000, |t| 0.2 + w0 * t + 0.5 * a * t * t);
    let (_, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    let psi_first = first_pulse_psi(&truth);
    let batch = azimuth_from_pulses(&saw, FS, Some(0.5)).unwrap();
    let last_pulse = out.iter().rposition(|s| s.pulse).unwrap();
    // Longest period: the first, 1/6 s. Extrapolating with the last period misses
    // a(T/2)τ + aτ²/2 ≤ aT² at τ = T (module docs); the crossing interpolation a dt²/8 per
    // pulse; the speed Ω(t) − 2π/P_n ≤ a(T/2 + τ) ≤ 1.5 aT.
    let t_max: f64 = 1.0 / 6.0;
    let bound = a * t_max * t_max + a / (FS * FS);
    let (mut worst, mut worst_batch) = (0.0f64, 0.0f64);
    for (k, s) in out.iter().enumerate() {
        if s.state == TrackState::NotLocked {
            continue;
        }
        let t = k as f64 / FS;
        let err = (s.psi_rad - (truth[k] - psi_first)).abs();
        worst = worst.max(err);
        assert!(err <= bound, "{k}: error {err} > {bound}");
        let true_speed = w0 + a * t;
        assert!(
            (s.speed_rad_s - true_speed).abs() <= 1.5 * a * t_max + 1e-6,
            "{k}"
        );
        if k <= last_pulse {
            worst_batch = worst_batch.max((s.psi_rad - batch[k]).abs());
        }
    }
    // The bound is not vacuous: the extrapolation misses a good part of it (at the end of
    // a revolution, a(T/2 + T/2)T ≈ aT²·(T_now/T_max)²).
    assert!(worst > 0.3 * bound, "{worst} vs {bound}");
    // Batch and live differ by the same extrapolation error (the batch one is exact at
    // the pulses and linear between them: its own error is aT²/8).
    assert!(
        worst_batch <= bound + a * t_max * t_max / 8.0,
        "{worst_batch}"
    );
    assert!(worst_batch > 0.1 * bound);
}

#[test]
fn a_smoothed_period_follows_a_constant_speed_exactly_and_lags_a_ramp() {
    let omega = TAU * 5.0;
    let (saw, truth) = train(3000, |t| 1.0 + omega * t);
    let spec = PulseTrackerSpec {
        period_time_constant_s: 0.5,
        ..PulseTrackerSpec::new(FS, 0.5)
    };
    let (_, out) = track(&saw, spec);
    let psi_first = first_pulse_psi(&truth);
    for (k, s) in out.iter().enumerate() {
        if s.state != TrackState::NotLocked {
            assert!((s.psi_rad - (truth[k] - psi_first)).abs() < 1e-9, "{k}");
        }
    }
    assert!(PulseTracker::new(PulseTrackerSpec {
        period_time_constant_s: -1.0,
        ..spec
    })
    .is_err());
}

#[test]
fn a_missed_pulse_is_counted_and_the_azimuth_keeps_its_revolution_count() {
    let omega = TAU * 8.0; // 125 samples a revolution
    let (mut saw, truth) = train(2000, |t| 0.1 + omega * t);
    // Hold the channel low over the 6th crossing (sample 685.5) until the sawtooth has
    // dropped (between samples 748 and 749), so that no crossing is seen there.
    let hole = 650..749;
    for k in hole.clone() {
        saw[k] = 0.0;
    }
    let (tracker, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    assert_eq!(tracker.missed_pulses(), 1);
    assert_eq!(tracker.speed_jumps(), 0);
    let psi_first = first_pulse_psi(&truth);
    // Overdue while the pulse is missing, locked again after the next one.
    assert!(out[hole.clone()]
        .iter()
        .any(|s| s.state == TrackState::Overdue));
    for (k, s) in out.iter().enumerate().skip(811) {
        assert_eq!(s.state, TrackState::Locked, "{k}");
        assert!((s.psi_rad - (truth[k] - psi_first)).abs() < 1e-9, "{k}");
    }
    // Extrapolated through the hole: exact at constant speed.
    for k in hole {
        assert!(
            (out[k].psi_rad - (truth[k] - psi_first)).abs() < 1e-9,
            "{k}"
        );
    }
}

#[test]
fn a_speed_jump_restarts_the_period_and_a_long_silence_unlocks() {
    // 8 Hz for 1 s, then 5 Hz (a period 1.6 times as long: no whole number of revolutions).
    let (w1, w2) = (TAU * 8.0, TAU * 5.0);
    let psi = move |t: f64| {
        if t < 1.0 {
            0.1 + w1 * t
        } else {
            0.1 + w1 + w2 * (t - 1.0)
        }
    };
    let (saw, _) = train(3000, psi);
    let (tracker, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    assert_eq!(tracker.speed_jumps(), 1);
    assert_eq!(tracker.missed_pulses(), 0);
    let end = out.last().unwrap();
    assert!((end.speed_hz - 5.0).abs() < 1e-9, "{}", end.speed_hz);

    // Pulses stop after 1 s (channel at 0 V) and resume at 2 s: overdue, then unlocked
    // (3.25 periods without a pulse), relocked two pulses after they resume.
    let (mut saw, _) = train(3000, |t| 0.1 + w1 * t);
    saw[1000..2000].fill(0.0);
    let (tracker, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    assert_eq!(tracker.unlocks(), 1);
    assert!(out[1100..2000]
        .iter()
        .any(|s| s.state == TrackState::Overdue));
    assert_eq!(out[1999].state, TrackState::NotLocked);
    assert!(out[1999].psi_rad.is_nan());
    assert_eq!(out[2999].state, TrackState::Locked);
    assert!((out[2999].speed_hz - 8.0).abs() < 1e-9);
}

#[test]
fn nan_samples_break_no_crossing_and_bad_settings_are_refused() {
    let omega = TAU * 8.0;
    let (mut saw, truth) = train(1500, |t| 0.1 + omega * t);
    let clean = track(&saw, PulseTrackerSpec::new(FS, 0.5)).1;
    // NaN away from a crossing: the crossing interpolates across it, nothing changes.
    for k in (300..1500).step_by(97) {
        if (saw[k] - 0.5).abs() > 0.1 {
            saw[k] = f64::NAN;
        }
    }
    let (_, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    let psi_first = first_pulse_psi(&truth);
    for k in 400..1500 {
        assert!((out[k].psi_rad - clean[k].psi_rad).abs() < 1e-9);
        assert!((out[k].psi_rad - (truth[k] - psi_first)).abs() < 1e-9);
    }
    for bad in [
        PulseTrackerSpec::new(0.0, 0.5),
        PulseTrackerSpec::new(FS, f64::NAN),
        PulseTrackerSpec {
            tolerance: 0.5,
            ..PulseTrackerSpec::new(FS, 0.5)
        },
    ] {
        let e = PulseTracker::new(bad).unwrap_err().to_string();
        assert!(e.contains("must"), "{e}");
    }
    assert!((PulseTrackerSpec::halfway(0.0, 3.90625) - 1.953125).abs() < 1e-15);
}

#[test]
fn a_spurious_pulse_costs_a_few_revolutions_and_never_a_lock_on_a_fraction_of_the_period() {
    let omega = TAU * 8.0; // pulses at samples 60.5 + 125 i
    let (mut saw, truth) = train(2000, |t| 0.1 + omega * t);
    // A glitch at sample 650, between the pulses at 560.5 and 685.5 (the sawtooth is at
    // 0.22 V there).
    saw[650] = 0.9;
    let (tracker, out) = track(&saw, PulseTrackerSpec::new(FS, 0.5));
    // Periods 0.089 and 0.036 s are each a jump from the one before; the next pulse comes
    // 3.46 periods of 0.036 s later, beyond the 3.25 allowed: the tracker unlocks (at sample
    // 803), takes the pulse at 810.5 as its first and relocks at 935.5 on 0.125 s. The
    // glitch counted one turn, the unlock lost one: the count is right again.
    assert_eq!(tracker.speed_jumps(), 2);
    assert_eq!(tracker.unlocks(), 1);
    assert_eq!(tracker.missed_pulses(), 0);
    let psi_first = first_pulse_psi(&truth);
    for (k, s) in out.iter().enumerate().skip(936) {
        assert!((s.speed_hz - 8.0).abs() < 1e-9, "{k}");
        let d = s.psi_rad - (truth[k] - psi_first);
        assert!(d.abs() < 1e-9, "{k}: {d}");
    }
}
