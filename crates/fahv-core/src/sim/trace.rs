//! Recorded signals: each group of channels in one channel-major buffer that NumPy takes
//! over without a copy. Buffers are allocated fallibly: a record too large for the machine is
//! an `Error`, never an abort.

use crate::control::{ControlOutput, Measurement};
use crate::error::{invalid, Result};
use crate::limits::human_bytes;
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

/// The error of a record the machine cannot hold.
fn too_large(values: usize) -> crate::error::Error {
    let bytes = human_bytes(values as f64 * 8.0);
    invalid("record_every", format!("cannot allocate {bytes} for the recorded samples; raise record_every"))
}

/// Room for `extra` more values in `v`, reserved fallibly.
fn reserve(v: &mut Vec<f64>, extra: usize) -> Result<()> {
    v.try_reserve_exact(extra).map_err(|_| too_large(v.len().saturating_add(extra)))
}

impl Trace {
    pub fn with_capacity(channels: usize, cap: usize) -> Result<Self> {
        let n = channels.checked_mul(cap).ok_or_else(|| too_large(usize::MAX / 8))?;
        let mut data = Vec::new();
        reserve(&mut data, n)?;
        data.resize(n, 0.0);
        Ok(Trace { data, channels, cap, len: 0 })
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

    /// Append one sample of every channel. Within the capacity (which the step loop reserves
    /// exactly) nothing is allocated; past it the buffer grows fallibly.
    #[inline(always)]
    fn push(&mut self, vals: &[f64]) -> Result<()> {
        debug_assert_eq!(vals.len(), self.channels);
        if self.len == self.cap {
            self.grow()?;
        }
        for (i, v) in vals.iter().enumerate() {
            self.data[i * self.cap + self.len] = *v;
        }
        self.len += 1;
        Ok(())
    }

    /// Doubles the capacity (fallibly) and moves the channels to the new stride.
    #[cold]
    fn grow(&mut self) -> Result<()> {
        let cap = self.cap.checked_mul(2).and_then(|c| c.checked_add(1)).ok_or_else(|| too_large(usize::MAX / 8))?;
        let n = self.channels.checked_mul(cap).ok_or_else(|| too_large(usize::MAX / 8))?;
        let extra = n - self.data.len();
        reserve(&mut self.data, extra)?;
        self.data.resize(n, 0.0);
        // Move the later channels first: their new places lie above the old ones.
        for i in (0..self.channels).rev() {
            self.data.copy_within(i * self.cap..i * self.cap + self.len, i * cap);
        }
        self.cap = cap;
        Ok(())
    }

    /// The samples as one row-major (channels, len) buffer (shrinking allocates nothing).
    pub fn into_row_major(mut self) -> Vec<f64> {
        let cap = self.len;
        for i in 0..self.channels {
            self.data.copy_within(i * self.cap..i * self.cap + self.len, i * cap);
        }
        self.data.truncate(self.channels * cap);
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
    /// The exogenous channels (`EXOGENOUS_NAMES`) of a run that has any, else no channel.
    pub exogenous: Trace,
}

/// The exogenous channels: the applied elevator deflection, the disturbances and the gust at
/// the sample, then the 13 states as the controller measured them.
pub const EXOGENOUS_NAMES: [&str; 5] = ["delta_e_applied", "d_V", "d_gamma", "d_Q", "w_gust"];
pub const EXOGENOUS_CHANNELS: usize = EXOGENOUS_NAMES.len() + NX;

impl Record {
    /// Channels of a record: time, the states, the inputs, both references with four
    /// derivatives, both sliding chains, the disturbance estimates and the surfaces.
    pub const CHANNELS: usize = 1 + NX + NU + 5 + 5 + 3 + 4 + 2 + 2;

    /// Bytes of `samples` recorded samples, with the exogenous channels or without.
    pub fn bytes(samples: usize, exogenous: bool) -> f64 {
        samples as f64 * Self::channels(exogenous) as f64 * 8.0
    }

    pub fn channels(exogenous: bool) -> usize {
        Self::CHANNELS + if exogenous { EXOGENOUS_CHANNELS } else { 0 }
    }

    /// Room for `n` samples, allocated fallibly.
    pub(super) fn with_capacity(n: usize, exogenous: bool) -> Result<Self> {
        let mut time = Vec::new();
        reserve(&mut time, n)?;
        Ok(Record {
            time,
            states: Trace::with_capacity(NX, n)?,
            inputs: Trace::with_capacity(NU, n)?,
            ref_v: Trace::with_capacity(5, n)?,
            ref_h: Trace::with_capacity(5, n)?,
            chain_v: Trace::with_capacity(3, n)?,
            chain_h: Trace::with_capacity(4, n)?,
            d_hat: Trace::with_capacity(2, n)?,
            surface: Trace::with_capacity(2, n)?,
            exogenous: Trace::with_capacity(if exogenous { EXOGENOUS_CHANNELS } else { 0 }, n)?,
        })
    }

    /// Append one sample; allocates nothing within the capacity reserved.
    #[inline(always)]
    pub(super) fn push(
        &mut self,
        t: f64,
        x: &[f64; NX],
        m: &Measurement,
        out: &ControlOutput,
        exo: Option<&[f64; EXOGENOUS_CHANNELS]>,
    ) -> Result<()> {
        if self.time.len() == self.time.capacity() {
            let extra = self.time.len().max(1);
            reserve(&mut self.time, extra)?;
        }
        self.time.push(t);
        self.states.push(x)?;
        self.inputs.push(&out.u)?;
        self.ref_v.push(&m.ref_v)?;
        self.ref_h.push(&m.ref_h)?;
        self.chain_v.push(&out.chain_v)?;
        self.chain_h.push(&out.chain_h)?;
        self.d_hat.push(&out.d_hat)?;
        self.surface.push(&out.surface)?;
        if let Some(exo) = exo {
            self.exogenous.push(exo)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{Record, Trace};

    /// Channels stay contiguous through growth past the capacity, and the finished trace is
    /// the row-major (channels, samples) array, also when fewer samples than the capacity came.
    #[test]
    fn trace_is_channel_major_through_growth_and_short_runs() {
        for (cap, n) in [(0, 5), (3, 3), (3, 10), (8, 2)] {
            let mut t = Trace::with_capacity(3, cap).unwrap();
            for k in 0..n {
                let k = k as f64;
                t.push(&[k, 10.0 + k, 100.0 + k]).unwrap();
            }
            let want: Vec<f64> = (0..3).flat_map(|c| (0..n).map(move |k| [0.0, 10.0, 100.0][c] + k as f64)).collect();
            assert_eq!((t.channels(), t.len()), (3, n));
            assert_eq!(t.channel(1), &want[n..2 * n]);
            assert_eq!(t.into_row_major(), want, "cap {cap}, {n} samples");
        }
    }

    /// A buffer the machine cannot hold is an error naming record_every, not an abort.
    #[test]
    fn impossible_records_are_errors() {
        let e = Trace::with_capacity(37, usize::MAX / 16).unwrap_err();
        assert_eq!(e.field(), Some("record_every"));
        let e = Record::with_capacity(usize::MAX / 64, false).unwrap_err();
        assert!(e.to_string().starts_with("record_every: cannot allocate"), "{e}");
        assert_eq!(Record::CHANNELS, 37);
    }
}
