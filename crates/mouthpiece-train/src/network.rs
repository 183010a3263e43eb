//! The network being trained: the paper's single-layer unidirectional LSTM, dropout on its
//! outputs, and a linear layer to the 12 viseme logits, in candle. An offline model adds a
//! second LSTM that reads each sequence backwards; the linear layer reads both. A live model
//! may stack more unidirectional layers, each reading the hidden states of the one below (no
//! dropout between them: the recipe's dropout is on the top layer's outputs, as the paper's).
//!
//! Parameters are kept in the engine's (PyTorch) layout, so export is a copy: gates i, f, g, o;
//! `weight_ih` `[4H, F]`, `weight_hh` `[4H, H]`. The two PyTorch biases are one parameter here
//! (only their sum matters); export writes it as `bias_ih` with `bias_hh` zero.
//!
//! Inputs are time-major `[T, B, F + 1]` with a constant-1 column for the bias. The recurrence
//! is one fused candle operation with its own backward pass ([`crate::recurrence`]), because
//! candle's per-operation autograd costs more than the arithmetic at these sizes;
//! [`Network::forward_reference`] is the same network op by op, for the tests. (In the op-by-op
//! form a step's input must be a view of a constant: narrowing a tensor that tracks gradients
//! makes candle's backward pass O(T²), as it pads each step's gradient to the full tensor.)

use candle_core::{DType, Device, Result, Tensor, Var, D};
use mouthpiece_core::model::{layers_problem, DirectionWeights, LstmWeights, MAX_LAYERS};

use crate::recurrence::Recurrence;
use crate::rng::Rng;

/// The trainable parameters and the candle forward pass.
#[derive(Debug, Clone)]
pub struct Network {
    input: usize,
    hidden: usize,
    classes: usize,
    /// Auxiliary outputs trained alongside the classes (the phone classes of a recipe's
    /// `phone_loss`): rows of the output layer after the classes', never exported.
    aux_classes: usize,
    weight_ih: Var,
    weight_hh: Var,
    bias: Var,
    output_weight: Var,
    output_bias: Var,
    /// The backward direction's `weight_ih`, `weight_hh` and bias, for an offline model.
    reverse: Option<[Var; 3]>,
    /// The layers stacked above the first, bottom to top: `weight_ih` `[4H, H]`, `weight_hh`,
    /// bias.
    upper: Vec<[Var; 3]>,
}

/// Names of a unidirectional network's parameters in [`Network::parameters`] order, as stored
/// in checkpoints.
pub const PARAMETER_NAMES: [&str; 5] = [
    "lstm.weight_ih",
    "lstm.weight_hh",
    "lstm.bias",
    "output.weight",
    "output.bias",
];

/// Names of the backward direction's parameters, which follow [`PARAMETER_NAMES`].
pub const REVERSE_PARAMETER_NAMES: [&str; 3] = [
    "lstm_reverse.weight_ih",
    "lstm_reverse.weight_hh",
    "lstm_reverse.bias",
];

/// Names of the parameters of stacked layers 1, 2, …, which follow [`PARAMETER_NAMES`] (one
/// row per layer above the first, up to the engine's `MAX_LAYERS`).
pub const UPPER_PARAMETER_NAMES: [[&str; 3]; MAX_LAYERS - 1] = [
    ["lstm_l1.weight_ih", "lstm_l1.weight_hh", "lstm_l1.bias"],
    ["lstm_l2.weight_ih", "lstm_l2.weight_hh", "lstm_l2.bias"],
    ["lstm_l3.weight_ih", "lstm_l3.weight_hh", "lstm_l3.bias"],
];

impl Network {
    /// Fresh weights: PyTorch's default initialisation (uniform ±1/√H for the LSTM and
    /// ±1/√fan-in for the output layer), drawn from `rng`; the backward direction's, for a
    /// `bidirectional` network, and those of the layers above the first (`layers` > 1,
    /// unidirectional only) are drawn after the others, so a single-layer unidirectional network
    /// of the same seed is unchanged.
    pub fn init(
        input: usize,
        hidden: usize,
        classes: usize,
        bidirectional: bool,
        layers: usize,
        rng: &mut Rng,
    ) -> Result<Self> {
        if let Some(why) = layers_problem(layers, bidirectional) {
            candle_core::bail!("{why}");
        }
        let directions = 1 + usize::from(bidirectional);
        let mut draw = |n: usize, fan_in: usize| -> Vec<f32> {
            let bound = 1.0 / (fan_in as f32).sqrt();
            (0..n).map(|_| rng.symmetric(bound)).collect()
        };
        let h = hidden;
        let mut weights = LstmWeights {
            input,
            hidden,
            classes,
            weight_ih: draw(4 * h * input, h),
            weight_hh: draw(4 * h * h, h),
            bias_ih: draw(4 * h, h),
            bias_hh: vec![0.0; 4 * h],
            output_weight: draw(classes * directions * h, directions * h),
            output_bias: draw(classes, directions * h),
            reverse: None,
            upper_layers: Vec::new(),
        };
        if bidirectional {
            weights.reverse = Some(DirectionWeights {
                weight_ih: draw(4 * h * input, h),
                weight_hh: draw(4 * h * h, h),
                bias_ih: draw(4 * h, h),
                bias_hh: vec![0.0; 4 * h],
            });
        }
        weights.upper_layers = (1..layers)
            .map(|_| DirectionWeights {
                weight_ih: draw(4 * h * h, h),
                weight_hh: draw(4 * h * h, h),
                bias_ih: draw(4 * h, h),
                bias_hh: vec![0.0; 4 * h],
            })
            .collect();
        Self::from_weights(&weights)
    }

    /// The network with exactly these weights (for `--init` and for tests).
    pub fn from_weights(w: &LstmWeights) -> Result<Self> {
        Self::from_weights_with_aux(w, 0)
    }

    /// [`Network::from_weights`] where the last `aux_classes` of `w`'s outputs are auxiliary
    /// (a checkpoint of a run with an auxiliary head).
    pub fn from_weights_with_aux(w: &LstmWeights, aux_classes: usize) -> Result<Self> {
        let (f, h, c) = (w.input, w.hidden, w.classes);
        if aux_classes >= c {
            candle_core::bail!("{aux_classes} auxiliary outputs of {c} leave no classes");
        }
        let dev = Device::Cpu;
        let summed =
            |a: &[f32], b: &[f32]| -> Vec<f32> { a.iter().zip(b).map(|(a, b)| a + b).collect() };
        let vars = |d: &DirectionWeights, input: usize| -> Result<[Var; 3]> {
            Ok([
                Var::from_slice(&d.weight_ih, (4 * h, input), &dev)?,
                Var::from_slice(&d.weight_hh, (4 * h, h), &dev)?,
                Var::from_slice(&summed(&d.bias_ih, &d.bias_hh), 4 * h, &dev)?,
            ])
        };
        let reverse = w.reverse.as_ref().map(|r| vars(r, f)).transpose()?;
        let upper = (w.upper_layers.iter())
            .map(|l| vars(l, h))
            .collect::<Result<_>>()?;
        Ok(Network {
            input: f,
            hidden: h,
            classes: c - aux_classes,
            aux_classes,
            weight_ih: Var::from_slice(&w.weight_ih, (4 * h, f), &dev)?,
            weight_hh: Var::from_slice(&w.weight_hh, (4 * h, h), &dev)?,
            bias: Var::from_slice(&summed(&w.bias_ih, &w.bias_hh), 4 * h, &dev)?,
            output_weight: Var::from_slice(&w.output_weight, (c, w.directions() * h), &dev)?,
            output_bias: Var::from_slice(&w.output_bias, c, &dev)?,
            reverse,
            upper,
        })
    }

    /// This network with `aux_classes` auxiliary outputs added to its output layer, their
    /// weights drawn from `rng` as [`Network::init`] draws the output layer's.
    pub fn with_aux_head(&self, aux_classes: usize, rng: &mut Rng) -> Result<Self> {
        let width = self.output_width();
        let bound = 1.0 / (width as f32).sqrt();
        let mut draw = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.symmetric(bound)).collect() };
        let flat = |v: &Var| v.as_tensor().flatten_all()?.to_vec1::<f32>();
        let mut weight = flat(&self.output_weight)?;
        let mut bias = flat(&self.output_bias)?;
        weight.extend(draw(aux_classes * width));
        bias.extend(draw(aux_classes));
        let rows = self.classes + self.aux_classes + aux_classes;
        Ok(Network {
            aux_classes: self.aux_classes + aux_classes,
            output_weight: Var::from_vec(weight, (rows, width), &Device::Cpu)?,
            output_bias: Var::from_vec(bias, rows, &Device::Cpu)?,
            ..self.clone()
        })
    }

    /// A network of the same shape with these parameter values (in [`Network::parameters`]
    /// order; for the weight average).
    pub fn with_values(&self, values: &[Vec<f32>]) -> Result<Self> {
        let var = |v: &Var, value: &Vec<f32>| Var::from_slice(value, v.shape(), &Device::Cpu);
        // After the five of a single layer: the backward direction's three, or each stacked
        // layer's.
        let mut rest = values[5..].chunks_exact(3);
        let mut layer = |[ih, hh, b]: &[Var; 3]| -> Result<[Var; 3]> {
            let v = rest.next().expect("a value for every parameter");
            Ok([var(ih, &v[0])?, var(hh, &v[1])?, var(b, &v[2])?])
        };
        let reverse = self.reverse.as_ref().map(&mut layer).transpose()?;
        let upper = self.upper.iter().map(layer).collect::<Result<_>>()?;
        Ok(Network {
            weight_ih: var(&self.weight_ih, &values[0])?,
            weight_hh: var(&self.weight_hh, &values[1])?,
            bias: var(&self.bias, &values[2])?,
            output_weight: var(&self.output_weight, &values[3])?,
            output_bias: var(&self.output_bias, &values[4])?,
            reverse,
            upper,
            ..*self
        })
    }

    /// Every parameter's values, flattened (in [`Network::parameters`] order).
    pub fn values(&self) -> Result<Vec<Vec<f32>>> {
        let flat = |v: &&Var| v.as_tensor().flatten_all()?.to_vec1::<f32>();
        self.parameters().iter().map(flat).collect()
    }

    /// The weights in the engine's layout: the classes' outputs, without auxiliary ones.
    pub fn to_weights(&self) -> Result<LstmWeights> {
        let flat = |v: &Var| v.as_tensor().flatten_all()?.to_vec1::<f32>();
        let zeros = vec![0.0; 4 * self.hidden];
        let direction = |[ih, hh, b]: &[Var; 3]| -> Result<DirectionWeights> {
            Ok(DirectionWeights {
                weight_ih: flat(ih)?,
                weight_hh: flat(hh)?,
                bias_ih: flat(b)?,
                bias_hh: zeros.clone(),
            })
        };
        let reverse = self.reverse.as_ref().map(direction).transpose()?;
        let upper_layers = self.upper.iter().map(direction).collect::<Result<_>>()?;
        Ok(LstmWeights {
            input: self.input,
            hidden: self.hidden,
            classes: self.classes,
            weight_ih: flat(&self.weight_ih)?,
            weight_hh: flat(&self.weight_hh)?,
            bias_ih: flat(&self.bias)?,
            bias_hh: zeros,
            output_weight: flat(&self.output_weight)?[..self.classes * self.output_width()]
                .to_vec(),
            output_bias: flat(&self.output_bias)?[..self.classes].to_vec(),
            reverse,
            upper_layers,
        })
    }

    /// The parameters as [`Network::from_weights_with_aux`] takes them back: auxiliary outputs
    /// included (checkpoints).
    pub fn to_weights_with_aux(&self) -> Result<LstmWeights> {
        let flat = |v: &Var| v.as_tensor().flatten_all()?.to_vec1::<f32>();
        Ok(LstmWeights {
            classes: self.classes + self.aux_classes,
            output_weight: flat(&self.output_weight)?,
            output_bias: flat(&self.output_bias)?,
            ..self.to_weights()?
        })
    }

    /// Feature dimension F.
    pub fn input_size(&self) -> usize {
        self.input
    }

    /// Hidden size H.
    pub fn hidden_size(&self) -> usize {
        self.hidden
    }

    /// Number of output classes.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// Number of auxiliary outputs (0: none).
    pub fn aux_classes(&self) -> usize {
        self.aux_classes
    }

    /// Whether a second LSTM reads the sequences backwards (an offline model).
    pub fn is_bidirectional(&self) -> bool {
        self.reverse.is_some()
    }

    /// Stacked layers (1: the paper's).
    pub fn layers(&self) -> usize {
        1 + self.upper.len()
    }

    /// Width of the layer the output reads (and dropout masks): H per direction.
    pub fn output_width(&self) -> usize {
        self.hidden * (1 + usize::from(self.is_bidirectional()))
    }

    /// The parameters, in [`Network::parameter_names`] order.
    pub fn parameters(&self) -> Vec<&Var> {
        let mut params = vec![
            &self.weight_ih,
            &self.weight_hh,
            &self.bias,
            &self.output_weight,
            &self.output_bias,
        ];
        params.extend(self.reverse.iter().flatten());
        params.extend(self.upper.iter().flatten());
        params
    }

    /// The parameters' names, as stored in checkpoints.
    pub fn parameter_names(&self) -> Vec<&'static str> {
        parameter_names(self.is_bidirectional(), self.layers())
    }

    /// Logits `[T·B, C]` (row t·B + b is step t of sequence b) for time-major inputs
    /// `x` `[T, B, F + 1]` whose last column is 1; sequence b is `lengths[b]` steps long and
    /// padded after that (the backward direction reads each from its own last step).
    /// `dropout`, if given, is a `[T·B, W]` mask (0 or 1/(1 − p), W = [`Network::output_width`])
    /// applied to the LSTM outputs before the linear layer, as the paper. With `track = false`
    /// no autograd graph is built (validation).
    ///
    /// The recurrence runs as one fused operation ([`Recurrence`]); the input projection for all
    /// steps is one product before it.
    pub fn forward(
        &self,
        x: &Tensor,
        lengths: &[usize],
        dropout: Option<&Tensor>,
        track: bool,
    ) -> Result<Tensor> {
        Ok(self.forward_heads(x, lengths, dropout, track)?.0)
    }

    /// [`Network::forward`]'s logits and, with an auxiliary head, its logits `[T·B, A]`.
    pub fn forward_heads(
        &self,
        x: &Tensor,
        lengths: &[usize],
        dropout: Option<&Tensor>,
        track: bool,
    ) -> Result<(Tensor, Option<Tensor>)> {
        let (steps, batch, width) = self.check_input(x)?;
        let rows = x.reshape((steps * batch, width))?;
        let forward = [&self.weight_ih, &self.weight_hh, &self.bias];
        let mut hidden = self.direction(&rows, batch, forward, track)?;
        if let Some(reverse) = &self.reverse {
            // Row t·B + b ↔ row (L_b − 1 − t)·B + b within each sequence: the same
            // permutation reverses the inputs and puts the outputs back in order.
            let order = reversal(steps, lengths)?;
            let reversed = self.direction(
                &rows.index_select(&order, 0)?,
                batch,
                reverse.each_ref(),
                track,
            )?;
            hidden = Tensor::cat(&[hidden, reversed.index_select(&order, 0)?], 1)?;
        }
        for layer in &self.upper {
            hidden = self.direction(&with_ones(&hidden)?, batch, layer.each_ref(), track)?;
        }
        let all = self.output(&hidden, dropout, track)?;
        let aux = match self.aux_classes {
            0 => None,
            a => Some(all.narrow(1, self.classes, a)?),
        };
        Ok((all.narrow(1, 0, self.classes)?, aux))
    }

    /// One direction's (or stacked layer's) hidden states `[T·B, H]` for input rows
    /// `[T·B, F + 1]` whose last column is 1.
    fn direction(
        &self,
        rows: &Tensor,
        batch: usize,
        [ih, hh, bias]: [&Var; 3],
        track: bool,
    ) -> Result<Tensor> {
        // [4H, F + 1]: the input weights with the bias as the weight of the constant-1 column.
        let input_weight = Tensor::cat(&[param(ih, track), param(bias, track).unsqueeze(1)?], 1)?;
        let pre = rows.matmul(&input_weight.t()?)?;
        let op = Recurrence::new(batch, self.hidden, track);
        pre.contiguous()?.apply_op2(&param(hh, track), op)
    }

    /// The same network in plain candle autograd, one operation at a time: much slower, kept as
    /// the reference the fused recurrence is tested against.
    pub fn forward_reference(
        &self,
        x: &Tensor,
        dropout: Option<&Tensor>,
        track: bool,
    ) -> Result<Tensor> {
        let (steps, _, _) = self.check_input(x)?;
        if self.is_bidirectional() {
            candle_core::bail!("the op-by-op reference is unidirectional");
        }
        let first = [&self.weight_ih, &self.bias, &self.weight_hh];
        let inputs = (0..steps).map(|t| x.get(t)).collect::<Result<Vec<_>>>()?;
        let mut outputs = self.reference_layer(&inputs, first, track)?;
        for [ih, hh, bias] in &self.upper {
            let inputs = outputs.iter().map(with_ones).collect::<Result<Vec<_>>>()?;
            outputs = self.reference_layer(&inputs, [ih, bias, hh], track)?;
        }
        self.output(&Tensor::cat(&outputs, 0)?, dropout, track)?
            .narrow(1, 0, self.classes)
    }

    /// One layer op by op: the hidden state `[B, H]` after each step's input `[B, I + 1]`.
    fn reference_layer(
        &self,
        inputs: &[Tensor],
        [ih, bias, hh]: [&Var; 3],
        track: bool,
    ) -> Result<Vec<Tensor>> {
        let param = |v: &Var| param(v, track);
        // [I + 1 + H, 4H]: rows for the input, the constant 1, and the hidden state.
        let gates_weight = Tensor::cat(&[param(ih), param(bias).unsqueeze(1)?, param(hh)], 1)?
            .t()?
            .contiguous()?;
        let h = self.hidden;
        let batch = inputs.first().map_or(Ok(0), |x| x.dim(0))?;
        let mut hidden = Tensor::zeros((batch, h), DType::F32, &Device::Cpu)?;
        let mut cell = hidden.clone();
        let mut outputs = Vec::with_capacity(inputs.len());
        for x in inputs {
            let gates = Tensor::cat(&[x, &hidden], 1)?.matmul(&gates_weight)?;
            let sig = candle_nn::ops::sigmoid(&gates)?;
            let candidate = gates.narrow(1, 2 * h, h)?.tanh()?;
            cell = ((sig.narrow(1, h, h)? * cell)? + (sig.narrow(1, 0, h)? * candidate)?)?;
            hidden = (sig.narrow(1, 3 * h, h)? * cell.tanh()?)?;
            outputs.push(hidden.clone());
        }
        Ok(outputs)
    }

    fn check_input(&self, x: &Tensor) -> Result<(usize, usize, usize)> {
        let (steps, batch, width) = x.dims3()?;
        if width != self.input + 1 {
            candle_core::bail!("input width {width}, expected {} + 1", self.input);
        }
        Ok((steps, batch, width))
    }

    /// Dropout and the linear layer on hidden states `[T·B, H]`.
    fn output(&self, hidden: &Tensor, dropout: Option<&Tensor>, track: bool) -> Result<Tensor> {
        let hidden = match dropout {
            Some(mask) => hidden.mul(mask)?,
            None => hidden.clone(),
        };
        hidden
            .matmul(&param(&self.output_weight, track).t()?)?
            .broadcast_add(&param(&self.output_bias, track))
    }
}

/// The checkpoint names of a network's parameters.
pub fn parameter_names(bidirectional: bool, layers: usize) -> Vec<&'static str> {
    let mut names = PARAMETER_NAMES.to_vec();
    if bidirectional {
        names.extend(REVERSE_PARAMETER_NAMES);
    }
    names.extend(UPPER_PARAMETER_NAMES[..layers - 1].iter().flatten());
    names
}

/// `rows` `[N, W]` with a constant-1 column appended (the bias's input), `[N, W + 1]`.
fn with_ones(rows: &Tensor) -> Result<Tensor> {
    let ones = Tensor::ones((rows.dim(0)?, 1), DType::F32, rows.device())?;
    Tensor::cat(&[rows, &ones], 1)
}

/// The row order `[T·B]` that reverses each sequence of a time-major batch in place, its
/// padding left where it is.
fn reversal(steps: usize, lengths: &[usize]) -> Result<Tensor> {
    let batch = lengths.len();
    let mut order = Vec::with_capacity(steps * batch);
    for t in 0..steps {
        for (b, &len) in lengths.iter().enumerate() {
            let source = if t < len { len - 1 - t } else { t };
            order.push((source * batch + b) as u32);
        }
    }
    Tensor::from_vec(order, steps * batch, &Device::Cpu)
}

/// A parameter as a graph input (`track`) or as a constant.
fn param(v: &Var, track: bool) -> Tensor {
    if track {
        v.as_tensor().clone()
    } else {
        v.as_tensor().detach()
    }
}

/// Mean cross-entropy over the rows whose weight row is non-zero: `weights` `[N, C]` holds
/// 1/n at the target class of each of the n scored rows and 0 elsewhere, so padding and the
/// first d steps (which have no target) cost nothing.
pub fn weighted_cross_entropy(logits: &Tensor, weights: &Tensor) -> Result<Tensor> {
    let log_probs = candle_nn::ops::log_softmax(logits, D::Minus1)?;
    (log_probs * weights)?.sum_all()?.neg()
}

/// The same cross-entropy on the six mouth classes, whose probabilities are the sums of their
/// visemes' (what the engine's [decision](mouthpiece_core::decision) compares first); the
/// targets are `weights` summed the same way.
pub fn mouth_class_cross_entropy(logits: &Tensor, weights: &Tensor) -> Result<Tensor> {
    let membership = mouth_class_membership(logits.dim(D::Minus1)?)?;
    // Not softmax_last_dim: candle's fused softmax has no backward pass.
    let probs = candle_nn::ops::log_softmax(logits, D::Minus1)?.exp()?;
    // The floor keeps the log finite for a class the network rules out entirely.
    let log_class = probs.matmul(&membership)?.affine(1.0, 1e-7)?.log()?;
    (log_class * weights.matmul(&membership)?)?.sum_all()?.neg()
}

/// `[classes, 6]`: 1 where viseme c belongs to mouth class k.
fn mouth_class_membership(classes: usize) -> Result<Tensor> {
    use mouthpiece_core::viseme::{MouthClass, Viseme};
    let k = MouthClass::ALL.len();
    let mut m = vec![0.0f32; classes * k];
    for (c, v) in Viseme::ALL.iter().enumerate().take(classes) {
        m[c * k + v.mouth_class() as usize] = 1.0;
    }
    Tensor::from_vec(m, (classes, k), &Device::Cpu)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f32], b: &[f32], what: &str) {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-3);
        let worst = a
            .iter()
            .zip(b)
            .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            worst <= 1e-5 * scale.max(1.0),
            "{what}: max difference {worst} (scale {scale})"
        );
    }

    #[test]
    fn an_auxiliary_head_adds_outputs_without_changing_the_classes() {
        let (steps, batch, f, h) = (7, 2, 3, 5);
        let mut rng = Rng::new(4);
        let net = Network::init(f, h, 12, false, 1, &mut rng).unwrap();
        let aux = net.with_aux_head(40, &mut rng).unwrap();
        assert_eq!((aux.classes(), aux.aux_classes()), (12, 40));
        let x: Vec<f32> = (0..steps * batch * (f + 1))
            .map(|i| {
                if i % (f + 1) == f {
                    1.0
                } else {
                    (i as f32 * 0.7).sin()
                }
            })
            .collect();
        let x = Tensor::from_vec(x, (steps, batch, f + 1), &Device::Cpu).unwrap();
        let (main, extra) = aux.forward_heads(&x, &[steps; 2], None, false).unwrap();
        let flat = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let plain = net.forward(&x, &[steps; 2], None, false).unwrap();
        // The same numbers, to rounding (the product's blocking depends on its width).
        close(&flat(&main), &flat(&plain), "class logits");
        assert_eq!(extra.unwrap().dims(), [steps * batch, 40]);
        // Exported: the classes alone; a checkpoint's weights: both, and back again.
        assert_eq!(aux.to_weights().unwrap(), net.to_weights().unwrap());
        let full = aux.to_weights_with_aux().unwrap();
        assert_eq!(full.classes, 52);
        let back = Network::from_weights_with_aux(&full, 40).unwrap();
        assert_eq!(back.to_weights_with_aux().unwrap(), full);
        assert!(Network::from_weights_with_aux(&net.to_weights().unwrap(), 12).is_err());
    }

    #[test]
    fn fused_recurrence_matches_reference_autograd() {
        fused_matches_reference(1);
    }

    #[test]
    fn stacked_layers_match_reference_autograd() {
        fused_matches_reference(3);
    }

    /// The fused forward pass of a network of `layers` layers against the op-by-op one: logits
    /// and every parameter's gradient.
    fn fused_matches_reference(layers: usize) {
        let (steps, batch, f, h, c) = (40, 3, 5, 16, 12);
        let mut rng = Rng::new(2);
        let net = Network::init(f, h, c, false, layers, &mut rng).unwrap();
        assert_eq!(net.parameters().len(), 5 + 3 * (layers - 1));
        let x: Vec<f32> = (0..steps * batch * (f + 1))
            .map(|i| {
                if i % (f + 1) == f {
                    1.0
                } else {
                    rng.symmetric(2.0)
                }
            })
            .collect();
        let x = Tensor::from_vec(x, (steps, batch, f + 1), &Device::Cpu).unwrap();
        let mask: Vec<f32> = (0..steps * batch * h)
            .map(|_| if rng.next_f32() < 0.3 { 0.0 } else { 1.0 / 0.7 })
            .collect();
        let mask = Tensor::from_vec(mask, (steps * batch, h), &Device::Cpu).unwrap();
        let mut weights = vec![0.0f32; steps * batch * c];
        for (row, w) in weights.chunks_exact_mut(c).enumerate() {
            w[row % c] = 1.0 / (steps * batch) as f32;
        }
        let weights = Tensor::from_vec(weights, (steps * batch, c), &Device::Cpu).unwrap();

        let lengths = [steps; 3];
        let fused = net.forward(&x, &lengths, Some(&mask), true).unwrap();
        let reference = net.forward_reference(&x, Some(&mask), true).unwrap();
        let flat = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        close(&flat(&fused), &flat(&reference), "logits");
        let g1 = weighted_cross_entropy(&fused, &weights)
            .unwrap()
            .backward()
            .unwrap();
        let g2 = weighted_cross_entropy(&reference, &weights)
            .unwrap()
            .backward()
            .unwrap();
        for (var, name) in net.parameters().iter().zip(net.parameter_names()) {
            let a = flat(g1.get(var.as_tensor()).unwrap());
            let b = flat(g2.get(var.as_tensor()).unwrap());
            close(&a, &b, name);
        }
        let untracked = net.forward(&x, &lengths, Some(&mask), false).unwrap();
        assert_eq!(flat(&untracked), flat(&fused));
    }

    #[test]
    fn mouth_class_loss_scores_the_summed_class_probability() {
        use mouthpiece_core::viseme::Viseme;
        // Row 0: all mass on D and S (both teeth), target Ee (teeth): the class is certain.
        // Row 1: uniform over the 12 visemes, target M: closed holds 1/12.
        let mut logits = vec![-30.0f32; 24];
        logits[Viseme::D.index()] = 0.0;
        logits[Viseme::S.index()] = 0.0;
        logits[12..].fill(0.0);
        let mut weights = vec![0.0f32; 24];
        weights[Viseme::Ee.index()] = 0.5;
        weights[12 + Viseme::M.index()] = 0.5;
        let t = |v: Vec<f32>| Tensor::from_vec(v, (2, 12), &Device::Cpu).unwrap();
        let logits = Var::from_tensor(&t(logits)).unwrap();
        let loss = mouth_class_cross_entropy(logits.as_tensor(), &t(weights)).unwrap();
        let want = 0.5 * (12.0f32).ln();
        let got = loss.to_scalar::<f32>().unwrap();
        assert!((got - want).abs() < 1e-4, "{got} vs {want}");
        // The gradient reaches the logits: raising M's lowers the loss of row 1.
        let grads = loss.backward().unwrap();
        let g = grads
            .get(logits.as_tensor())
            .unwrap()
            .to_vec2::<f32>()
            .unwrap();
        assert!(g[1][Viseme::M.index()] < -0.1, "{:?}", g[1]);
    }
}
