//! Property tests of the vehicle-file parser: garbage and mutated files must give `Err`
//! (naming the file), never a panic, and whatever parses must pass `validate`.

use fahv_core::vehicle::PARKER2007_TOML;
use fahv_core::{Error, Vehicle};
use proptest::prelude::*;

const FILE: &str = "fuzz.toml";

fn check(text: &str) -> fahv_core::Result<Vehicle> {
    match Vehicle::from_toml_str(text, FILE) {
        Ok(v) => {
            assert!(v.validate().is_ok(), "parsed a vehicle that fails validate()");
            Ok(v)
        }
        Err(e) => {
            assert!(matches!(e, Error::Parse { .. }), "not a parse error: {e:?}");
            let msg = e.to_string();
            assert!(msg.starts_with(FILE), "message does not name the file: {msg}");
            Err(e)
        }
    }
}

/// Lines of the shipped file that carry data (not blank, not a comment).
fn data_lines() -> Vec<usize> {
    PARKER2007_TOML
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, _)| i)
        .collect()
}

/// Byte offsets of every `value = <number>` token of the shipped file.
fn value_spans() -> Vec<(usize, usize)> {
    let t = PARKER2007_TOML;
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = t[from..].find("value = ") {
        let start = from + i + "value = ".len();
        let rest = &t[start..];
        if !rest.starts_with('[') {
            let len = rest.find([',', ' ']).unwrap_or(rest.len());
            out.push((start, start + len));
        }
        from = start;
    }
    out
}

fn number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("+nan".to_string()),
        Just("1e400".to_string()),
        Just("-0.0".to_string()),
        Just("0".to_string()),
        Just("\"3.0\"".to_string()),
        Just("true".to_string()),
        Just("[1.0]".to_string()),
        Just("{}".to_string()),
        Just("".to_string()),
        any::<f64>().prop_map(|x| if x.is_finite() { format!("{x:e}") } else { "nan".to_string() }),
        (-1e6f64..1e6).prop_map(|x| format!("{x:?}")),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn garbage_text_is_an_error(text in ".{0,400}") {
        prop_assert!(check(&text).is_err());
    }

    #[test]
    fn toml_like_garbage_is_an_error(text in r"(\[[a-z]{1,8}\]\n|[a-zA-Z_]{1,8} = (\{ ?value = [0-9.e+-]{1,8} ?\}|[0-9.]{1,5}|\x22[a-z]{0,5}\x22)\n){0,30}") {
        prop_assert!(check(&text).is_err());
    }

    #[test]
    fn deleting_any_data_line_is_an_error(k in any::<prop::sample::Index>()) {
        let lines = data_lines();
        let drop = lines[k.index(lines.len())];
        let text: Vec<&str> = PARKER2007_TOML.lines().enumerate().filter(|(i, _)| *i != drop).map(|(_, l)| l).collect();
        let r = check(&text.join("\n"));
        prop_assert!(r.is_err(), "deleting line {} ({:?}) still parses", drop + 1, PARKER2007_TOML.lines().nth(drop));
    }

    #[test]
    fn truncated_files_are_errors(cut in 0usize..PARKER2007_TOML.rfind("value =").unwrap()) {
        let mut cut = cut;
        while !PARKER2007_TOML.is_char_boundary(cut) {
            cut -= 1;
        }
        prop_assert!(check(&PARKER2007_TOML[..cut]).is_err());
    }

    #[test]
    fn replaced_numbers_parse_only_when_valid(k in any::<prop::sample::Index>(), new in number_text()) {
        let spans = value_spans();
        let (a, b) = spans[k.index(spans.len())];
        let text = format!("{}{}{}", &PARKER2007_TOML[..a], new, &PARKER2007_TOML[b..]);
        let r = check(&text);
        let lower = new.to_ascii_lowercase();
        if lower.contains("nan") || lower.contains("inf") || lower == "1e400" {
            let msg = r.as_ref().err().map(ToString::to_string).unwrap_or_default();
            prop_assert!(r.is_err(), "non-finite {new} accepted");
            // The message names the key that was replaced.
            let line = PARKER2007_TOML[..a].lines().last().unwrap_or("");
            let key = line.split('=').next().unwrap_or("").trim();
            prop_assert!(msg.contains(key), "{msg:?} does not name {key:?}");
        }
        if new.starts_with('"') || new == "true" || new.starts_with('[') || new.starts_with('{') || new.is_empty() {
            prop_assert!(r.is_err(), "{new} accepted as a number");
        }
    }

    #[test]
    fn random_byte_edits_never_panic(edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..8)) {
        let mut bytes = PARKER2007_TOML.as_bytes().to_vec();
        for (i, b, op) in edits {
            if bytes.is_empty() {
                break;
            }
            let at = i.index(bytes.len());
            match op {
                0 => bytes[at] = b,
                1 => bytes.insert(at, b),
                _ => { bytes.remove(at); }
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        let _ = check(&text);
    }
}

#[test]
fn shipped_file_parses() {
    assert!(check(PARKER2007_TOML).is_ok());
    assert!(value_spans().len() >= 30, "{}", value_spans().len());
}
