//! Times (or, under callgrind, counts the instructions of) the film's band LU on a film-like
//! matrix: half the ring pressurised, half cavitated (upwind Couette columns), optionally with a
//! feed groove across the width at a quarter of the ring (the pure-band case of every transient
//! and engine run). BENCHMARKS.md quotes its instruction counts.
//!
//! `cargo run --release --example band_lu_probe -- NZ NC REPS [GROOVE [CAVITATED]]`, e.g.
//! `12 240 300 1`; CAVITATED is the cavitated share of the ring: 0 none, 1 half (the default),
//! 2 all (the elimination's cost without its arithmetic);
//! instructions per factorization and solve: run it under
//! `valgrind --tool=callgrind` with REPS 1 and 6 and take a fifth of the difference.
use std::time::Instant;
fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (nz, nc, reps) = (args[0], args[1], args[2]);
    let pattern = lubeopt::film::FilmPattern::new(lubeopt::film::Grid {
        n_axial: nz,
        n_circ: nc,
    })
    .unwrap();
    let n = nz * nc;
    let mut values = vec![0.0; pattern.nnz()];
    let sym = pattern.symbolic();
    for c in 0..n {
        let j = c / nz;
        let cav = match args.get(4) {
            Some(0) => false,
            Some(2) => true,
            _ => j >= nc / 2,
        };
        for (slot, &r) in sym.col_range(c).zip(sym.row_idx_of_col_raw(c)) {
            values[slot] = if cav {
                if r == c {
                    1.2
                } else if r == (c + nz) % n {
                    -1.0
                } else {
                    0.0
                }
            } else if r == c {
                22.0 + (c % 7) as f64 * 0.1
            } else {
                -(1.0 + ((c * 31 + r) % 5) as f64)
            };
        }
    }
    if args.get(3) == Some(&1) {
        let groove = nc / 4;
        for c in 0..n {
            for (slot, &r) in sym.col_range(c).zip(sym.row_idx_of_col_raw(c)) {
                if c / nz == groove || r / nz == groove {
                    values[slot] = if r == c { 1.0 } else { 0.0 };
                }
            }
        }
    }
    let mut lu = lubeopt::film::BandLu::default();
    let (mut tf, mut ts, mut ts4) = (f64::MAX, f64::MAX, f64::MAX);
    let mut x = vec![1.0; n];
    let mut x4 = vec![1.0; 4 * n];
    for _ in 0..reps {
        let t = Instant::now();
        lu.factorize(&pattern, &values).unwrap();
        tf = tf.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        lu.solve_in_place(&mut x);
        ts = ts.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        lu.solve_many(&mut x4, 4);
        ts4 = ts4.min(t.elapsed().as_secs_f64());
    }
    println!(
        "{nz}x{nc}: factorize {:.1} us, solve {:.1} us, solve x4 {:.1} us ({})",
        tf * 1e6,
        ts * 1e6,
        ts4 * 1e6,
        x[0] + x4[0]
    );
}
