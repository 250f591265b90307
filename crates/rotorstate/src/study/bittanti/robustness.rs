//! §VIII: the identification of case A repeated with a mis-designed filter (approximate
//! shapes, wrong stations; Table 4), and optionally a Monte Carlo over random noise, station and
//! shape errors.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use super::identification::{IdentCase, IdentRow, Identification};
use crate::blade::BladeModes;
use crate::scenario::Setup;
use crate::study::{Stage, StudyError, StudyOptions};

/// §VIII: the identification of case A repeated with a mis-designed filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustnessRow {
    /// What was wrong in the design.
    pub condition: String,
    /// Sensor location error (true − nominal), `x/R`.
    pub station_error: f64,
    /// Whether the filter used approximate polynomial shapes.
    pub approximate_shapes: bool,
    /// The ARX row.
    pub arx: IdentRow,
}

/// Percentiles of a Monte Carlo quantity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Percentiles {
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
}

impl Percentiles {
    /// Linear-interpolated percentiles of the finite values of `v` (NaN if none).
    fn of(mut v: Vec<f64>) -> Self {
        v.retain(|x| x.is_finite());
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            if v.is_empty() {
                return f64::NAN;
            }
            let i = p * (v.len() - 1) as f64;
            let (lo, hi) = (i.floor() as usize, i.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (i - lo as f64)
        };
        Percentiles {
            p5: at(0.05),
            p50: at(0.5),
            p95: at(0.95),
        }
    }
}

/// The robustness study repeated over random noise, location and shape errors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarlo {
    /// Runs.
    pub runs: usize,
    /// Master seed; run `i` uses `seed·1_000_003 + i`.
    pub seed: u64,
    /// SNR of every run, dB.
    pub snr_db: f64,
    /// Standard deviation of the station errors, `x/R`.
    pub station_error_std: f64,
    /// Fraction of runs designed with approximate shapes.
    pub approximate_shape_fraction: f64,
    /// Error covariance percentiles, rad².
    pub error_covariance: Percentiles,
    /// FPE percentiles, rad².
    pub fpe: Percentiles,
    /// Flap RMS error percentiles, rad.
    pub flap_rms_error: Percentiles,
}

/// §VIII.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robustness {
    /// Reference (case A), approximate shapes, 0.01R and 0.02R station errors.
    pub rows: Vec<RobustnessRow>,
    /// Monte Carlo summary when asked for.
    pub monte_carlo: Option<MonteCarlo>,
    /// The verdict (its words are the report's; not a metrics field).
    #[serde(skip)]
    pub verdict: RobustnessVerdict,
}

/// The §VIII verdict: reproduced when the worst mis-designed filter's model has a larger error
/// covariance `Cov[ŷ − y]` (rad²) than the exact design's.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessVerdict {
    /// `worst_error_covariance > exact_error_covariance`.
    pub reproduced: bool,
    /// The largest `Cov[ŷ − y]` of the mis-designed rows (0 if none).
    pub worst_error_covariance: f64,
    /// Its condition.
    pub worst_condition: String,
    /// `Cov[ŷ − y]` of the exact design (case A).
    pub exact_error_covariance: f64,
}

/// The mis-designs of Table 4: condition, station error `x/R`, approximate shapes, case key.
const CONDITIONS: [(&str, f64, bool, &str); 3] = [
    (
        "approximate shapes (polynomial ξ, ξ², ξ³ fits)",
        0.0,
        true,
        "A_shapes",
    ),
    (
        "sensor location error 0.01 R (A.1)",
        0.01,
        false,
        "A1_station_0.01R",
    ),
    (
        "sensor location error 0.02 R (A.2)",
        0.02,
        false,
        "A2_station_0.02R",
    ),
];

/// Run §VIII on `ident`; case A's row is taken from §VII's `identification`.
pub(super) fn run(
    ident: &IdentCase<'_>,
    identification: &Identification,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<Robustness, StudyError> {
    progress(Stage::Robustness, 0.0);
    let r = ident.setup.rotor.radius();
    let exact = identification
        .rows
        .iter()
        .find(|row| row.case == "A")
        .ok_or_else(|| StudyError::Setup("identification case A missing".into()))?;
    let mut rows = vec![RobustnessRow {
        condition: "exact design (case A)".into(),
        station_error: 0.0,
        approximate_shapes: false,
        arx: exact.clone(),
    }];
    for (i, (name, err, approx, key)) in CONDITIONS.iter().enumerate() {
        let base = i as f64 / 3.0;
        let data = ident.run(None, err * r, *approx, options.seed, &mut |f| {
            progress(Stage::Robustness, base + f / 3.0)
        })?;
        rows.push(RobustnessRow {
            condition: name.to_string(),
            station_error: *err,
            approximate_shapes: *approx,
            arx: data.arx(key)?.0,
        });
    }
    progress(Stage::Robustness, 1.0);
    let monte_carlo = if options.monte_carlo > 0 {
        Some(monte_carlo(ident, options, progress)?)
    } else {
        None
    };
    let (worst, worst_condition) = rows
        .iter()
        .skip(1)
        .map(|r| (r.arx.error_covariance, r.condition.clone()))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a });
    let verdict = RobustnessVerdict {
        reproduced: worst > exact.error_covariance,
        worst_error_covariance: worst,
        worst_condition,
        exact_error_covariance: exact.error_covariance,
    };
    Ok(Robustness {
        rows,
        monte_carlo,
        verdict,
    })
}

/// SNR of every Monte Carlo run, dB.
pub const MONTE_CARLO_SNR_DB: f64 = 20.0;
/// Standard deviation of a Monte Carlo run's station error, `x/R`.
pub const MONTE_CARLO_STATION_STD: f64 = 0.01;

/// The seed of Monte Carlo run `index` of a study seeded `seed`: `seed·1_000_003 + index`
/// (wrapping), so runs can be spread over processes or machines and give the same numbers.
pub fn monte_carlo_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_mul(1_000_003).wrapping_add(index as u64)
}

/// One run of the robustness Monte Carlo (docs/model.md §3.6): its draws and the ARX results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MonteCarloRun {
    /// Run index `i`.
    pub index: usize,
    /// Its seed, [`monte_carlo_seed`].
    pub seed: u64,
    /// The station error drawn for both sensors (true − nominal), `x/R`.
    pub station_error: f64,
    /// Whether this run's filter was designed with approximate shapes.
    pub approximate_shapes: bool,
    /// `Cov[ŷ − y]` of the identified ARX model, rad².
    pub error_covariance: f64,
    /// Its FPE, rad².
    pub fpe: f64,
    /// RMS error of the estimated flap against the truth, rad.
    pub flap_rms_error: f64,
}

/// The robustness Monte Carlo of the bittanti-lovera study as a library pipeline (spec → run →
/// summary): §VII's identification experiment repeated over random noise
/// ([`MONTE_CARLO_SNR_DB`]), station errors (σ = [`MONTE_CARLO_STATION_STD`] R, the same draw for
/// both sensors) and shapes (approximate in half the runs). Run `i` depends only on the setup,
/// the record length and [`monte_carlo_seed`]`(seed, i)`, so [`MonteCarloSpec::run_one`] called
/// anywhere — a rayon pool here, Dask workers from Python — gives the same rows, and
/// [`MonteCarloSpec::summarise`] the same [`MonteCarlo`].
#[derive(Debug, Clone)]
pub struct MonteCarloSpec {
    setup: Setup,
    modes: BladeModes,
    duration: f64,
    seed: u64,
}

impl MonteCarloSpec {
    /// The Monte Carlo of `setup` with identification records of `options.ident_s` s and master
    /// seed `options.seed`, as `rotorstate study --monte-carlo` runs it.
    ///
    /// # Errors
    /// [`StudyError`] when the setup cannot run the study (rate below the study's minimum,
    /// fewer than 3 modes, a blade whose modes cannot be computed).
    pub fn new(setup: &Setup, options: &StudyOptions) -> Result<MonteCarloSpec, StudyError> {
        let modes = super::check_study_setup(setup)?;
        Ok(MonteCarloSpec {
            setup: setup.clone(),
            modes,
            duration: options.ident_s,
            seed: options.seed,
        })
    }

    /// Master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Run `index` ([`MonteCarloRun`]).
    ///
    /// # Errors
    /// [`StudyError`] when its simulation, design or fit fails.
    pub fn run_one(&self, index: usize) -> Result<MonteCarloRun, StudyError> {
        let ident = IdentCase::paper(&self.setup, &self.modes, self.duration);
        run_one(&ident, self.seed, index)
    }

    /// Every run `0..runs` in parallel (rayon) and their summary; `progress(done, runs)` is
    /// called on this thread as runs finish.
    ///
    /// # Errors
    /// The first run's [`StudyError`], in index order.
    pub fn run(
        &self,
        runs: usize,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<MonteCarlo, StudyError> {
        Ok(self.summarise(&self.run_rows(runs, progress)?))
    }

    /// Every run `0..runs` in parallel (rayon), in index order: the rows [`MonteCarloSpec::run`]
    /// summarises; `progress(done, runs)` is called on this thread as runs finish.
    ///
    /// # Errors
    /// The first run's [`StudyError`], in index order.
    pub fn run_rows(
        &self,
        runs: usize,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<Vec<MonteCarloRun>, StudyError> {
        let ident = IdentCase::paper(&self.setup, &self.modes, self.duration);
        run_all(&ident, self.seed, runs, progress)
    }

    /// The summary of finished runs (percentiles over the runs given, in any order).
    pub fn summarise(&self, rows: &[MonteCarloRun]) -> MonteCarlo {
        summarise(self.seed, rows)
    }
}

/// Run `index` of the Monte Carlo seeded `seed` on `ident`.
fn run_one(ident: &IdentCase<'_>, seed: u64, index: usize) -> Result<MonteCarloRun, StudyError> {
    let r = ident.setup.rotor.radius();
    let run_seed = monte_carlo_seed(seed, index);
    let mut rng = ChaCha8Rng::seed_from_u64(run_seed);
    let z: f64 = StandardNormal.sample(&mut rng);
    let approx: f64 = StandardNormal.sample(&mut rng);
    let station_error = MONTE_CARLO_STATION_STD * z;
    let row = ident
        .run(
            Some(MONTE_CARLO_SNR_DB),
            station_error * r,
            approx > 0.0,
            run_seed,
            &mut |_| {},
        )
        .and_then(|d| d.arx(&format!("mc{index}")).map(|r| r.0))?;
    Ok(MonteCarloRun {
        index,
        seed: run_seed,
        station_error,
        approximate_shapes: approx > 0.0,
        error_covariance: row.error_covariance,
        fpe: row.fpe,
        flap_rms_error: row.flap_rms_error,
    })
}

fn summarise(seed: u64, rows: &[MonteCarloRun]) -> MonteCarlo {
    let of = |f: fn(&MonteCarloRun) -> f64| Percentiles::of(rows.iter().map(f).collect());
    MonteCarlo {
        runs: rows.len(),
        seed,
        snr_db: MONTE_CARLO_SNR_DB,
        station_error_std: MONTE_CARLO_STATION_STD,
        approximate_shape_fraction: 0.5,
        error_covariance: of(|r| r.error_covariance),
        fpe: of(|r| r.fpe),
        flap_rms_error: of(|r| r.flap_rms_error),
    }
}

/// Runs `0..n` in rayon's pool from a scoped thread; this thread reports progress per finished
/// run (the callback need not be thread-safe).
fn run_all(
    ident: &IdentCase<'_>,
    seed: u64,
    n: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<MonteCarloRun>, StudyError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let done = AtomicUsize::new(0);
    let results: Vec<Result<MonteCarloRun, StudyError>> = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            (0..n)
                .into_par_iter()
                .map(|i| {
                    let row = run_one(ident, seed, i);
                    done.fetch_add(1, Ordering::Relaxed);
                    row
                })
                .collect()
        });
        let mut reported = 0;
        while !worker.is_finished() {
            let d = done.load(Ordering::Relaxed);
            if d != reported {
                reported = d;
                progress(d, n);
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        worker
            .join()
            .unwrap_or_else(|e| std::panic::resume_unwind(e))
    });
    results.into_iter().collect()
}

/// The study's Monte Carlo (see [`MonteCarloSpec`]) on its own identification case.
fn monte_carlo(
    ident: &IdentCase<'_>,
    options: &StudyOptions,
    progress: &mut dyn FnMut(Stage, f64),
) -> Result<MonteCarlo, StudyError> {
    progress(Stage::MonteCarlo, 0.0);
    let n = options.monte_carlo;
    let rows = run_all(ident, options.seed, n, &mut |d, n| {
        progress(Stage::MonteCarlo, d as f64 / n.max(1) as f64)
    })?;
    progress(Stage::MonteCarlo, 1.0);
    Ok(summarise(options.seed, &rows))
}
