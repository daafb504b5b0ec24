//! Recorded signals: each group of channels in one channel-major buffer that NumPy takes
//! over without a copy.

use crate::control::{ControlOutput, Measurement};
use crate::plant::{NU, NX};

/// Samples of `channels` signals, channel-major in one buffer: each channel's samples are
/// contiguous, so the finished trace is a (channels, samples) array with time on the last
/// axis that the bindings hand to NumPy without a copy.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Channel i's samples start at i * cap.
    data: Vec<f64>,
    channels: usize,
    cap: usize,
    len: usize,
}

impl Trace {
    pub fn with_capacity(channels: usize, cap: usize) -> Self {
        Trace { data: vec![0.0; channels * cap], channels, cap, len: 0 }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Samples per channel.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Channel i's samples.
    pub fn channel(&self, i: usize) -> &[f64] {
        &self.data[i * self.cap..i * self.cap + self.len]
    }

    #[inline(always)]
    fn push(&mut self, vals: &[f64]) {
        debug_assert_eq!(vals.len(), self.channels);
        if self.len == self.cap {
            self.regrow(2 * self.cap + 1);
        }
        for (i, v) in vals.iter().enumerate() {
            self.data[i * self.cap + self.len] = *v;
        }
        self.len += 1;
    }

    /// Moves the channels to a new stride `cap` (>= len), in place.
    fn regrow(&mut self, cap: usize) {
        if cap > self.cap {
            self.data.resize(self.channels * cap, 0.0);
            // Move the later channels first: their new places lie above the old ones.
            for i in (0..self.channels).rev() {
                self.data.copy_within(i * self.cap..i * self.cap + self.len, i * cap);
            }
        } else {
            for i in 0..self.channels {
                self.data.copy_within(i * self.cap..i * self.cap + self.len, i * cap);
            }
            self.data.truncate(self.channels * cap);
        }
        self.cap = cap;
    }

    /// The samples as one row-major (channels, len) buffer.
    pub fn into_row_major(mut self) -> Vec<f64> {
        self.regrow(self.len);
        self.data
    }
}

/// Recorded signals, each group a (channels, samples) trace.
#[derive(Clone, Debug, Default)]
pub struct Record {
    pub time: Vec<f64>,
    pub states: Trace,
    pub inputs: Trace,
    pub ref_v: Trace,
    pub ref_h: Trace,
    pub chain_v: Trace,
    pub chain_h: Trace,
    pub d_hat: Trace,
    pub surface: Trace,
}

impl Record {
    pub(super) fn with_capacity(n: usize) -> Self {
        Record {
            time: Vec::with_capacity(n),
            states: Trace::with_capacity(NX, n),
            inputs: Trace::with_capacity(NU, n),
            ref_v: Trace::with_capacity(5, n),
            ref_h: Trace::with_capacity(5, n),
            chain_v: Trace::with_capacity(3, n),
            chain_h: Trace::with_capacity(4, n),
            d_hat: Trace::with_capacity(2, n),
            surface: Trace::with_capacity(2, n),
        }
    }

    #[inline(always)]
    pub(super) fn push(&mut self, t: f64, x: &[f64; NX], m: &Measurement, out: &ControlOutput) {
        self.time.push(t);
        self.states.push(x);
        self.inputs.push(&out.u);
        self.ref_v.push(&m.ref_v);
        self.ref_h.push(&m.ref_h);
        self.chain_v.push(&out.chain_v);
        self.chain_h.push(&out.chain_h);
        self.d_hat.push(&out.d_hat);
        self.surface.push(&out.surface);
    }
}

#[cfg(test)]
mod tests {
    use super::Trace;

    /// Channels stay contiguous through growth past the capacity, and the finished trace is
    /// the row-major (channels, samples) array, also when fewer samples than the capacity came.
    #[test]
    fn trace_is_channel_major_through_growth_and_short_runs() {
        for (cap, n) in [(0, 5), (3, 3), (3, 10), (8, 2)] {
            let mut t = Trace::with_capacity(3, cap);
            for k in 0..n {
                let k = k as f64;
                t.push(&[k, 10.0 + k, 100.0 + k]);
            }
            let want: Vec<f64> = (0..3).flat_map(|c| (0..n).map(move |k| [0.0, 10.0, 100.0][c] + k as f64)).collect();
            assert_eq!((t.channels(), t.len()), (3, n));
            assert_eq!(t.channel(1), &want[n..2 * n]);
            assert_eq!(t.into_row_major(), want, "cap {cap}, {n} samples");
        }
    }
}
