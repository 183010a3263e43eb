//! Viterbi decoding through the script's HMM: log domain, one pass over the steps, cost
//! O(steps × states in the band), no recursion.
//!
//! Long files are searched in a diagonal band: state `s` of `S` is considered at step `t` of
//! `T` only within `band` steps of `s·T/S`, where a constant speaking rate would put it. Files
//! up to twice the band are searched whole; longer ones cost time and memory linear in their
//! length instead of in length × script length.

use crate::graph::Graph;

/// Log-probability of an impossible path.
const IMPOSSIBLE: f32 = f32::NEG_INFINITY;

/// The states of the best path, one per step; `None` when no path fits (fewer steps than the
/// script's minimum duration).
pub fn best_path(
    graph: &Graph,
    log_probs: &[f32],
    classes: usize,
    band: usize,
) -> Option<Vec<u32>> {
    let steps = log_probs.len() / classes;
    let n = graph.states.len();
    if steps == 0 || n == 0 {
        return None;
    }
    let window = |t: usize| -> (usize, usize) {
        if steps <= 2 * band {
            return (0, n - 1);
        }
        let lo = t.saturating_sub(band) * n / steps;
        let hi = ((t + band) * n).div_ceil(steps).min(n - 1);
        (lo, hi)
    };
    let emit = |t: usize, s: usize| log_probs[t * classes + graph.states[s].class as usize];
    let mut prev = vec![IMPOSSIBLE; n];
    let mut cur = vec![IMPOSSIBLE; n];
    let (lo0, hi0) = window(0);
    for &s in &graph.starts {
        let s = s as usize;
        if (lo0..=hi0).contains(&s) {
            prev[s] = emit(0, s);
        }
    }
    // back[offsets[t] + s - lo(t)]: which predecessor of s the best path to (t, s) came from.
    let mut offsets = Vec::with_capacity(steps + 1);
    let mut back: Vec<u8> = vec![0; hi0 - lo0 + 1];
    offsets.push(0);
    let mut prev_window = (lo0, hi0);
    for t in 1..steps {
        let (lo, hi) = window(t);
        offsets.push(back.len());
        for (s, score) in cur.iter_mut().enumerate().take(hi + 1).skip(lo) {
            let (mut best, mut arg) = (IMPOSSIBLE, 0u8);
            for (k, &p) in graph.preds_of(s).iter().enumerate() {
                if prev[p as usize] > best {
                    best = prev[p as usize];
                    arg = k as u8;
                }
            }
            *score = best + emit(t, s);
            back.push(arg);
        }
        // `cur` must be all impossible before the next step writes its window.
        prev[prev_window.0..=prev_window.1].fill(IMPOSSIBLE);
        std::mem::swap(&mut prev, &mut cur);
        prev_window = (lo, hi);
    }
    let mut s = graph
        .ends
        .iter()
        .map(|&e| e as usize)
        .filter(|&e| prev[e] > IMPOSSIBLE)
        .max_by(|&a, &b| prev[a].total_cmp(&prev[b]))?;
    let mut path = vec![0u32; steps];
    for t in (1..steps).rev() {
        path[t] = s as u32;
        let k = back[offsets[t] + s - window(t).0] as usize;
        s = graph.preds_of(s)[k] as usize;
    }
    path[0] = s as u32;
    Some(path)
}
