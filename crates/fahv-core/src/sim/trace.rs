//! Recorded signals: each group of channels in one channel-major buffer that NumPy takes
//! over without a copy. Buffers are allocated fallibly: a record too large for the machine is
//! an `Error`, never an abort.

use crate::control::{ControlOutput, Measurement};
use crate::error::{invalid, Result};
use crate::limits::human_bytes;
use crate::native::REF_NAMES;
use crate::plant::{INPUT_NAMES, NU, NX, STATE_NAMES};

/// The record's signals after time, in the order of its groups: the states, the inputs, both
/// references with four derivatives, both sliding chains, the disturbance estimates and the
/// surfaces (the names `SimulationResult` gives them).
pub const SIGNAL_NAMES: [&str; Record::SIGNALS] = signal_names();

const fn signal_names() -> [&'static str; Record::SIGNALS] {
    const OTHERS: [&str; 11] = [
        "s1",
        "s1_dot",
        "s1_ddot",
        "s2",
        "s2_dot",
        "s2_ddot",
        "s2_dddot",
        "d_hat_V",
        "d_hat_h",
        "surface_V",
        "surface_h",
    ];
    // The references without the error integrals that end `REF_NAMES`.
    let groups: [&[&str]; 4] = [&STATE_NAMES, &INPUT_NAMES, REF_NAMES.split_at(10).0, &OTHERS];
    let mut names = [""; Record::SIGNALS];
    let (mut at, mut g) = (0, 0);
    while g < groups.len() {
        let mut i = 0;
        while i < groups[g].len() {
            names[at] = groups[g][i];
            (at, i) = (at + 1, i + 1);
        }
        g += 1;
    }
    assert!(at == names.len());
    names
}

/// A choice among the record's signals (`SIGNAL_NAMES`). A run given one records only those,
/// in one trace (`Record::signals`, in the order of `SIGNAL_NAMES`), and none of the groups:
/// a campaign that keeps eight signals writes and holds eight, not 36.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signals(u64);

impl Signals {
    /// The signals of these names (any order, repeats allowed; none: the run records only
    /// time), or an error naming `signals`.
    pub fn named<S: AsRef<str>>(names: &[S]) -> Result<Signals> {
        let mut bits = 0u64;
        for n in names {
            let n = n.as_ref();
            let i = SIGNAL_NAMES.iter().position(|k| *k == n).ok_or_else(|| {
                invalid("signals", format!("no recorded signal is called {n:?}; they are {}", SIGNAL_NAMES.join(", ")))
            })?;
            bits |= 1 << i;
        }
        Ok(Signals(bits))
    }

    pub fn count(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The chosen names, in the record's order.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        SIGNAL_NAMES.iter().enumerate().filter(move |(i, _)| self.0 >> i & 1 == 1).map(|(_, n)| *n)
    }
}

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

    /// Append one sample of the channels `bits` picks out of `vals` (bit i: vals[i]).
    #[inline(always)]
    fn push_chosen(&mut self, vals: &[f64], mut bits: u64) -> Result<()> {
        if self.len == self.cap {
            self.grow()?;
        }
        let mut at = self.len;
        while bits != 0 {
            self.data[at] = vals[bits.trailing_zeros() as usize];
            at += self.cap;
            bits &= bits - 1;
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

/// Recorded signals, each group a (channels, samples) trace; or, for a run given a choice of
/// signals, only those in `signals` (the groups then have no channel).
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
    /// The chosen signals of a run given a choice (`Signals`), else no channel.
    pub signals: Trace,
    chosen: Option<Signals>,
}

/// The exogenous channels: the applied elevator deflection, the disturbances and the gust at
/// the sample, then the 13 states as the controller measured them.
pub const EXOGENOUS_NAMES: [&str; 5] = ["delta_e_applied", "d_V", "d_gamma", "d_Q", "w_gust"];
pub const EXOGENOUS_CHANNELS: usize = EXOGENOUS_NAMES.len() + NX;

impl Record {
    /// Channels of a record: time, the states, the inputs, both references with four
    /// derivatives, both sliding chains, the disturbance estimates and the surfaces.
    pub const CHANNELS: usize = 1 + Self::SIGNALS;
    /// The signals after time (`SIGNAL_NAMES`).
    pub const SIGNALS: usize = NX + NU + 5 + 5 + 3 + 4 + 2 + 2;

    /// Bytes of `samples` recorded samples, with the exogenous channels or without, of every
    /// signal or of the chosen ones.
    pub fn bytes(samples: usize, exogenous: bool, chosen: Option<Signals>) -> f64 {
        samples as f64 * Self::channels(exogenous, chosen) as f64 * 8.0
    }

    /// Channels of a record, time included.
    pub fn channels(exogenous: bool, chosen: Option<Signals>) -> usize {
        let signals = chosen.map_or(Self::SIGNALS, Signals::count);
        1 + signals + if exogenous { EXOGENOUS_CHANNELS } else { 0 }
    }

    /// Room for `n` samples, allocated fallibly.
    pub(super) fn with_capacity(n: usize, exogenous: bool, chosen: Option<Signals>) -> Result<Self> {
        let mut time = Vec::new();
        reserve(&mut time, n)?;
        // A group has its channels only in a record of every signal.
        let all = usize::from(chosen.is_none());
        Ok(Record {
            time,
            states: Trace::with_capacity(NX * all, n)?,
            inputs: Trace::with_capacity(NU * all, n)?,
            ref_v: Trace::with_capacity(5 * all, n)?,
            ref_h: Trace::with_capacity(5 * all, n)?,
            chain_v: Trace::with_capacity(3 * all, n)?,
            chain_h: Trace::with_capacity(4 * all, n)?,
            d_hat: Trace::with_capacity(2 * all, n)?,
            surface: Trace::with_capacity(2 * all, n)?,
            exogenous: Trace::with_capacity(if exogenous { EXOGENOUS_CHANNELS } else { 0 }, n)?,
            signals: Trace::with_capacity(chosen.map_or(0, Signals::count), n)?,
            chosen,
        })
    }

    /// The chosen signals' names, in the order of `signals`' channels (none for a record of
    /// every signal).
    pub fn signal_names(&self) -> Vec<&'static str> {
        self.chosen.map(|c| c.names().collect()).unwrap_or_default()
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
        if let Some(c) = self.chosen {
            self.signals.push_chosen(&signal_values(x, m, out), c.0)?;
        } else {
            self.push_groups(x, m, out)?;
        }
        if let Some(exo) = exo {
            self.exogenous.push(exo)?;
        }
        Ok(())
    }

    #[inline(always)]
    fn push_groups(&mut self, x: &[f64; NX], m: &Measurement, out: &ControlOutput) -> Result<()> {
        self.states.push(x)?;
        self.inputs.push(&out.u)?;
        self.ref_v.push(&m.ref_v)?;
        self.ref_h.push(&m.ref_h)?;
        self.chain_v.push(&out.chain_v)?;
        self.chain_h.push(&out.chain_h)?;
        self.d_hat.push(&out.d_hat)?;
        self.surface.push(&out.surface)?;
        Ok(())
    }
}

/// One sample of every signal, in the order of `SIGNAL_NAMES`.
#[inline(always)]
fn signal_values(x: &[f64; NX], m: &Measurement, out: &ControlOutput) -> [f64; Record::SIGNALS] {
    let mut v = [0.0; Record::SIGNALS];
    let groups: [&[f64]; 8] = [x, &out.u, &m.ref_v, &m.ref_h, &out.chain_v, &out.chain_h, &out.d_hat, &out.surface];
    let mut at = 0;
    for g in groups {
        v[at..at + g.len()].copy_from_slice(g);
        at += g.len();
    }
    v
}

#[cfg(test)]
mod tests {
    use super::{Record, Signals, Trace, SIGNAL_NAMES};
    use crate::control::{ControlOutput, Measurement};
    use crate::plant::{INPUT_NAMES, STATE_NAMES};

    /// The names are the groups' in their order; a choice keeps the record's order, counts
    /// its bytes, and an unknown name is an error naming `signals`.
    #[test]
    fn signals_are_chosen_by_name() {
        assert_eq!(SIGNAL_NAMES[..13], STATE_NAMES);
        assert_eq!(SIGNAL_NAMES[13..15], INPUT_NAMES);
        assert_eq!(
            (SIGNAL_NAMES[15], SIGNAL_NAMES[20], SIGNAL_NAMES[25], SIGNAL_NAMES[35]),
            ("V_d", "h_d", "s1", "surface_h")
        );
        let c = Signals::named(&["h_d", "phi_c", "V", "V"]).unwrap();
        assert_eq!(c.names().collect::<Vec<_>>(), ["V", "phi_c", "h_d"]);
        assert_eq!(Record::channels(false, Some(c)), 4);
        assert_eq!(Record::bytes(10, true, Some(c)), 10.0 * (4 + super::EXOGENOUS_CHANNELS) as f64 * 8.0);
        assert_eq!(Record::channels(false, None), Record::CHANNELS);
        let e = Signals::named(&["V", "e_V"]).unwrap_err();
        assert_eq!(e.field(), Some("signals"));
        assert!(e.to_string().contains("\"e_V\"") && e.to_string().contains("surface_h"), "{e}");
        assert_eq!(Record::channels(false, Some(Signals::named::<&str>(&[]).unwrap())), 1);
    }

    /// A record of chosen signals holds their values in one trace, and no group.
    #[test]
    fn a_record_of_chosen_signals_holds_only_those() {
        let c = Signals::named(&["surface_V", "delta_e", "h"]).unwrap();
        let mut r = Record::with_capacity(1, false, Some(c)).unwrap();
        let m = Measurement { x: std::array::from_fn(|i| i as f64), ..Default::default() };
        let out = ControlOutput { u: [20.0, 21.0], surface: [30.0, 31.0], ..Default::default() };
        for t in [0.0, 0.5] {
            r.push(t, &m.x, &m, &out, None).unwrap();
        }
        assert_eq!(r.signal_names(), ["h", "delta_e", "surface_V"]);
        assert_eq!(
            (r.signals.channel(0), r.signals.channel(1), r.signals.channel(2)),
            (&[4.0, 4.0][..], &[21.0, 21.0][..], &[30.0, 30.0][..])
        );
        assert_eq!((r.states.channels(), r.surface.channels(), r.time.len()), (0, 0, 2));
    }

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
        let e = Record::with_capacity(usize::MAX / 64, false, None).unwrap_err();
        assert!(e.to_string().starts_with("record_every: cannot allocate"), "{e}");
        assert_eq!(Record::CHANNELS, 37);
    }
}
