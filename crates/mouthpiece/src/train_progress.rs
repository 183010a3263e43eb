//! The terminal observer of `mouthpiece train`: an indicatif bar over the batches of the current epoch showing the
//! epoch, the running loss, the last validation accuracy and the time left, plus one log line
//! per epoch (also when stderr is not a terminal, e.g. under `nohup`).

use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use mouthpiece_train::trainer::{Best, EpochRecord, Observer};

/// Progress on stderr.
pub struct ProgressObserver {
    bar: ProgressBar,
    epoch: usize,
    max_epochs: usize,
    loss_sum: f64,
    batches_done: u64,
    last_val: Option<f64>,
    /// Best validation accuracy so far and its epoch.
    best: Option<(f64, usize)>,
    /// Epochs finished in this process and their total seconds, for the time-left estimate.
    timed_epochs: usize,
    timed_seconds: f64,
    epoch_started: Instant,
    quiet: bool,
}

impl ProgressObserver {
    /// A bar on stderr; `quiet` shows nothing but errors.
    pub fn new(quiet: bool) -> Self {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(0)
        };
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} batches  {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        ProgressObserver {
            bar,
            epoch: 0,
            max_epochs: 0,
            loss_sum: 0.0,
            batches_done: 0,
            last_val: None,
            best: None,
            timed_epochs: 0,
            timed_seconds: 0.0,
            epoch_started: Instant::now(),
            quiet,
        }
    }

    /// Prints `line` above the bar (or plainly when there is no terminal).
    pub fn line(&self, line: &str) {
        if self.quiet {
            return;
        }
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// Upper bound on the time left: this epoch's rest plus every remaining epoch (early
    /// stopping may end the run sooner).
    fn time_left(&self) -> String {
        let elapsed = self.epoch_started.elapsed().as_secs_f64();
        let len = self.bar.length().unwrap_or(1).max(1) as f64;
        let per_epoch = if self.timed_epochs > 0 {
            self.timed_seconds / self.timed_epochs as f64
        } else if self.batches_done > 0 {
            elapsed * len / self.batches_done as f64
        } else {
            return "?".into();
        };
        let this_epoch = (per_epoch - elapsed).max(0.0);
        let rest = per_epoch * self.max_epochs.saturating_sub(self.epoch) as f64;
        format_duration(this_epoch + rest)
    }
}

impl Observer for ProgressObserver {
    fn info(&mut self, line: &str) {
        self.line(line);
    }

    fn epoch_started(&mut self, epoch: usize, max_epochs: usize, batches: usize) {
        (self.epoch, self.max_epochs) = (epoch, max_epochs);
        (self.loss_sum, self.batches_done) = (0.0, 0);
        self.epoch_started = Instant::now();
        self.bar.reset();
        self.bar.set_length(batches as u64);
        self.bar.set_prefix(format!("epoch {epoch}/{max_epochs}"));
    }

    fn batch_done(&mut self, loss: f64) {
        self.loss_sum += loss;
        self.batches_done += 1;
        let val = match (self.last_val, self.best) {
            (Some(last), Some((best, epoch))) => {
                format!(
                    "{:.1}% (best {:.1}% at {epoch})",
                    100.0 * last,
                    100.0 * best
                )
            }
            _ => "-".to_string(),
        };
        self.bar.set_message(format!(
            "loss {:.3}  val acc {val}  ≤{} left",
            self.loss_sum / self.batches_done as f64,
            self.time_left()
        ));
        self.bar.inc(1);
    }

    fn epoch_done(&mut self, r: &EpochRecord, best: &Best) {
        self.timed_epochs += 1;
        self.timed_seconds += r.train_seconds + r.val_seconds;
        self.last_val = Some(r.val_accuracy);
        self.line(&format!(
            "epoch {:>3}/{}: loss {:.4}  train acc {:5.1}%  val loss {:.4}  val acc {:5.1}%{}  \
             {}({:.1} s train + {:.1} s val)",
            r.epoch,
            self.max_epochs,
            r.train_loss,
            100.0 * r.train_accuracy,
            r.val_loss,
            100.0 * r.val_accuracy,
            if r.improved { " *best*" } else { "" },
            r.val_mouth_class.map_or(String::new(), |m| format!(
                "val mouth class {:5.1}% at 24 fps  ",
                100.0 * m
            )),
            r.train_seconds,
            r.val_seconds,
        ));
        self.best = Some((best.val_accuracy, best.epoch));
    }
}

/// `1h02m`, `3m05s`, `42s`.
pub fn format_duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m{s:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

#[cfg(test)]
mod tests {
    use super::format_duration;

    #[test]
    fn durations() {
        assert_eq!(format_duration(42.4), "42s");
        assert_eq!(format_duration(185.0), "3m05s");
        assert_eq!(format_duration(3725.0), "1h02m");
    }
}
