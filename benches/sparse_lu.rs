//! The unit of cost of the film solver: faer's numeric sparse LU (and its triangular solve) on
//! the film's 5-point, θ-periodic pattern at 24 × 240 and 12 × 120, supernodal vs simplicial.
//! Values are a Poiseuille-like M-matrix; the cost depends on the pattern, not the values.

use criterion::{criterion_group, criterion_main, Criterion};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor::PartialPivLuParams;
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuSymbolicParams, NumericLu};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Par, Spec};
use std::hint::black_box;

fn film_matrix(nz: usize, nc: usize) -> SparseColMat<usize, f64> {
    let idx = |j: usize, k: usize| j * nz + k;
    let mut t = Vec::new();
    for j in 0..nc {
        for k in 0..nz {
            let c = idx(j, k);
            let mut d = 0.0;
            for (jj, w) in [((j + nc - 1) % nc, 1.3), ((j + 1) % nc, 0.7)] {
                t.push(Triplet::new(idx(jj, k), c, -w));
                d += w;
            }
            for (kk, ok) in [(k.wrapping_sub(1), k > 0), (k + 1, k + 1 < nz)] {
                if ok {
                    t.push(Triplet::new(idx(j, kk), c, -5.0));
                }
                d += if ok { 5.0 } else { 10.0 };
            }
            t.push(Triplet::new(c, c, d));
        }
    }
    SparseColMat::try_new_from_triplets(nz * nc, nz * nc, &t).unwrap()
}

fn lu(c: &mut Criterion) {
    let mut g = c.benchmark_group("faer_lu");
    g.sample_size(30);
    for (nz, nc) in [(24, 240), (12, 240), (12, 120), (8, 64)] {
        let a = film_matrix(nz, nc);
        for (name, thr) in [
            ("supernodal", SupernodalThreshold::FORCE_SUPERNODAL),
            ("simplicial", SupernodalThreshold::FORCE_SIMPLICIAL),
        ] {
            let sym = factorize_symbolic_lu(
                a.symbolic(),
                LuSymbolicParams {
                    supernodal_flop_ratio_threshold: thr,
                    ..Default::default()
                },
            )
            .unwrap();
            let req = StackReq::any_of(&[
                sym.factorize_numeric_lu_scratch::<f64>(
                    Par::Seq,
                    Spec::<PartialPivLuParams, f64>::default(),
                ),
                sym.solve_in_place_scratch::<f64>(1, Par::Seq),
            ]);
            let mut mem = MemBuffer::new(req);
            let mut num = NumericLu::new();
            g.bench_function(format!("{nz}x{nc}_{name}_numeric"), |b| {
                b.iter(|| {
                    sym.factorize_numeric_lu(
                        &mut num,
                        a.as_ref(),
                        Par::Seq,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                    .map(|_| ())
                    .unwrap();
                })
            });
            let l = sym
                .factorize_numeric_lu(
                    &mut num,
                    a.as_ref(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .unwrap();
            let mut x = faer::Mat::<f64>::ones(nz * nc, 1);
            g.bench_function(format!("{nz}x{nc}_{name}_solve"), |b| {
                b.iter(|| {
                    l.solve_in_place_with_conj(
                        faer::Conj::No,
                        x.as_mut(),
                        Par::Seq,
                        MemStack::new(&mut mem),
                    );
                    black_box(&x);
                })
            });
        }
    }
    g.finish();
}

/// The film's structured LU ([`lubeopt::film::BandLu`]) on the same matrices, on the film's
/// own pattern: 24 × 240 full grid, its 12 × 240 mirror half, and the coarse grids.
fn band(c: &mut Criterion) {
    let mut g = c.benchmark_group("band_lu");
    g.sample_size(30);
    for (nz, nc) in [(24, 240), (12, 240), (12, 120), (8, 64)] {
        let pattern = lubeopt::film::FilmPattern::new(lubeopt::film::Grid {
            n_axial: nz,
            n_circ: nc,
        })
        .unwrap();
        let a = film_matrix(nz, nc);
        // The same matrix on the pattern's slots (both are sorted compressed columns).
        let sym = pattern.symbolic();
        let mut values = vec![0.0; pattern.nnz()];
        for col in 0..nz * nc {
            let rows = sym.row_idx_of_col_raw(col);
            let range = sym.col_range(col);
            for (slot, &r) in range.zip(rows) {
                values[slot] = a.as_ref().get(r, col).copied().unwrap_or(0.0);
            }
        }
        // And as a film has it: the second half of the ring cavitated (upwind Couette
        // columns: the diagonal and the downstream cell only), where the ring can be cut.
        let mut cavitated = values.clone();
        for col in nz * nc / 2..nz * nc {
            let downstream = (col + nz) % (nz * nc);
            for (slot, &r) in sym.col_range(col).zip(sym.row_idx_of_col_raw(col)) {
                cavitated[slot] = match r {
                    r if r == col => 1.2,
                    r if r == downstream => -1.0,
                    _ => 0.0,
                };
            }
        }
        // And with a feed groove across the width at the top (column nc/4): identity rows, and
        // no entries in its columns; the band LU makes it the border, leaving a pure band.
        let mut grooved = cavitated.clone();
        let groove = nc / 4;
        for col in 0..nz * nc {
            for (slot, &r) in sym.col_range(col).zip(sym.row_idx_of_col_raw(col)) {
                let (in_col, in_row) = (col / nz == groove, r / nz == groove);
                if in_col || in_row {
                    grooved[slot] = if r == col { 1.0 } else { 0.0 };
                }
            }
        }
        for (name, v) in [
            ("", &values),
            ("_cavitated", &cavitated),
            ("_cavitated_groove", &grooved),
        ] {
            let mut lu = lubeopt::film::BandLu::default();
            g.bench_function(format!("{nz}x{nc}{name}_numeric"), |b| {
                b.iter(|| lu.factorize(&pattern, black_box(v)).unwrap())
            });
            let mut x = vec![1.0; nz * nc];
            g.bench_function(format!("{nz}x{nc}{name}_solve"), |b| {
                b.iter(|| {
                    lu.solve_in_place(&mut x);
                    black_box(&x);
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, lu, band);
criterion_main!(benches);
