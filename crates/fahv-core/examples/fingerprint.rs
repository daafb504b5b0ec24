//! Bitwise fingerprints of two closed-loop runs, for refactors that must not change a number.
//!
//! Runs the paper's Case 1 on parker2007 (hosm_smdo, 300 s) and the same scenario with the
//! saturated SMC (100 s), at dt = 1 ms recording every step, and prints for each a 64-bit
//! FNV-1a hash of the bit patterns of every recorded trace and every metric, together with
//! the step loop in use. Compare the output before and after a change, on both loops:
//!
//! ```text
//! cargo run --release -p fahv-core --example fingerprint
//! FAHV_CPU=baseline cargo run --release -p fahv-core --example fingerprint
//! ```

use fahv_core::control::ControllerKind;
use fahv_core::sim::{cpu_path, simulate, Outcome, Scenario, Trace};
use fahv_core::Vehicle;

/// 64-bit FNV-1a over bytes.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }

    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for x in v {
            self.u64(x.to_bits());
        }
    }

    fn trace(&mut self, t: &Trace) {
        self.u64(t.channels() as u64);
        for i in 0..t.channels() {
            self.f64s(t.channel(i));
        }
    }
}

/// Hash of the whole outcome, and of its parts for locating a difference.
fn fingerprint(out: &Outcome) -> (u64, Vec<(&'static str, u64)>) {
    let r = &out.record;
    let mut parts: Vec<(&'static str, u64)> = Vec::new();
    let mut part = |name: &'static str, f: &dyn Fn(&mut Fnv)| {
        let mut h = Fnv::new();
        f(&mut h);
        parts.push((name, h.0));
    };
    part("time", &|h| h.f64s(&r.time));
    part("states", &|h| h.trace(&r.states));
    part("inputs", &|h| h.trace(&r.inputs));
    part("ref_v", &|h| h.trace(&r.ref_v));
    part("ref_h", &|h| h.trace(&r.ref_h));
    part("chain_v", &|h| h.trace(&r.chain_v));
    part("chain_h", &|h| h.trace(&r.chain_h));
    part("d_hat", &|h| h.trace(&r.d_hat));
    part("surface", &|h| h.trace(&r.surface));
    part("metrics", &|h| h.f64s(&out.metrics.values()));
    part("outcome", &|h| {
        h.u64(out.success as u64);
        h.u64(out.interrupted as u64);
        h.u64(out.steps as u64);
        h.u64(out.t_end.to_bits());
    });
    let mut all = Fnv::new();
    for (_, v) in &parts {
        all.u64(*v);
    }
    (all.0, parts)
}

fn run(name: &str, sc: &Scenario) {
    let out = simulate(sc, &|| false).expect("simulation runs");
    let (all, parts) = fingerprint(&out);
    println!("{name}: {all:016x}  ({} steps, {} samples, success {})", out.steps, out.record.time.len(), out.success);
    for (part, h) in parts {
        println!("  {part:<8} {h:016x}");
    }
}

fn main() {
    let toml = include_str!("../../../python/fahv/vehicles/parker2007.toml");
    let vehicle = Vehicle::from_toml_str(toml, "parker2007.toml").expect("shipped vehicle file is valid");
    let mut sc = Scenario::from_trim(vehicle, 7710.0, 85000.0, 100.0, 2000.0).expect("Case 1 trims");
    sc.sim.dt = 1e-3;
    sc.sim.duration = 300.0;
    sc.sim.record_every = 1;
    println!("cpu_path: {}", cpu_path());
    run("case1 hosm_smdo 300 s", &sc);
    sc.controller.kind = ControllerKind::SmcSat;
    sc.sim.duration = 100.0;
    run("case1 smc_sat 100 s", &sc);
}
