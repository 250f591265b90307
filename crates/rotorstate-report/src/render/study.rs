//! `rotorstate study`: what a finished study run prints — the study and its source, the wall
//! time, the key results ([`crate::study::summary`]) and the files written.

use std::fmt::Write;
use std::path::Path;

use rotorstate::study::Study;

/// A finished study run: the study, where its configuration came from, how long it took and
/// the files written into `out`.
#[derive(Debug, Clone, Copy)]
pub struct StudyRun<'a> {
    /// The study.
    pub study: &'a Study,
    /// `preset NAME` or the configuration file.
    pub source: &'a str,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Whether the records were the short ones of a smoke run.
    pub quick: bool,
    /// The directory written.
    pub out: &'a Path,
    /// The files written, relative to `out`.
    pub files: &'a [String],
    /// Settings of the configuration the study did not use
    /// ([`rotorstate::study::unused_settings`]).
    pub notes: &'a [String],
}

/// `study KIND of SOURCE in T s [(quick)]`, a `note:` line per setting not used, the summary
/// lines, then `wrote PATH` per file.
pub fn text(r: &StudyRun<'_>) -> String {
    let quick = if r.quick { " (quick)" } else { "" };
    let (kind, source, wall) = (r.study.kind().name(), r.source, r.wall_s);
    let mut t = format!("study {kind} of {source} in {wall:.1} s{quick}\n");
    for n in r.notes {
        let _ = writeln!(t, "note: {n}");
    }
    for line in crate::study::summary(r.study) {
        let _ = writeln!(t, "{line}");
    }
    for f in r.files {
        let _ = writeln!(t, "wrote {}", r.out.join(f).display());
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorstate::scenario::Config;
    use rotorstate::study::{StudyKind, StudyOptions};

    #[test]
    fn a_study_run_prints_its_header_summary_and_files() {
        let setup = Config::preset("prdl").unwrap().check().unwrap();
        let kind = StudyKind::for_setup(&setup, Some("prdl"));
        let options = StudyOptions::quick();
        let study = rotorstate::study::run(kind, &setup, &options, &mut |_, _| {}).unwrap();
        let files = ["report.html".to_string(), "metrics.json".to_string()];
        let t = text(&StudyRun {
            study: &study,
            source: "preset prdl",
            wall_s: 1.3,
            quick: true,
            out: Path::new("rep"),
            files: &files,
            notes: &[],
        });
        let lines: Vec<&str> = t.lines().collect();
        let header = format!("study {} of preset prdl in 1.3 s (quick)", kind.name());
        assert_eq!(lines[0], header);
        let summary = crate::study::summary(&study);
        assert_eq!(
            lines[1..=summary.len()],
            summary.iter().map(String::as_str).collect::<Vec<_>>()[..]
        );
        assert_eq!(
            lines[summary.len() + 1..],
            ["wrote rep/report.html", "wrote rep/metrics.json"]
        );
    }
}
