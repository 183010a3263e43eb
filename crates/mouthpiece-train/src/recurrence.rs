//! The LSTM recurrence as one candle custom operation with a hand-written backward pass.
//!
//! Why: candle's autograd costs a tensor allocation and a graph node per operation, about 14 per
//! time step forward and more backward, and it computes the recurrent weights' gradient as one
//! small matrix product per step. Here a whole batch's recurrence is one node: per step, the
//! product `h·W_hhᵀ` forward and `δ·W_hh` backward on preallocated buffers, and the weight
//! gradient is a single large product over all steps, which gemm runs far more efficiently.
//!
//! The steps are shared by the training's threads, each owning a range of the units: its columns
//! of every gate and state, one product per gate block, and a barrier per step. Splitting each
//! small per-step product inside gemm instead gained nothing (the threads met after every
//! operation, with far less work in between).
//!
//! Inputs: the pre-activations of the input and bias, `[T·B, 4H]` (computed outside by one
//! product over all steps, so candle's autograd handles `W_ih` and the bias), and `W_hh`
//! `[4H, H]`; output: the hidden states `[T·B, H]`, row t·B + b. Gates are i, f, g, o (PyTorch).
//! `network::tests` hold it to candle's autograd of the same equations.

use std::ops::Range;
use std::sync::{Barrier, Mutex};

use candle_core::{CpuStorage, CustomOp2, Device, Layout, Result, Shape, Tensor};
use gemm::Parallelism;
// The engine's own activations, so training and inference round the same way.
use mouthpiece_core::model::lstm::{sigmoid, tanh};

/// Units per product. gemm picks its algorithm, and with it the order in which an element's
/// terms are summed, by the product's shape; every step's products are made one block of units
/// at a time, whichever worker makes them, so every worker count gives the same bits. A worker
/// takes whole blocks.
const UNIT_BLOCK: usize = 128;

/// The recurrence of one batch; remembers the forward pass's gates and cells for `bwd`.
pub struct Recurrence {
    batch: usize,
    hidden: usize,
    /// Whether to keep the activations for a backward pass (not needed for validation).
    keep: bool,
    /// Threads that share each step, each owning a contiguous range of the units.
    workers: usize,
    saved: Mutex<Option<Activations>>,
}

/// What the backward pass needs from the forward pass.
struct Activations {
    /// Activated gates `[T·B, 4H]`: σ(i), σ(f), tanh(g), σ(o).
    gates: Vec<f32>,
    /// Cell states `[T·B, H]`.
    cells: Vec<f32>,
    /// Hidden states `[T·B, H]` (the output).
    hidden: Vec<f32>,
}

impl Recurrence {
    /// The recurrence for batches of `batch` sequences of an LSTM with `hidden` units, its steps
    /// shared by candle's thread count.
    pub fn new(batch: usize, hidden: usize, keep: bool) -> Self {
        Self::with_workers(batch, hidden, keep, candle_core::utils::get_num_threads())
    }

    /// [`Recurrence::new`] on `workers` threads, at most one per [`UNIT_BLOCK`] units.
    pub fn with_workers(batch: usize, hidden: usize, keep: bool, workers: usize) -> Self {
        Recurrence {
            batch,
            hidden,
            keep,
            workers: workers.clamp(1, hidden.div_ceil(UNIT_BLOCK).max(1)),
            saved: Mutex::new(None),
        }
    }

    /// Runs the recurrence over `pre` (`[T·B, 4H]`) with recurrent weights `w_hh` (`[4H, H]`).
    fn run(&self, pre: &[f32], w_hh: &[f32]) -> Activations {
        let (b, h) = (self.batch, self.hidden);
        let rows = pre.len() / (4 * h);
        let mut act = Activations {
            gates: pre.to_vec(),
            cells: vec![0.0f32; rows * h],
            hidden: vec![0.0f32; rows * h],
        };
        let gates = Shared::new(&mut act.gates, 4 * h);
        let cells = Shared::new(&mut act.cells, h);
        let hidden = Shared::new(&mut act.hidden, h);
        self.on_workers(|units, barrier| {
            for t in 0..rows / b {
                let step = t * b..(t + 1) * b;
                if t > 0 {
                    // Every worker's h_{t−1} is written.
                    barrier.wait();
                    // gates_t += h_{t−1} · W_hhᵀ, this worker's four gate blocks.
                    let prev = hidden.rows(t - 1, b);
                    for q in 0..4 {
                        for block in blocks(&units) {
                            let first = q * h + block.start;
                            let rhs = View::strided(&w_hh[first * h..], h, block.len(), 1, h);
                            gates.product_into(step.clone(), first, true, prev, rhs);
                        }
                    }
                }
                for row in step {
                    // SAFETY: this worker alone touches these units' columns of these rows, and
                    // step t − 1's cells, its own, were written by it.
                    unsafe {
                        let [i, f, g, o] = gates.gate_blocks(row, h, &units);
                        let c_prev = (t > 0).then(|| &*cells.cols(row - b, &units));
                        activate_row(
                            [i, f, g, o],
                            c_prev,
                            cells.cols(row, &units),
                            hidden.cols(row, &units),
                        );
                    }
                }
            }
        });
        act
    }

    /// Backpropagation through time: gradients of the pre-activations and of `W_hh`.
    fn backward(&self, act: &Activations, grad_out: &[f32], w_hh: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let (b, h) = (self.batch, self.hidden);
        let rows = act.hidden.len() / h;
        let steps = rows / b;
        let mut d_gates = vec![0.0f32; rows * 4 * h];
        let mut dh_next = vec![0.0f32; b * h];
        let mut dc_next = vec![0.0f32; b * h];
        let d_gates_shared = Shared::new(&mut d_gates, 4 * h);
        let dh = Shared::new(&mut dh_next, h);
        let dc = Shared::new(&mut dc_next, h);
        self.on_workers(|units, barrier| {
            for t in (0..steps).rev() {
                for r in 0..b {
                    let row = t * b + r;
                    let g = &act.gates[row * 4 * h..(row + 1) * 4 * h];
                    let gate = |q: usize| &g[q * h + units.start..q * h + units.end];
                    // SAFETY: this worker alone touches these units' columns; the other workers
                    // read step t's gate gradients only after the barrier below.
                    unsafe {
                        gate_gradients_row(
                            [gate(0), gate(1), gate(2), gate(3)],
                            own(&act.cells, h, row, &units),
                            (t > 0).then(|| own(&act.cells, h, row - b, &units)),
                            own(grad_out, h, row, &units),
                            dh.cols(r, &units),
                            dc.cols(r, &units),
                            d_gates_shared.gate_blocks(row, h, &units),
                        );
                    }
                }
                if t > 0 {
                    // Every worker's δgates_t is written.
                    barrier.wait();
                    // δh_{t−1} = δgates_t · W_hh, this worker's units.
                    let lhs = d_gates_shared.rows(t, b);
                    for block in blocks(&units) {
                        let rhs = View::strided(&w_hh[block.start..], 4 * h, block.len(), h, 1);
                        dh.product_into(0..b, block.start, false, lhs, rhs);
                    }
                }
            }
        });
        // δW_hh = Σ_t δgates_tᵀ · h_{t−1}: one product over steps 1..T (h_{−1} = 0).
        let mut d_whh = vec![0.0f32; 4 * h * h];
        if steps > 1 {
            let k = (steps - 1) * b;
            let lhs = View::transposed(&d_gates[b * 4 * h..], 4 * h, k);
            matmul(&mut d_whh, lhs, View::rows(&act.hidden[..k * h], k, h));
        }
        (d_gates, d_whh)
    }

    /// Runs `work` on each of the workers with its range of units (whole blocks); they meet at
    /// the barrier once per step.
    fn on_workers(&self, work: impl Fn(Range<usize>, &Barrier) + Sync) {
        let (n, h) = (self.workers, self.hidden);
        let block_count = h.div_ceil(UNIT_BLOCK);
        let edge = |w: usize| (w * block_count / n * UNIT_BLOCK).min(h);
        let units = |w: usize| edge(w)..edge(w + 1);
        let barrier = Barrier::new(n);
        std::thread::scope(|scope| {
            for w in 1..n {
                let (work, barrier) = (&work, &barrier);
                scope.spawn(move || work(units(w), barrier));
            }
            work(units(0), &barrier);
        });
    }
}

/// The blocks of [`UNIT_BLOCK`] units that make up `units` (which starts at a block's start).
fn blocks(units: &Range<usize>) -> impl Iterator<Item = Range<usize>> + '_ {
    units
        .clone()
        .step_by(UNIT_BLOCK)
        .map(|start| start..(start + UNIT_BLOCK).min(units.end))
}

/// The columns `units` of row `row` of the row-major `[rows, width]` matrix in `data`.
fn own<'a>(data: &'a [f32], width: usize, row: usize, units: &Range<usize>) -> &'a [f32] {
    &data[row * width + units.start..row * width + units.end]
}

/// A row-major `[rows, width]` buffer that the workers of one recurrence write in disjoint
/// columns (their own units) while reading whole rows that the barrier has ordered before.
#[derive(Clone, Copy)]
struct Shared {
    ptr: *mut f32,
    len: usize,
    width: usize,
}

// SAFETY: the workers write disjoint columns and read only rows completed before a barrier.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    fn new(data: &mut [f32], width: usize) -> Self {
        Shared {
            ptr: data.as_mut_ptr(),
            len: data.len(),
            width,
        }
    }

    /// Rows `[t·b, (t + 1)·b)` to read, as a matrix.
    fn rows(&self, t: usize, b: usize) -> View<'_> {
        let range = t * b * self.width..(t + 1) * b * self.width;
        assert!(range.end <= self.len, "rows in bounds");
        // SAFETY: in bounds; no worker writes these rows until every worker has passed the
        // next barrier.
        let data = unsafe { std::slice::from_raw_parts(self.ptr.add(range.start), range.len()) };
        View::rows(data, b, self.width)
    }

    /// The columns `units` of row `row`.
    ///
    /// # Safety
    /// No other reference to these elements may be alive while the slice is, and the buffer
    /// must outlive it.
    unsafe fn cols<'a>(self, row: usize, units: &Range<usize>) -> &'a mut [f32] {
        let start = row * self.width + units.start;
        assert!(row * self.width + units.end <= self.len && units.end <= self.width);
        std::slice::from_raw_parts_mut(self.ptr.add(start), units.len())
    }

    /// The four gate blocks' columns `units` of row `row` of a `[rows, 4H]` buffer.
    ///
    /// # Safety
    /// As [`Shared::cols`].
    unsafe fn gate_blocks<'a>(
        self,
        row: usize,
        h: usize,
        units: &Range<usize>,
    ) -> [&'a mut [f32]; 4] {
        [0, 1, 2, 3].map(|q| self.cols(row, &(q * h + units.start..q * h + units.end)))
    }

    /// `self[rows, col..col + rhs.cols] (+)= lhs · rhs`, one thread: the columns must be the
    /// calling worker's own.
    fn product_into(&self, rows: Range<usize>, col: usize, accumulate: bool, lhs: View, rhs: View) {
        assert_eq!((lhs.rows, rhs.rows), (rows.len(), lhs.cols), "shapes");
        assert!(
            col + rhs.cols <= self.width && rows.end * self.width <= self.len,
            "in bounds"
        );
        // SAFETY: the destination is in bounds (above) and these columns are the worker's.
        unsafe {
            gemm_into(
                self.ptr.add(rows.start * self.width + col),
                self.width,
                accumulate,
                lhs,
                rhs,
                Parallelism::None,
            )
        }
    }
}

/// Applies the gate nonlinearities in place and updates the cell and hidden states of one row's
/// units.
fn activate_row(
    [i_gate, f_gate, g_gate, o_gate]: [&mut [f32]; 4],
    prev_cells: Option<&[f32]>,
    cells: &mut [f32],
    hidden: &mut [f32],
) {
    for j in 0..cells.len() {
        let (i, f) = (sigmoid(i_gate[j]), sigmoid(f_gate[j]));
        let (c_hat, o) = (tanh(g_gate[j]), sigmoid(o_gate[j]));
        (i_gate[j], f_gate[j], g_gate[j], o_gate[j]) = (i, f, c_hat, o);
        let c = f * prev_cells.map_or(0.0, |p| p[j]) + i * c_hat;
        cells[j] = c;
        hidden[j] = o * tanh(c);
    }
}

/// One step of the backward pass through one row's gates: δh is the output gradient `grad`
/// plus `dh` (from the next step), δc arrives in `dc`; writes the pre-activation gradients and
/// leaves δc_{t−1} in `dc`. The caller then overwrites `dh` with δh_{t−1}.
fn gate_gradients_row(
    [i, f, c_hat, o]: [&[f32]; 4],
    cells: &[f32],
    prev_cells: Option<&[f32]>,
    grad: &[f32],
    dh: &[f32],
    dc: &mut [f32],
    [di, df, dg, d_o]: [&mut [f32]; 4],
) {
    for j in 0..cells.len() {
        let (i, f, c_hat, o) = (i[j], f[j], c_hat[j], o[j]);
        let tc = tanh(cells[j]);
        let d_hidden = grad[j] + dh[j];
        let d_cell = d_hidden * o * (1.0 - tc * tc) + dc[j];
        let c_prev = prev_cells.map_or(0.0, |p| p[j]);
        di[j] = d_cell * c_hat * i * (1.0 - i);
        df[j] = d_cell * c_prev * f * (1.0 - f);
        dg[j] = d_cell * i * (1.0 - c_hat * c_hat);
        d_o[j] = d_hidden * tc * o * (1.0 - o);
        dc[j] = d_cell * f;
    }
}

/// A strided, read-only matrix: element (r, c) is `data[r·rs + c·cs]`.
#[derive(Clone, Copy)]
struct View<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    rs: usize,
    cs: usize,
}

impl<'a> View<'a> {
    /// The row-major `rows × cols` matrix in `data`.
    fn rows(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, rows, cols, cols, 1)
    }

    /// The transpose of the row-major `cols × rows` matrix in `data`.
    fn transposed(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, rows, cols, 1, rows)
    }

    /// Element (r, c) at `data[r·rs + c·cs]`.
    fn strided(data: &'a [f32], rows: usize, cols: usize, rs: usize, cs: usize) -> Self {
        if rows > 0 && cols > 0 {
            assert!(
                (rows - 1) * rs + (cols - 1) * cs < data.len(),
                "view in bounds"
            );
        }
        View {
            data,
            rows,
            cols,
            rs,
            cs,
        }
    }
}

/// `dst = lhs · rhs` for row-major `dst` (`lhs.rows × rhs.cols`), on candle's thread count.
fn matmul(dst: &mut [f32], lhs: View<'_>, rhs: View<'_>) {
    assert_eq!(rhs.rows, lhs.cols, "inner dimensions");
    assert_eq!(dst.len(), lhs.rows * rhs.cols, "destination size");
    let threads = candle_core::utils::get_num_threads();
    let parallelism = if threads > 1 {
        Parallelism::Rayon(threads)
    } else {
        Parallelism::None
    };
    // SAFETY: `dst` holds the product's elements, row stride `rhs.cols`.
    unsafe { gemm_into(dst.as_mut_ptr(), rhs.cols, false, lhs, rhs, parallelism) }
}

/// `dst (+)= lhs · rhs`, `dst` row-major with row stride `dst_rs`.
///
/// # Safety
/// `dst` must be valid for writes of `lhs.rows` rows of `rhs.cols` elements at that stride, and
/// no other thread may touch those elements meanwhile.
unsafe fn gemm_into(
    dst: *mut f32,
    dst_rs: usize,
    accumulate: bool,
    lhs: View<'_>,
    rhs: View<'_>,
    parallelism: Parallelism,
) {
    let (m, k, n) = (lhs.rows, lhs.cols, rhs.cols);
    assert_eq!(rhs.rows, k, "inner dimensions");
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    // The views' bounds are checked where they are made.
    gemm::gemm(
        m,
        n,
        k,
        dst,
        1,
        dst_rs as isize,
        accumulate,
        lhs.data.as_ptr(),
        lhs.cs as isize,
        lhs.rs as isize,
        rhs.data.as_ptr(),
        rhs.cs as isize,
        rhs.rs as isize,
        if accumulate { 1.0 } else { 0.0 },
        1.0,
        false,
        false,
        false,
        parallelism,
    );
}

fn contiguous_f32<'a>(storage: &'a CpuStorage, layout: &Layout) -> Result<&'a [f32]> {
    let CpuStorage::F32(data) = storage else {
        candle_core::bail!("the LSTM recurrence takes f32 tensors");
    };
    match layout.contiguous_offsets() {
        Some((start, end)) => Ok(&data[start..end]),
        None => candle_core::bail!("the LSTM recurrence takes contiguous tensors"),
    }
}

impl CustomOp2 for Recurrence {
    fn name(&self) -> &'static str {
        "lstm-recurrence"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let (pre, w_hh) = (contiguous_f32(s1, l1)?, contiguous_f32(s2, l2)?);
        let h = self.hidden;
        if l2.dims() != [4 * h, h] || pre.len() % (4 * h * self.batch) != 0 {
            candle_core::bail!(
                "lstm-recurrence: shapes {:?} and {:?} for hidden {h}",
                l1.dims(),
                l2.dims()
            );
        }
        let act = self.run(pre, w_hh);
        let rows = act.hidden.len() / h;
        let out = if self.keep {
            let out = act.hidden.clone();
            *self.saved.lock().expect("not poisoned") = Some(act);
            out
        } else {
            act.hidden
        };
        Ok((CpuStorage::F32(out), Shape::from((rows, h))))
    }

    fn bwd(
        &self,
        pre: &Tensor,
        w_hh: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let w = w_hh.flatten_all()?.to_vec1::<f32>()?;
        let saved = self.saved.lock().expect("not poisoned").take();
        let act = match saved {
            Some(act) => act,
            None => self.run(&pre.flatten_all()?.to_vec1::<f32>()?, &w),
        };
        let grad = grad.flatten_all()?.to_vec1::<f32>()?;
        let (d_pre, d_whh) = self.backward(&act, &grad, &w);
        Ok((
            Some(Tensor::from_vec(d_pre, pre.shape(), &Device::Cpu)?),
            Some(Tensor::from_vec(d_whh, w_hh.shape(), &Device::Cpu)?),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values in ±scale.
    fn values(n: usize, seed: u32, scale: f32) -> Vec<f32> {
        let mut x = seed.wrapping_mul(2_654_435_761).max(1);
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                (x as f32 / u32::MAX as f32 * 2.0 - 1.0) * scale
            })
            .collect()
    }

    #[test]
    fn every_worker_count_gives_the_same_bits() {
        // Three blocks, the last 44 units wide; batches as small as the last of an epoch can be.
        let (hidden, steps) = (300, 4);
        assert_eq!(Recurrence::with_workers(1, hidden, true, 80).workers, 3);
        for batch in [1, 2, 20] {
            let pre = values(steps * batch * 4 * hidden, 1, 2.0);
            let w_hh = values(4 * hidden * hidden, 2, 0.3);
            let grad = values(steps * batch * hidden, 3, 1.0);
            let run = |workers: usize| {
                let op = Recurrence::with_workers(batch, hidden, true, workers);
                let act = op.run(&pre, &w_hh);
                let (d_pre, d_whh) = op.backward(&act, &grad, &w_hh);
                (act.hidden, act.cells, d_pre, d_whh)
            };
            let one = run(1);
            assert!(one
                .0
                .iter()
                .chain(&one.3)
                .all(|v| v.is_finite() && *v != 0.0));
            for workers in [2, 3] {
                assert!(run(workers) == one, "batch {batch}, {workers} workers");
            }
        }
    }

    #[test]
    fn fast_tanh_is_accurate_everywhere() {
        let mut worst = 0.0f32;
        for i in -200_000..=200_000 {
            let x = i as f32 * 1e-4;
            worst = worst.max((super::tanh(x) - x.tanh()).abs());
        }
        assert!(worst < 2e-7, "{worst}");
        for x in [-1e30f32, -100.0, 100.0, 1e30] {
            assert_eq!(super::tanh(x), x.signum());
        }
    }
}
