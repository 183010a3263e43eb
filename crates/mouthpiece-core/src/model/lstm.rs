//! LSTM inference: unidirectional, one 10 ms step at a time without allocation (the engine's),
//! or bidirectional over a whole recording ([`Lstm::run`]; offline models). A unidirectional
//! network may stack layers, each reading the hidden state of the one below at the same step
//! (so stacking adds no latency); a bidirectional one has a single layer.
//!
//! Weights follow PyTorch's `nn.LSTM` layout (gates in the order input, forget, cell, output), so
//! models trained elsewhere can be imported unchanged. At load time the input and recurrent
//! matrices are fused over the concatenated `[x; h]`, so a step is a single matrix-vector
//! product computed as a sum of scaled columns: each gate unit's accumulator adds its weight
//! times `[x; h][c]` for c in order, with no reduction, which the compiler vectorises, and the
//! summation order is fixed, so results repeat exactly. The fused matrix is stored in blocks of
//! [`ROW_BLOCK`] gate units, each block's columns one after another, so a step reads the weights
//! front to back while a block's accumulators stay in registers.

/// The weights of the LSTM and its linear output layer, as stored in a model file.
#[derive(Debug, Clone, PartialEq)]
pub struct LstmWeights {
    /// Input (feature) dimension F.
    pub input: usize,
    /// Hidden units H.
    pub hidden: usize,
    /// Output classes C.
    pub classes: usize,
    /// `[4H, F]`, row-major.
    pub weight_ih: Vec<f32>,
    /// `[4H, H]`, row-major.
    pub weight_hh: Vec<f32>,
    /// `[4H]`.
    pub bias_ih: Vec<f32>,
    /// `[4H]`.
    pub bias_hh: Vec<f32>,
    /// `[C, H]`, row-major; `[C, 2H]` for a bidirectional model, whose output layer reads the
    /// forward hidden state followed by the reverse one.
    pub output_weight: Vec<f32>,
    /// `[C]`.
    pub output_bias: Vec<f32>,
    /// The second direction of a bidirectional model, run from the end of the recording to its
    /// start; `None` for the engine's unidirectional models.
    pub reverse: Option<DirectionWeights>,
    /// The layers stacked above the first, bottom to top, in a unidirectional network: each
    /// reads the hidden state of the layer below (`weight_ih` `[4H, H]`), and the output layer
    /// reads the top one. Empty for the paper's single layer.
    pub upper_layers: Vec<DirectionWeights>,
}

/// The recurrent weights of one direction, in the same layout as [`LstmWeights`]'.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionWeights {
    /// `[4H, F]`, row-major.
    pub weight_ih: Vec<f32>,
    /// `[4H, H]`, row-major.
    pub weight_hh: Vec<f32>,
    /// `[4H]`.
    pub bias_ih: Vec<f32>,
    /// `[4H]`.
    pub bias_hh: Vec<f32>,
}

impl LstmWeights {
    /// Deterministic small random weights (PyTorch's uniform ±1/√H initialisation, from a fixed
    /// LCG), for tests and for untrained models.
    pub fn seeded(input: usize, hidden: usize, classes: usize, seed: u64) -> Self {
        let mut rng = SplitMix64(seed);
        let bound = 1.0 / (hidden as f32).sqrt();
        let mut draw = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| (rng.next_f32() * 2.0 - 1.0) * bound)
                .collect()
        };
        LstmWeights {
            input,
            hidden,
            classes,
            weight_ih: draw(4 * hidden * input),
            weight_hh: draw(4 * hidden * hidden),
            bias_ih: draw(4 * hidden),
            bias_hh: draw(4 * hidden),
            output_weight: draw(classes * hidden),
            output_bias: draw(classes),
            reverse: None,
            upper_layers: Vec::new(),
        }
    }

    /// A unidirectional network of `layers` stacked layers with deterministic small random
    /// weights (the first layer's as [`LstmWeights::seeded`]'s).
    pub fn seeded_layers(
        input: usize,
        hidden: usize,
        classes: usize,
        layers: usize,
        seed: u64,
    ) -> Self {
        let upper_layers = (1..layers)
            .map(|k| Self::seeded(hidden, hidden, 0, seed ^ (0x1A7E_0000 + k as u64)))
            .map(|w| w.forward_direction())
            .collect();
        LstmWeights {
            upper_layers,
            ..Self::seeded(input, hidden, classes, seed)
        }
    }

    /// Stacked layers: 1 for the paper's network and for bidirectional ones.
    pub fn layers(&self) -> usize {
        1 + self.upper_layers.len()
    }

    /// A bidirectional network with deterministic small random weights.
    pub fn seeded_bidirectional(input: usize, hidden: usize, classes: usize, seed: u64) -> Self {
        let forward = Self::seeded(input, hidden, classes, seed);
        let other = Self::seeded(input, hidden, 2 * classes, seed ^ 0x5EED);
        LstmWeights {
            output_weight: other.output_weight,
            reverse: Some(DirectionWeights {
                weight_ih: other.weight_ih,
                weight_hh: other.weight_hh,
                bias_ih: other.bias_ih,
                bias_hh: other.bias_hh,
            }),
            ..forward
        }
    }

    /// Directions: 1, or 2 for a bidirectional network.
    pub fn directions(&self) -> usize {
        1 + usize::from(self.reverse.is_some())
    }

    /// The forward direction's recurrent weights.
    fn forward_direction(&self) -> DirectionWeights {
        DirectionWeights {
            weight_ih: self.weight_ih.clone(),
            weight_hh: self.weight_hh.clone(),
            bias_ih: self.bias_ih.clone(),
            bias_hh: self.bias_hh.clone(),
        }
    }
}

/// A small deterministic generator, so seeded weights are the same on every platform.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// The fused, inference-ready form of [`LstmWeights`].
#[derive(Debug, Clone)]
pub struct Lstm {
    input: usize,
    hidden: usize,
    classes: usize,
    forward: Cell,
    reverse: Option<Cell>,
    /// The layers above `forward`, bottom to top.
    upper: Vec<Cell>,
    output_weight: Vec<f32>,
    output_bias: Vec<f32>,
}

/// One direction's recurrence, fused.
#[derive(Debug, Clone)]
struct Cell {
    input: usize,
    hidden: usize,
    /// `[blocks, F + H, ROW_BLOCK]`: block b, column c holds the weights of input `[x; h][c]`
    /// for gate units `b·ROW_BLOCK ..`; the gate units are padded with zero weights to whole
    /// blocks.
    gates_weight: Vec<f32>,
    /// `[padded 4H]`, zero past 4H.
    gates_bias: Vec<f32>,
}

/// The recurrent state of one stream plus its scratch buffers: one [`LayerState`] per layer.
#[derive(Debug, Clone)]
pub struct LstmState {
    layers: Vec<LayerState>,
}

/// One layer's recurrent state and scratch buffers.
#[derive(Debug, Clone)]
struct LayerState {
    /// `[x; h]`: the input is copied in front of the previous hidden state.
    xh: Vec<f32>,
    cell: Vec<f32>,
    gates: Vec<f32>,
}

impl Lstm {
    /// An LSTM with these weights.
    pub fn new(w: &LstmWeights) -> Self {
        Lstm {
            input: w.input,
            hidden: w.hidden,
            classes: w.classes,
            forward: Cell::new(w.input, w.hidden, &w.forward_direction()),
            reverse: w.reverse.as_ref().map(|r| Cell::new(w.input, w.hidden, r)),
            upper: (w.upper_layers.iter())
                .map(|l| Cell::new(w.hidden, w.hidden, l))
                .collect(),
            output_weight: w.output_weight.clone(),
            output_bias: w.output_bias.clone(),
        }
    }

    /// Input dimension.
    pub fn input_size(&self) -> usize {
        self.input
    }

    /// Hidden units (of each direction).
    pub fn hidden_size(&self) -> usize {
        self.hidden
    }

    /// Output classes.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// Whether the network also reads the recording backwards (an offline model: it cannot
    /// [`step`](Lstm::step)).
    pub fn is_bidirectional(&self) -> bool {
        self.reverse.is_some()
    }

    /// A zero state (the state at the start of a stream).
    pub fn new_state(&self) -> LstmState {
        let layers = std::iter::once(&self.forward).chain(&self.upper);
        LstmState {
            layers: layers.map(Cell::new_state).collect(),
        }
    }

    /// Advances `state` by one input frame `x` and writes the output logits. Unidirectional
    /// networks only (the engine refuses bidirectional models).
    pub fn step(&self, state: &mut LstmState, x: &[f32], logits: &mut [f32]) {
        debug_assert!(self.reverse.is_none(), "a bidirectional LSTM cannot stream");
        let (first, above) = state
            .layers
            .split_first_mut()
            .expect("a state has a layer per layer of its LSTM");
        let mut hidden = self.forward.advance(first, x);
        for (cell, layer) in self.upper.iter().zip(above) {
            hidden = cell.advance(layer, hidden);
        }
        for (out, (row, b)) in logits.iter_mut().zip(
            self.output_weight
                .chunks_exact(self.hidden)
                .zip(&self.output_bias),
        ) {
            *out = dot(row, hidden) + b;
        }
    }

    /// The logits of every frame of `frames` (`T × F`, row-major), `T × C`: the forward
    /// direction from the first frame, the reverse one (if any) from the last, each from a zero
    /// state. For a unidirectional network this equals [`step`](Lstm::step) frame by frame.
    pub fn run(&self, frames: &[f32]) -> Vec<f32> {
        let h = self.hidden;
        let steps = frames.len() / self.input;
        let mut forward = self.forward.run(frames.chunks_exact(self.input));
        for cell in &self.upper {
            forward = cell.run(forward.chunks_exact(h));
        }
        let reverse = self
            .reverse
            .as_ref()
            .map(|cell| cell.run(frames.chunks_exact(self.input).rev()));
        let width = h * (1 + usize::from(reverse.is_some()));
        let mut logits = vec![0.0; steps * self.classes];
        for (t, out) in logits.chunks_exact_mut(self.classes).enumerate() {
            let rows = self
                .output_weight
                .chunks_exact(width)
                .zip(&self.output_bias);
            for (o, (row, b)) in out.iter_mut().zip(rows) {
                *o = dot(&row[..h], &forward[t * h..(t + 1) * h]) + b;
                if let Some(reverse) = &reverse {
                    let r = steps - 1 - t;
                    *o += dot(&row[h..], &reverse[r * h..(r + 1) * h]);
                }
            }
        }
        logits
    }
}

impl Cell {
    fn new(f: usize, h: usize, w: &DirectionWeights) -> Self {
        let gates_weight = blocked_layout(4 * h, f + h, |row, c| match c < f {
            true => w.weight_ih[row * f + c],
            false => w.weight_hh[row * h + c - f],
        });
        let mut gates_bias: Vec<f32> = w
            .bias_ih
            .iter()
            .zip(&w.bias_hh)
            .map(|(a, b)| a + b)
            .collect();
        gates_bias.resize(padded_rows(4 * h), 0.0);
        Cell {
            input: f,
            hidden: h,
            gates_weight,
            gates_bias,
        }
    }

    fn new_state(&self) -> LayerState {
        LayerState {
            xh: vec![0.0; self.input + self.hidden],
            cell: vec![0.0; self.hidden],
            gates: vec![0.0; padded_rows(4 * self.hidden)],
        }
    }

    /// One step; returns the new hidden state.
    fn advance<'s>(&self, state: &'s mut LayerState, x: &[f32]) -> &'s [f32] {
        let (f, h) = (self.input, self.hidden);
        state.xh[..f].copy_from_slice(x);
        state.gates.copy_from_slice(&self.gates_bias);
        add_scaled_columns(&mut state.gates, &self.gates_weight, &state.xh);
        let (i_f, g_o) = state.gates.split_at(2 * h);
        let (i, fg) = i_f.split_at(h);
        let (g, o) = g_o.split_at(h);
        let hidden = &mut state.xh[f..];
        for j in 0..h {
            let c = sigmoid(fg[j]) * state.cell[j] + sigmoid(i[j]) * tanh(g[j]);
            state.cell[j] = c;
            hidden[j] = sigmoid(o[j]) * tanh(c);
        }
        hidden
    }

    /// The hidden states after each frame, in the order the frames come, concatenated.
    fn run<'a>(&self, frames: impl Iterator<Item = &'a [f32]>) -> Vec<f32> {
        let mut state = self.new_state();
        let mut out = Vec::new();
        for x in frames {
            out.extend_from_slice(self.advance(&mut state, x));
        }
        out
    }
}

impl LstmState {
    /// Zeroes every layer's hidden and cell state.
    pub fn reset(&mut self) {
        for layer in &mut self.layers {
            layer.xh.fill(0.0);
            layer.cell.fill(0.0);
        }
    }
}

/// The logistic function.
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// tanh through `exp`, which is several times cheaper than libm's `tanhf` (a third of the step
/// time went there). Absolute error below 2e-7; saturates at ±1 when `exp` overflows.
pub fn tanh(x: f32) -> f32 {
    1.0 - 2.0 / ((2.0 * x).exp() + 1.0)
}

/// Gate units per block of the fused weights: 64 accumulators are eight AVX registers, enough
/// independent additions in flight to hide their latency while leaving registers for the
/// weights.
const ROW_BLOCK: usize = 64;

/// `rows` rounded up to whole blocks.
fn padded_rows(rows: usize) -> usize {
    rows.div_ceil(ROW_BLOCK) * ROW_BLOCK
}

/// The weights `weight(row, column)` of a `rows × columns` matrix in blocks of [`ROW_BLOCK`]
/// rows, each block's columns one after another (rows padded with zeros to whole blocks).
fn blocked_layout(rows: usize, columns: usize, weight: impl Fn(usize, usize) -> f32) -> Vec<f32> {
    let mut blocked = vec![0.0; padded_rows(rows) * columns];
    for row in 0..rows {
        let (block, lane) = (row / ROW_BLOCK, row % ROW_BLOCK);
        for c in 0..columns {
            blocked[(block * columns + c) * ROW_BLOCK + lane] = weight(row, c);
        }
    }
    blocked
}

/// `acc += Σ_c columns[c] · x[c]`, columns in order, over weights laid out as in
/// [`Cell::gates_weight`] (`acc` has whole blocks). Each accumulator sees the same operations in
/// the same order whatever the vector width, so the AVX2 path (taken where the CPU has it)
/// gives bit-identical results to the baseline one; no fused multiply-add is used for the same
/// reason.
fn add_scaled_columns(acc: &mut [f32], blocked: &[f32], x: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        unsafe { add_scaled_columns_avx2(acc, blocked, x) };
        return;
    }
    add_scaled_columns_portable(acc, blocked, x);
}

/// A block's accumulators stay in registers across all columns, and its weights are read
/// front to back, so each multiply-add costs one sequential load of a weight and nothing else.
#[inline(always)]
fn add_scaled_columns_portable(acc: &mut [f32], blocked: &[f32], x: &[f32]) {
    let block_len = x.len() * ROW_BLOCK;
    for (acc, weights) in acc
        .chunks_exact_mut(ROW_BLOCK)
        .zip(blocked.chunks_exact(block_len))
    {
        let mut sum = [0.0f32; ROW_BLOCK];
        sum.copy_from_slice(acc);
        for (w, &xc) in weights.chunks_exact(ROW_BLOCK).zip(x) {
            for k in 0..ROW_BLOCK {
                sum[k] += w[k] * xc;
            }
        }
        acc.copy_from_slice(&sum);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_scaled_columns_avx2(acc: &mut [f32], blocked: &[f32], x: &[f32]) {
    add_scaled_columns_portable(acc, blocked, x);
}

/// A dot product with eight independent accumulators, so the compiler can keep them in SIMD
/// lanes (float addition is not reassociated otherwise). The summation order is fixed, which
/// keeps results identical from run to run.
fn dot(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = 8;
    let mut acc = [0.0f32; LANES];
    let (a_main, a_tail) = a.split_at(a.len() - a.len() % LANES);
    let (b_main, b_tail) = b.split_at(a_main.len());
    for (ca, cb) in a_main.chunks_exact(LANES).zip(b_main.chunks_exact(LANES)) {
        for k in 0..LANES {
            acc[k] += ca[k] * cb[k];
        }
    }
    let tail: f32 = a_tail.iter().zip(b_tail).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f32>() + tail
}

/// Numerically stable softmax of `logits` into `probs`.
pub fn softmax(logits: &[f32], probs: &mut [f32]) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for (p, &l) in probs.iter_mut().zip(logits) {
        *p = (l - max).exp();
        sum += *p;
    }
    probs.iter_mut().for_each(|p| *p /= sum);
}

/// Index of the largest value (the first on ties).
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A direct transcription of the PyTorch LSTM equations, unfused, in f64.
    fn reference_step(w: &LstmWeights, x: &[f32], h: &mut [f64], c: &mut [f64]) -> Vec<f64> {
        let (f, n) = (w.input, w.hidden);
        let gate = |row: usize| -> f64 {
            let mut s = w.bias_ih[row] as f64 + w.bias_hh[row] as f64;
            s += (0..f)
                .map(|k| w.weight_ih[row * f + k] as f64 * x[k] as f64)
                .sum::<f64>();
            s += (0..n)
                .map(|k| w.weight_hh[row * n + k] as f64 * h[k])
                .sum::<f64>();
            s
        };
        let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
        let gates: Vec<f64> = (0..4 * n).map(gate).collect();
        for j in 0..n {
            c[j] = sig(gates[n + j]) * c[j] + sig(gates[j]) * gates[2 * n + j].tanh();
            h[j] = sig(gates[3 * n + j]) * c[j].tanh();
        }
        (0..w.classes)
            .map(|k| {
                w.output_bias[k] as f64
                    + (0..n)
                        .map(|j| w.output_weight[k * n + j] as f64 * h[j])
                        .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn fused_step_matches_reference_equations() {
        let w = LstmWeights::seeded(28, 37, 12, 7);
        let lstm = Lstm::new(&w);
        let mut state = lstm.new_state();
        let (mut h, mut c) = (vec![0.0; 37], vec![0.0; 37]);
        let mut logits = vec![0.0; 12];
        for t in 0..50 {
            let x: Vec<f32> = (0..28)
                .map(|k| ((t * 28 + k) as f32 * 0.37).sin() * 2.0)
                .collect();
            lstm.step(&mut state, &x, &mut logits);
            let expected = reference_step(&w, &x, &mut h, &mut c);
            for (a, b) in logits.iter().zip(&expected) {
                assert!((*a as f64 - b).abs() < 1e-5, "step {t}: {a} vs {b}");
            }
        }
    }

    /// The reference equations run over a whole sequence in each direction, concatenated.
    fn reference_bidirectional(w: &LstmWeights, frames: &[Vec<f32>]) -> Vec<Vec<f64>> {
        let n = w.hidden;
        let directions = [
            w.clone(),
            LstmWeights {
                weight_ih: w.reverse.clone().unwrap().weight_ih,
                weight_hh: w.reverse.clone().unwrap().weight_hh,
                bias_ih: w.reverse.clone().unwrap().bias_ih,
                bias_hh: w.reverse.clone().unwrap().bias_hh,
                classes: 0,
                ..w.clone()
            },
        ];
        let mut states = vec![vec![vec![0.0; n]; frames.len()]; 2];
        for (d, dw) in directions.iter().enumerate() {
            let (mut h, mut c) = (vec![0.0; n], vec![0.0; n]);
            let order: Vec<usize> = match d {
                0 => (0..frames.len()).collect(),
                _ => (0..frames.len()).rev().collect(),
            };
            for t in order {
                let dw = LstmWeights {
                    classes: 0,
                    ..dw.clone()
                };
                reference_step(&dw, &frames[t], &mut h, &mut c);
                states[d][t] = h.clone();
            }
        }
        (0..frames.len())
            .map(|t| {
                let hidden: Vec<f64> = states[0][t].iter().chain(&states[1][t]).copied().collect();
                (0..w.classes)
                    .map(|k| {
                        let row = &w.output_weight[k * 2 * n..(k + 1) * 2 * n];
                        w.output_bias[k] as f64
                            + row
                                .iter()
                                .zip(&hidden)
                                .map(|(a, b)| *a as f64 * b)
                                .sum::<f64>()
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn bidirectional_run_matches_reference_equations() {
        let w = LstmWeights::seeded_bidirectional(6, 9, 5, 3);
        let frames: Vec<Vec<f32>> = (0..30)
            .map(|t| {
                (0..6)
                    .map(|k| ((t * 6 + k) as f32 * 0.61).cos() * 1.5)
                    .collect()
            })
            .collect();
        let flat: Vec<f32> = frames.concat();
        let got = Lstm::new(&w).run(&flat);
        let want = reference_bidirectional(&w, &frames);
        for (t, row) in want.iter().enumerate() {
            for (k, b) in row.iter().enumerate() {
                let a = got[t * 5 + k] as f64;
                assert!((a - b).abs() < 1e-5, "step {t} class {k}: {a} vs {b}");
            }
        }
        // The reverse direction matters: the first step's logits change with the last frame.
        let mut other = flat.clone();
        other[29 * 6] += 1.0;
        assert_ne!(Lstm::new(&w).run(&other)[..5], got[..5]);
    }

    #[test]
    fn run_equals_stepping_for_a_unidirectional_lstm() {
        let w = LstmWeights::seeded(6, 9, 5, 4);
        let lstm = Lstm::new(&w);
        let flat: Vec<f32> = (0..120).map(|i| (i as f32 * 0.23).sin()).collect();
        let mut state = lstm.new_state();
        let mut stepped = Vec::new();
        let mut logits = vec![0.0; 5];
        for x in flat.chunks_exact(6) {
            lstm.step(&mut state, x, &mut logits);
            stepped.extend_from_slice(&logits);
        }
        assert_eq!(lstm.run(&flat), stepped);
    }

    #[test]
    fn stacked_layers_match_reference_equations_stepped_and_run() {
        let w = LstmWeights::seeded_layers(6, 9, 5, 3, 8);
        assert_eq!(
            (w.layers(), w.upper_layers[0].weight_ih.len()),
            (3, 4 * 9 * 9)
        );
        let lstm = Lstm::new(&w);
        let flat: Vec<f32> = (0..150).map(|i| (i as f32 * 0.41).sin() * 1.5).collect();
        // Each layer as its own single-layer network: the one below's hidden state is its input,
        // and only the top one has the output layer (`w`'s).
        let layer = |d: &DirectionWeights, input: usize, classes: usize| LstmWeights {
            input,
            classes,
            weight_ih: d.weight_ih.clone(),
            weight_hh: d.weight_hh.clone(),
            bias_ih: d.bias_ih.clone(),
            bias_hh: d.bias_hh.clone(),
            ..w.clone()
        };
        let layers = [
            layer(&w.forward_direction(), 6, 0),
            layer(&w.upper_layers[0], 9, 0),
            layer(&w.upper_layers[1], 9, 5),
        ];
        let mut states = vec![(vec![0.0; 9], vec![0.0; 9]); 3];
        let mut state = lstm.new_state();
        let (mut stepped, mut logits) = (Vec::new(), vec![0.0; 5]);
        for (t, x) in flat.chunks_exact(6).enumerate() {
            lstm.step(&mut state, x, &mut logits);
            stepped.extend_from_slice(&logits);
            let mut input: Vec<f32> = x.to_vec();
            let mut expected = Vec::new();
            for (l, (h, c)) in layers.iter().zip(&mut states) {
                expected = reference_step(l, &input, h, c);
                input = h.iter().map(|&v| v as f32).collect();
            }
            assert_eq!(expected.len(), 5);
            for (a, b) in logits.iter().zip(&expected) {
                assert!((*a as f64 - b).abs() < 1e-5, "step {t}: {a} vs {b}");
            }
        }
        assert_eq!(lstm.run(&flat), stepped);
        state.reset();
        lstm.step(&mut state, &flat[..6], &mut logits);
        assert_eq!(logits, stepped[..5], "reset zeroes every layer");
    }

    #[test]
    fn seeded_weights_are_reproducible() {
        assert_eq!(
            LstmWeights::seeded(4, 3, 2, 1),
            LstmWeights::seeded(4, 3, 2, 1)
        );
        assert_ne!(
            LstmWeights::seeded(4, 3, 2, 1),
            LstmWeights::seeded(4, 3, 2, 2)
        );
    }

    #[test]
    fn fast_tanh_is_accurate() {
        for i in -2000..=2000 {
            let x = i as f32 * 0.01;
            assert!((tanh(x) - x.tanh()).abs() < 1e-6, "{x}");
        }
    }

    #[test]
    fn vector_paths_agree_bit_for_bit() {
        let (rows, cols) = (803, 37);
        let w: Vec<f32> = (0..rows * cols)
            .map(|i| ((i * 7919) % 1000) as f32 * 1e-3 - 0.5)
            .collect();
        let x: Vec<f32> = (0..cols).map(|i| (i as f32 * 0.3).sin()).collect();
        let mut a = vec![0.25; padded_rows(rows)];
        let mut b = vec![0.25; rows];
        let blocked = blocked_layout(rows, cols, |row, c| w[c * rows + row]);
        add_scaled_columns(&mut a, &blocked, &x);
        for (column, &xc) in w.chunks_exact(rows).zip(&x) {
            for (acc, &wc) in b.iter_mut().zip(column) {
                *acc += wc * xc;
            }
        }
        assert_eq!(a[..rows], b);
        assert!(
            a[rows..].iter().all(|&v| v == 0.25),
            "padding stays as it was"
        );
    }

    #[test]
    fn softmax_and_argmax() {
        let mut p = [0.0; 3];
        softmax(&[1.0, 3.0, 2.0], &mut p);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(argmax(&p), 1);
    }
}
