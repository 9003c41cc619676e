//! The moving tank's body force (docs/theory.md §10, eq. 10.1), added to the rates of an
//! evaluation in cell order, with its power P_ext (eq. 10.2) summed over fixed chunks in order
//! (bitwise the same for any thread count).

use super::{Powers, Workspace};
use crate::motion::Frame;
use rayon::prelude::*;

/// Points per chunk of the sums.
const CHUNK: usize = 4096;

pub(super) fn pass(ws: &mut Workspace, frame: &Frame, pw: &mut Powers) {
    let fs = &ws.fluid;
    // (p_ext, max |a|²) of each chunk
    let parts: Vec<(f64, f64)> = ws
        .sorted_rates
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, out)| {
            let (mut p, mut amax) = (0.0, 0.0f64);
            for (t, (r, _)) in out.iter_mut().enumerate() {
                let k = c * CHUNK + t;
                let u = [fs.ux[k], fs.uz[k]];
                let b = frame.body([fs.x[k], fs.z[k]], u);
                r.acc[0] += b[0];
                r.acc[1] += b[1];
                p += fs.mass[k] * (u[0] * b[0] + u[1] * b[1]);
                amax = amax.max(r.acc[0] * r.acc[0] + r.acc[1] * r.acc[1]);
            }
            (p, amax)
        })
        .collect();
    let (p_ext, amax) = parts
        .iter()
        .fold((0.0, 0.0f64), |(p, a), &(q, b)| (p + q, a.max(b)));
    pw.budget.ext += p_ext;
    pw.dek_dt += p_ext;
    pw.max_acc = amax.sqrt();
}
