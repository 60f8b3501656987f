//! `cargo bench -p solver-core`: nanoseconds per frequency point of the FRF kernels,
//! one thread. (`cabsweep bench` measures the whole sweep.)

use std::hint::black_box;
use std::time::Instant;

use solver_core::batch::{Isa, LANES, transfer_batch_on};
use solver_core::frf::{omega, transfer, transfer_with_slope};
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
    for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
        let t = per_point(&mut || {
            for c in w.chunks_exact(LANES) {
                let c: &[f64; LANES] = c.try_into().expect("exact chunks");
                black_box(transfer_batch_on(isa, &model, Input::Road, black_box(c)));
            }
        });
        println!("batched ({LANES} lanes, {isa:?}), H and dH/dw: {t:.1} ns per point");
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
}
