//! The lines `rotorstate study` prints after a run: the headline numbers of each section.

use rotorstate::study::Study;

/// The summary lines of a finished study (no trailing newlines).
pub fn summary(study: &Study) -> Vec<String> {
    let mut out = Vec::new();
    match study {
        Study::BittantiLovera(s) => {
            out.push(format!(
                "  Table 1: |β1 error| 10% R {:.3e} rad, 90% R {:.3e} rad ({:.0}x)",
                s.table1.root_error,
                s.table1.tip_error,
                s.table1.tip_error / s.table1.root_error
            ));
            for r in &s.transients.runs {
                out.push(format!(
                    "  §VI {:<58} steady RMS q1 {:.3e}",
                    r.label, r.rms_error_steady[0]
                ));
            }
            out.push(format!(
                "  placement: K = 1 best {:.3} R, K = 2 best {:?} R",
                s.placement.best_k1.stations[0],
                s.placement
                    .best_k2
                    .stations
                    .iter()
                    .map(|x| (x * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>()
            ));
            for r in &s.identification.rows {
                out.push(format!(
                    "  §VII {:<5} {:<12} FPE {:.3e}  Cov[ŷ−y] {:.3e}  Cov[ŷ−y₀] {:.3e}",
                    r.case,
                    r.model,
                    r.fpe,
                    r.error_covariance,
                    r.error_covariance_noise_free_estimate
                ));
            }
            out.push(format!(
                "  §VII estimator floor Cov[y₀−y] {:.3e}",
                s.identification.estimator_error_covariance
            ));
            for r in &s.robustness.rows {
                out.push(format!(
                    "  §VIII {:<44} Cov[ŷ−y] {:.3e}",
                    r.condition, r.arx.error_covariance
                ));
            }
            if let Some(m) = &s.robustness.monte_carlo {
                out.push(format!(
                    "  §VIII Monte Carlo, {} runs (seed {}): Cov[ŷ−y] {:.3e} / {:.3e} / {:.3e} (5 / 50 / 95 %)",
                    m.runs,
                    m.seed,
                    m.error_covariance.p5,
                    m.error_covariance.p50,
                    m.error_covariance.p95
                ));
            }
        }
        Study::Prdl(s) => {
            let v = &s.verdict;
            out.push(format!("  {}", super::prdl::sensors_words(&v.sensors)));
            out.push(format!("  {}", super::prdl::observer_words(&v.observer)));
            out.push(format!(
                "  {}",
                super::prdl::coefficients_words(&v.coefficients)
            ));
        }
    }
    out
}
