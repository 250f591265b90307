//! The fuzz entry points fed a seeded random corpus (plus mutations of valid inputs), so that
//! they run as plain tests where no nightly toolchain is at hand.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rotorstate::daq::{tag, words_to_le_bytes, BitWriter, FrameFormat};

fn mutate(rng: &mut ChaCha8Rng, mut v: Vec<u8>) -> Vec<u8> {
    for _ in 0..rng.random_range(0..20) {
        if v.is_empty() {
            break;
        }
        let i = rng.random_range(0..v.len());
        match rng.random_range(0..4) {
            0 => v[i] ^= 1 << rng.random_range(0..8),
            1 => {
                v.remove(i);
            }
            2 => v.insert(i, rng.random()),
            _ => v.truncate(i),
        }
    }
    v
}

fn pcm(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let f = FrameFormat::prdl();
    let mut w = BitWriter::new();
    w.push_bit(true);
    for _ in 0..rng.random_range(0..30) {
        let d: Vec<u32> = (0..44).map(|_| rng.random::<u32>() & 1023).collect();
        f.encode_frame(&f.frame_with_data(&d), &mut w);
    }
    let mut v = vec![rng.random::<u8>()];
    v.extend(w.into_bytes());
    v
}

#[test]
fn frame_sync_on_a_seeded_corpus() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..400 {
        let v = pcm(&mut rng);
        rotorstate_fuzz::frame_sync(&mutate(&mut rng, v));
        let noise: Vec<u8> = (0..rng.random_range(0..3000))
            .map(|_| rng.random())
            .collect();
        rotorstate_fuzz::frame_sync(&noise);
    }
}

#[test]
fn tagged_words_on_a_seeded_corpus() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..400 {
        let words: Vec<u16> = (0..rng.random_range(0..500))
            .map(|k| tag([2, 3, 7, 17][k % 4], rng.random_range(0..1024)))
            .collect();
        rotorstate_fuzz::tagged_words(&mutate(&mut rng, words_to_le_bytes(&words)));
    }
}

#[test]
fn uff58_on_a_seeded_corpus() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../crates/rotorstate-io/tests/data"
    );
    let seeds: Vec<Vec<u8>> = ["ref_58_ascii.uff", "ref_58b_binary.uff", "ref_15_nodes.uff"]
        .iter()
        .map(|n| std::fs::read(format!("{dir}/{n}")).unwrap())
        .collect();
    for _ in 0..1000 {
        let s = seeds[rng.random_range(0..seeds.len())].clone();
        rotorstate_fuzz::uff58(&mutate(&mut rng, s));
    }
}

/// Inputs a cargo-fuzz run once found to crash or hang, kept under `fuzz/corpus/*_regressions/`
/// and replayed here on every test run.
#[test]
fn frame_sync_on_past_fuzz_findings() {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/frame_sync_regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("regression corpus folder") {
        let data = std::fs::read(entry.expect("folder entry").path()).expect("readable input");
        rotorstate_fuzz::frame_sync(&data);
        n += 1;
    }
    assert!(n > 0, "no regression inputs under {}", dir.display());
}
