//! Write the assembled FEM matrices of the `bittanti-lovera` blade (uniform, hinged, at its
//! 27 rad/s) for `peers/fem_eigh.py`, and time the banded solve of the 6 lowest modes.
//!
//! `cargo run --release -p rotorstate --example export_fem_matrices -- DIR [ELEMENTS...]`
//!
//! For each element count `n` it writes `DIR/K_n.txt` (`K(Ω) = K_EI + Ω² K_T1`), `DIR/M_n.txt`
//! (dense, one row per line, `%.17e`), `DIR/eig_n.txt` (the 6 eigenvalues found, (rad/s)²), and
//! prints one line `n=<n> dofs=<d> rust_median_s=<t>` (median of 201 timed solves).

use std::fmt::Write as _;
use std::time::Instant;

use rotorstate::blade::FemModel;
use rotorstate::scenario::Config;

fn dense_text(m: &nalgebra::DMatrix<f64>) -> String {
    let mut s = String::new();
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols())
            .map(|j| format!("{:.17e}", m[(i, j)]))
            .collect();
        writeln!(s, "{}", row.join(" ")).expect("string write");
    }
    s
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = args.next().unwrap_or_else(|| "/tmp/rotorstate-fem".into());
    let mut sizes: Vec<usize> = args.map(|a| a.parse()).collect::<Result<_, _>>()?;
    if sizes.is_empty() {
        sizes = vec![50, 100, 200];
    }
    std::fs::create_dir_all(&dir)?;
    for n in sizes {
        let setup = Config::preset_with_overrides(
            "bittanti-lovera",
            &[format!("blade.elements={n}"), "blade.modes=6".into()],
        )?
        .check()?;
        let omega = setup.rotor.speed();
        let fem = FemModel::new(&setup.blade)?;
        let k = fem.stiffness_at(omega);
        std::fs::write(format!("{dir}/K_{n}.txt"), dense_text(&k.to_dense()))?;
        std::fs::write(
            format!("{dir}/M_{n}.txt"),
            dense_text(&fem.mass().to_dense()),
        )?;
        let mut times = Vec::with_capacity(201);
        let mut values = Vec::new();
        for _ in 0..201 {
            let t = Instant::now();
            let pairs = fem.eigenpairs(omega, 6)?;
            times.push(t.elapsed().as_secs_f64());
            values = pairs.values;
        }
        times.sort_by(f64::total_cmp);
        let eig: Vec<String> = values.iter().map(|v| format!("{v:.17e}")).collect();
        std::fs::write(format!("{dir}/eig_{n}.txt"), eig.join("\n") + "\n")?;
        let info = fem.eigenpairs(omega, 6)?.info;
        eprintln!("n={n}: {info:?}");
        eprintln!("n={n} at rest: {:?}", fem.eigenpairs(0.0, 6)?.info);
        println!("n={n} dofs={} rust_median_s={:.6e}", fem.dofs(), times[100]);
    }
    Ok(())
}
