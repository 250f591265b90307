//! A synthetic PRDL recording at recording scale (slips, sync flips, destroyed syncs, data
//! flips, dropouts, garbage: [`rotorstate::daq::SyntheticRecording`]) and the reference
//! throughputs beside `rotorstate daq decode` (BENCHMARKS.md, "Telemetry at recording scale").
//!
//! ```text
//! cargo run --release -p rotorstate --example daq_recording -- write /tmp/rec.pcm 2048 [spacing]
//! cargo run --release -p rotorstate --example daq_recording -- core /tmp/rec.pcm
//! cargo run --release -p rotorstate --example daq_recording -- copy /tmp/rec.pcm
//! cargo run --release -p rotorstate --example daq_recording -- tagged /tmp/rec.tag 512
//! ```
//!
//! `write` writes about that many MiB and its ground truth to `<file>.truth.json`; `core` reads
//! the file in 4 MiB chunks through the frame synchroniser alone (a sink that sums one word)
//! and checks the lost-frame count against the truth; `copy` reads it in 4 MiB chunks and
//! copies each chunk once more (read plus memcpy: the floor of any decoder); `tagged` writes
//! about that many MiB of buffer-card tagged words for `rotorstate daq channels`: PRDL
//! channels 2, 3, 7–17 at 1000 Hz, channel 2 a 1/rev pulse at 4 Hz, channel 3 a ramp
//! restarting at each pulse, data channel `c` of scan `k` the code `(3k + c) mod 1024`, and
//! channel 12's word of scan 500 of every 100 000 lost (the generator of the CLI test
//! `a_104_mb_tagged_file_goes_to_parquet_in_bounded_memory`).

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::time::Instant;

use rotorstate::daq::{
    channel_of, words_to_le_bytes, Frame, FrameFormat, FrameSynchronizer, SyncSettings,
    SyntheticRecording,
};

const CHUNK: usize = 4 << 20;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage =
        "usage: daq_recording write FILE MIB [SPACING] | core FILE | copy FILE | tagged FILE MIB";
    match args.first().map(String::as_str) {
        Some("write") if args.len() >= 3 => {
            let mib: u64 = args[2].parse().expect("MIB: a whole number");
            let spacing = args.get(3).map_or(1000, |s| s.parse().expect("SPACING"));
            write(&args[1], mib, spacing);
        }
        Some("core") if args.len() == 2 => core(&args[1]),
        Some("copy") if args.len() == 2 => copy(&args[1]),
        Some("tagged") if args.len() == 3 => {
            tagged(&args[1], args[2].parse().expect("MIB: a whole number"))
        }
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
}

fn write(path: &str, mib: u64, spacing: u64) {
    let format = FrameFormat::prdl();
    let frames = mib * (1 << 20) * 8 / format.frame_bits();
    let rec = SyntheticRecording {
        format,
        frames,
        seed: 2026,
        damage_spacing: spacing,
        leading_bits: 1234,
        trailing_bits: 7,
    };
    let t0 = Instant::now();
    let truth = rec
        .write(BufWriter::new(File::create(path).expect("create")))
        .expect("write");
    let s = t0.elapsed().as_secs_f64();
    let json = format!(
        "{{\"frames_sent\": {}, \"bits\": {}, \"lost_frames\": {}, \"gaps\": {}, \"delivered\": {}, \"damages\": {:?}, \"data_flips\": {}}}\n",
        truth.frames_sent,
        truth.bits,
        truth.lost_frames,
        truth.lost.len(),
        truth.frames_sent - truth.lost_frames,
        truth.damages,
        truth.flips.len()
    );
    std::fs::write(format!("{path}.truth.json"), &json).expect("write truth");
    eprintln!(
        "wrote {path} ({} bytes) in {s:.1} s",
        truth.bits.div_ceil(8)
    );
    print!("{json}");
}

fn truth_lost(path: &str) -> Option<u64> {
    let text = std::fs::read_to_string(format!("{path}.truth.json")).ok()?;
    let at = text.find("\"lost_frames\": ")? + 15;
    text[at..].split(',').next()?.trim().parse().ok()
}

fn core(path: &str) {
    let mut file = File::open(path).expect("open");
    let mut buf = vec![0u8; CHUNK];
    let mut sync = FrameSynchronizer::new(FrameFormat::prdl(), SyncSettings::default()).unwrap();
    let mut acc = 0u64;
    let mut sink = |f: &Frame<'_>| acc = acc.wrapping_add(u64::from(f.words[5]));
    let t0 = Instant::now();
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buf).expect("read");
        if n == 0 {
            break;
        }
        bytes += n as u64;
        sync.feed(&buf[..n], &mut sink);
    }
    let s = sync.finish();
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "core: {bytes} bytes in {secs:.3} s = {:.0} MB/s; {} frames, {} lost in {} gaps (truth: {:?}); checksum {acc}",
        bytes as f64 / secs / 1e6,
        s.frames,
        s.lost_frames,
        s.gaps,
        truth_lost(path)
    );
}

fn copy(path: &str) {
    let mut file = File::open(path).expect("open");
    let mut buf = vec![0u8; CHUNK];
    let mut dst = vec![0u8; CHUNK];
    let t0 = Instant::now();
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buf).expect("read");
        if n == 0 {
            break;
        }
        dst[..n].copy_from_slice(&buf[..n]);
        std::hint::black_box(&dst);
        bytes += n as u64;
    }
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "copy: {bytes} bytes in {secs:.3} s = {:.0} MB/s",
        bytes as f64 / secs / 1e6
    );
}

fn tagged(path: &str, mib: u64) {
    let card = rotorstate::daq::synthetic_tagged_card();
    // 13 words of 2 bytes a scan.
    let scans = mib * (1 << 20) / 26;
    let mut f = BufWriter::new(File::create(path).expect("create"));
    let (mut words, mut frame, mut lost) = (Vec::new(), Vec::new(), 0u64);
    for k in 0..scans {
        let data = rotorstate::daq::synthetic_tagged_scan(k);
        frame.clear();
        card.tag_frame(k, &data, &mut frame);
        let lose = k % 100_000 == 500;
        lost += u64::from(lose);
        words.extend(frame.iter().filter(|&&w| !(lose && channel_of(w) == 12)));
        if words.len() >= 1 << 20 {
            f.write_all(&words_to_le_bytes(&words)).expect("write");
            words.clear();
        }
    }
    f.write_all(&words_to_le_bytes(&words)).expect("write");
    f.flush().expect("flush");
    println!("{{\"scans\": {scans}, \"missing_words\": {lost}, \"incomplete_scans\": {lost}}}");
}
