//! `cargo bench -p solver-core`: nanoseconds per frequency point of the FRF kernels,
//! and per roller of the three eigensolvers, one thread. (`cabsweep bench` measures
//! the whole sweep.)

use std::hint::black_box;
use std::time::Instant;

use solver_core::batch::{LANES, transfer_batch_on};
use solver_core::eigen::eigenvalues;
use solver_core::frf::{omega, transfer, transfer_with_slope};
use solver_core::isa::Isa;
use solver_core::modes::modes;
use solver_core::qep::eigenpairs;
use solver_core::{Input, Model, Params};

fn main() {
    let model = Model::new(Params::REFERENCE).expect("the reference roller is valid");
    let n = 400_000usize;
    let w: Vec<f64> = (0..n).map(|k| omega(0.1 + 9.9 * k as f64 / n as f64)).collect();
    let per_point = |f: &mut dyn FnMut()| {
        let t = Instant::now();
        f();
        t.elapsed().as_secs_f64() * 1e9 / n as f64
    };
    // The fastest of seven rounds: other tenants of a shared machine only slow one down.
    for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
        let t = (0..7)
            .map(|_| {
                per_point(&mut || {
                    for c in w.chunks_exact(LANES) {
                        let c: &[f64; LANES] = c.try_into().expect("exact chunks");
                        black_box(transfer_batch_on(isa, &model, Input::Road, black_box(c)));
                    }
                })
            })
            .fold(f64::INFINITY, f64::min);
        println!(
            "batched ({LANES} lanes, {isa:?}), H and dH/dw: {t:.1} ns per point (fastest of 7)"
        );
    }
    let single = per_point(&mut || {
        for &x in &w {
            black_box(transfer_with_slope(&model, Input::Road, black_box(x)));
        }
    });
    let faer = per_point(&mut || {
        for &x in &w[..n / 4] {
            black_box(transfer(&model, Input::Road, black_box(x)));
        }
    }) * 4.0;
    println!("one frequency (stack LU), H and dH/dw: {single:.1} ns per point");
    println!("faer reference, H only: {faer:.1} ns per point");

    // The modes of rollers around the reference (the cab mass, a cab mount and the
    // seat stiffness scaled by up to 1.5, so that the solvers see different matrices).
    let rollers: Vec<Model> = (0..2000)
        .map(|k| {
            let s = 1.0 + 0.5 * (f64::from(k) / 2000.0);
            let mut p = Params::REFERENCE;
            (p.m_c, p.k_c1, p.k_s) = (p.m_c * s, p.k_c1 / s, p.k_s * s.sqrt());
            Model::new(p).expect("a scaled reference roller is valid")
        })
        .collect();
    let per_roller = |f: &mut dyn FnMut(&Model)| {
        let t = Instant::now();
        for m in &rollers {
            f(black_box(m));
        }
        t.elapsed().as_secs_f64() * 1e9 / rollers.len() as f64
    };
    let rfi = per_roller(&mut |m| {
        black_box(eigenpairs(m).ok());
    });
    let qr = per_roller(&mut |m| {
        black_box(eigenvalues(&m.state_matrix()).ok());
    });
    let reference = per_roller(&mut |m| {
        black_box(modes(m).ok());
    });
    println!("eigenpairs by Rayleigh functional iteration (the sweep's): {rfi:.0} ns per roller");
    println!("eigenvalues alone by Francis QR (its fallback): {qr:.0} ns per roller");
    println!("modes by faer's eigensolver (the reference route): {reference:.0} ns per roller");
}
