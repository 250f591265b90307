//! `rotorstate replay`: send a simulated record (Parquet or CSV, as `rotorstate simulate` writes
//! it) as scan datagrams at its pace times `--speed`, with optional `--faults` (docs/live.md).

use std::path::PathBuf;

use anyhow::{Context, Result};
use rotorstate_io::record::read_record;
use rotorstate_live::replay::{replay, FaultSpec, ReplayReport, Scans};

use crate::common::{print_either, JSON_HELP};

/// Arguments of `rotorstate replay`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A record with `time_s`, `azimuth_rad` and `b{k}_acc{i}_mps2` (Parquet or CSV).
    file: PathBuf,
    /// Where to send: udp://HOST:PORT.
    #[arg(long, default_value = "udp://127.0.0.1:9000")]
    to: String,
    /// Pace: the record's time × 1/speed (1 = real time; 0 = as fast as possible).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Faults: comma-separated gap@ROW+N, pause@ROW+MS, reorder@ROW, duplicate@ROW,
    /// truncate@ROW, garbage@ROW, KIND=P (random per row) and seed=N.
    #[arg(long, default_value = "")]
    faults: String,
    /// Sequence number of the first row.
    #[arg(long, default_value_t = 0)]
    first_seq: u64,
    /// Send the 1/rev pulse level (V, flags bit 0) instead of the azimuth: 0 → 5 V linearly
    /// over the first quarter revolution after each 2πn, 5 V to half a revolution, then 0 V.
    #[arg(long)]
    pulse: bool,
    /// Send the record this many times in a row (sequence numbers continuing).
    #[arg(long, default_value_t = 1)]
    repeat: u64,
    #[arg(long, help = JSON_HELP)]
    json: bool,
}

/// Run the subcommand.
pub fn run(a: Args) -> Result<()> {
    let to = rotorstate_live::udp_url(&a.to, "--to").map_err(anyhow::Error::msg)?;
    if !(a.speed >= 0.0 && a.speed.is_finite()) {
        anyhow::bail!(
            "--speed = {}: expected a finite factor ≥ 0 (0: as fast as possible)",
            a.speed
        );
    }
    let faults: FaultSpec = a.faults.parse().map_err(anyhow::Error::msg)?;
    let record = read_record(&a.file)?;
    let name = a.file.display().to_string();
    let scans = Scans::from_record(&record)
        .map_err(anyhow::Error::msg)
        .context(name.clone())?;
    let scans = if a.pulse {
        scans.with_pulse_level()
    } else {
        scans
    };
    let mut total = ReplayReport::default();
    let mut seq = a.first_seq;
    for i in 0..a.repeat.max(1) {
        let r = replay(&scans, to, a.speed, &faults, seq)
            .with_context(|| format!("sending to {}", a.to))?;
        seq = r.last_seq + 1;
        if i == 0 {
            total.first_seq = r.first_seq;
        }
        add(&mut total, &r);
    }
    let text = || {
        format!(
            "sent {} scans (seq {}..={}) as {} datagrams of {} blades × {} sensors to {} in {:.3} s; \
             faults: {} gaps ({} rows skipped), {} pauses, {} reordered, {} duplicated, {} truncated, \
             {} garbage; {} send errors\n",
            total.scans, total.first_seq, total.last_seq, total.datagrams, scans.blades, scans.sensors,
            a.to, total.seconds, total.gaps, total.skipped, total.pauses, total.reordered,
            total.duplicated, total.truncated, total.garbage, total.send_errors
        )
    };
    print_either(a.json, || &total, text)
}

fn add(t: &mut ReplayReport, r: &ReplayReport) {
    t.datagrams += r.datagrams;
    t.scans += r.scans;
    t.last_seq = r.last_seq;
    t.skipped += r.skipped;
    t.gaps += r.gaps;
    t.pauses += r.pauses;
    t.reordered += r.reordered;
    t.duplicated += r.duplicated;
    t.truncated += r.truncated;
    t.garbage += r.garbage;
    t.seconds += r.seconds;
    t.send_errors += r.send_errors;
}
