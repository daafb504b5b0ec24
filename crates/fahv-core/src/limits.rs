//! Process-wide resource limits: how many bytes one run may record.
//!
//! The limit is `DEFAULT_MAX_RECORD_BYTES` unless the environment variable
//! `FAHV_MAX_RECORD_BYTES` (a whole number of bytes, read once, when fahv first checks a run)
//! or `set_max_record_bytes` says otherwise. A run whose recorded samples would take more is
//! refused before anything is allocated (`Scenario::steps`).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use crate::error::{invalid, Result};

/// 2 GiB: a 300-s run recorded at every 1-ms step takes 89 MB.
pub const DEFAULT_MAX_RECORD_BYTES: u64 = 2 << 30;

/// The environment variable that sets the limit for a process (and the processes it starts).
pub const MAX_RECORD_BYTES_ENV: &str = "FAHV_MAX_RECORD_BYTES";

/// The limit `set_max_record_bytes` gave; 0 means none (the environment's or the default).
static OVERRIDE: AtomicU64 = AtomicU64::new(0);

/// Set the limit for this process; `None` goes back to the environment's or the default.
pub fn set_max_record_bytes(bytes: Option<u64>) -> Result<()> {
    match bytes {
        Some(0) => Err(invalid("max_record_bytes", "must be >= 1 byte, got 0")),
        Some(n) => {
            OVERRIDE.store(n, Ordering::Relaxed);
            Ok(())
        }
        None => {
            OVERRIDE.store(0, Ordering::Relaxed);
            Ok(())
        }
    }
}

/// The bytes one run may record: the value set, else `FAHV_MAX_RECORD_BYTES`, else the default.
/// A malformed environment variable is an error naming it (not silently the default).
pub fn max_record_bytes() -> Result<u64> {
    match OVERRIDE.load(Ordering::Relaxed) {
        0 => from_env().clone().map_err(|msg| invalid(MAX_RECORD_BYTES_ENV, msg)),
        n => Ok(n),
    }
}

fn from_env() -> &'static std::result::Result<u64, String> {
    static ENV: OnceLock<std::result::Result<u64, String>> = OnceLock::new();
    ENV.get_or_init(|| match std::env::var(MAX_RECORD_BYTES_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(DEFAULT_MAX_RECORD_BYTES),
        Err(std::env::VarError::NotUnicode(_)) => {
            Err("must be a whole number of bytes >= 1, got non-UTF-8 text".into())
        }
        Ok(text) => parse_bytes(&text),
    })
}

/// A whole number of bytes >= 1 (digits, surrounding spaces allowed).
pub fn parse_bytes(text: &str) -> std::result::Result<u64, String> {
    match text.trim().parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("must be a whole number of bytes >= 1, got {text:?}")),
    }
}

/// `bytes` for people: "88.8 MB", "296.0 GB" (powers of 1000).
pub fn human_bytes(bytes: f64) -> String {
    const UNITS: [&str; 7] = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut unit = 0;
    while v >= 1000.0 && unit + 1 < UNITS.len() {
        v /= 1000.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{v:.0} B")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_whole_byte_counts_only() {
        assert_eq!(parse_bytes(" 1024 "), Ok(1024));
        for bad in ["", "0", "-1", "1.5", "2GB", "abc", "1e9"] {
            assert!(parse_bytes(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn human_bytes_uses_decimal_units() {
        assert_eq!(human_bytes(512.0), "512 B");
        assert_eq!(human_bytes(88_800_296.0), "88.8 MB");
        assert_eq!(human_bytes(2.96e11), "296.0 GB");
    }
}
