//! Elements whose own frequency lies orders of magnitude above the band of the
//! metrics: valid, and evaluated, but a warning. A 1 g seat on 1e10 N/m has a mode
//! at 500 kHz; the solves of either route then resolve the modes in the band only
//! to about `eps (f_e / f_min)^2` of themselves (1e-5 here, against 1e-15 for the
//! reference roller), and the run-time verification allows for that.

use solver_core::exposure::BAND_HZ;
use solver_core::{Param, Params};

use crate::Study;

/// How far above the band's top an element's own frequency is a warning: past it
/// the resolution of the modes in the band falls toward the verification's
/// tolerance (1e-6 at about 200 times).
const FAR_ABOVE_BAND: f64 = 100.0;

/// An element alone: its name, its stiffness parameters and the mass they carry.
struct Element {
    name: &'static str,
    springs: &'static [Param],
    mass: Param,
    /// What to model it by instead, in words.
    instead: &'static str,
}

const ELEMENTS: [Element; 3] = [
    Element {
        name: "the seat on its suspension",
        springs: &[Param::KS],
        mass: Param::MS,
        instead: "a seat this stiff moves with the cab",
    },
    Element {
        name: "the cab bouncing on its mounts",
        springs: &[Param::KC1, Param::KC2],
        mass: Param::MC,
        instead: "a cab this stiffly mounted moves with the frame",
    },
    Element {
        name: "the frame bouncing on the drum and tyres",
        springs: &[Param::KD, Param::KT],
        mass: Param::MB,
        instead: "a frame this stiffly carried moves with the ground",
    },
];

/// The element of `p` whose own frequency `sqrt(k / m) / 2 pi` is more than
/// [`FAR_ABOVE_BAND`] times the band's top, as a warning (the first such element).
fn far(p: &Params) -> Option<String> {
    let top = BAND_HZ.1;
    ELEMENTS.iter().find_map(|e| {
        let k: f64 = e.springs.iter().map(|&s| p.get(s)).sum();
        let m = p.get(e.mass);
        let f = (k / m).sqrt() / std::f64::consts::TAU;
        (f > FAR_ABOVE_BAND * top).then(|| {
            let springs: Vec<String> =
                e.springs.iter().map(|&s| format!("{s} = {:e} N/m", p.get(s))).collect();
            format!(
                "{}: its own frequency sqrt(k / m) / 2 pi = {:.3e} Hz ({} on {} = {} kg) is {:.0} times the band's top {top} Hz: the solves resolve the modes in the band to about eps (f / f_min)^2 of themselves, not to 1e-15, and the verification allows for that; {}",
                e.name,
                f,
                springs.join(" + "),
                e.mass,
                m,
                f / top,
                e.instead
            )
        })
    })
}

/// The warnings of `study`: at the baseline and at the ends of each axis, an
/// element whose own frequency is far above the band.
pub(super) fn warnings(study: &Study) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(w) = far(&study.base) {
        out.push(format!("the baseline: {w}"));
    }
    for (i, a) in study.axes.iter().enumerate() {
        let touched = a.effect.params();
        let touches = |p: Param| touched.contains(&p);
        let relevant =
            ELEMENTS.iter().any(|e| touches(e.mass) || e.springs.iter().any(|&s| touches(s)));
        if !relevant {
            continue;
        }
        let (lo, hi) = a.range();
        for v in [lo, hi] {
            let mut q = study.base;
            a.apply(&mut q, v);
            if let Some(w) = far(&q) {
                out.push(format!("axis[{i}] `{}` = {v}: {w}", a.name));
                break;
            }
        }
    }
    out
}
