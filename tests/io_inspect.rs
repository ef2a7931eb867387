//! The `inspect` command on frame dumps: frames, fields and per-field min/max/mean as JSON
//! (checked against the JSON grammar) and CSV, and the intact prefix of a damaged dump.

use detailflow::io::dump::demo::{demo_frame, write_demo};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("detailflow-io-inspect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn demo(path: &Path, frames: u64, cells: u32) -> Vec<u8> {
    write_demo(path, frames, cells, Duration::ZERO, None, &mut |_| {}).unwrap();
    std::fs::read(path).unwrap()
}

fn detailflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// A strict JSON syntax check (RFC 8259 grammar, no semantics): returns the rest after one value.
fn json_value(s: &[u8]) -> Result<&[u8], String> {
    let s = skip_ws(s);
    match s.first() {
        Some(b'{') => {
            let mut s = skip_ws(&s[1..]);
            if s.first() == Some(&b'}') {
                return Ok(&s[1..]);
            }
            loop {
                s = json_string(skip_ws(s))?;
                s = skip_ws(s);
                s = s.strip_prefix(b":").ok_or("expected :")?;
                s = skip_ws(json_value(s)?);
                match s.first() {
                    Some(b',') => s = &s[1..],
                    Some(b'}') => return Ok(&s[1..]),
                    _ => return Err("expected , or }".into()),
                }
            }
        }
        Some(b'[') => {
            let mut s = skip_ws(&s[1..]);
            if s.first() == Some(&b']') {
                return Ok(&s[1..]);
            }
            loop {
                s = skip_ws(json_value(s)?);
                match s.first() {
                    Some(b',') => s = &s[1..],
                    Some(b']') => return Ok(&s[1..]),
                    _ => return Err("expected , or ]".into()),
                }
            }
        }
        Some(b'"') => json_string(s),
        Some(b't') => s.strip_prefix(b"true").ok_or("bad literal".into()),
        Some(b'f') => s.strip_prefix(b"false").ok_or("bad literal".into()),
        Some(b'n') => s.strip_prefix(b"null").ok_or("bad literal".into()),
        Some(_) => {
            let end = s
                .iter()
                .position(|c| !b"+-0123456789.eE".contains(c))
                .unwrap_or(s.len());
            let num = std::str::from_utf8(&s[..end]).unwrap();
            let ok = !num.is_empty()
                && num.parse::<f64>().is_ok()
                && !num.starts_with('+')
                && !num.starts_with('.')
                && !num.ends_with('.');
            if ok {
                Ok(&s[end..])
            } else {
                Err(format!("bad number {num:?}"))
            }
        }
        None => Err("unexpected end".into()),
    }
}

fn skip_ws(s: &[u8]) -> &[u8] {
    let n = s.iter().position(|c| !b" \t\r\n".contains(c)).unwrap_or(s.len());
    &s[n..]
}

fn json_string(s: &[u8]) -> Result<&[u8], String> {
    let mut i = 1;
    if s.first() != Some(&b'"') {
        return Err("expected string".into());
    }
    while i < s.len() {
        match s[i] {
            b'\\' => i += 2,
            b'"' => return Ok(&s[i + 1..]),
            c if c < 0x20 => return Err("control character in string".into()),
            _ => i += 1,
        }
    }
    Err("unterminated string".into())
}

fn assert_json(text: &str) {
    let rest = json_value(text.as_bytes()).unwrap_or_else(|e| panic!("invalid JSON ({e}): {text:.300}"));
    assert!(skip_ws(rest).is_empty(), "trailing data after JSON");
}

#[test]
fn the_json_checker_rejects_broken_json() {
    for bad in ["{\"a\":1,}", "[1 2]", "{\"a\" 1}", "[nan]", "{\"a\":[1,2}", "\"x"] {
        assert!(
            json_value(bad.as_bytes()).is_err() || !skip_ws(json_value(bad.as_bytes()).unwrap()).is_empty(),
            "{bad}"
        );
    }
}

#[test]
fn inspect_lists_frames_and_prints_fields_as_json_and_csv() {
    let path = temp("inspect.dfd");
    let cells = 24u32;
    write_demo(&path, 3, cells, Duration::ZERO, Some(2), &mut |_| {}).unwrap();
    let p = path.to_str().unwrap();

    let out = detailflow(&["inspect", p, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_json(&text);
    for key in [
        "\"version\":2",
        "\"origin\":[0,0,0]",
        "\"lattice\":[24,1,1]",
        "\"solver\":\"lbm\"",
        "\"scene_hash\":\"deadbeef0badf00d\"",
        "\"frame_count\":3",
        "\"dims\":[24,1,1]",
        "{\"name\":\"velocity\",\"type\":\"f32\",\"components\":3,\"count\":24,\"per_frame\":false}",
        "{\"name\":\"tracer_ids\",\"type\":\"u32\",\"components\":1,\"count\":null,\"per_frame\":true}",
        "\"index\":2,\"time\":0.08,\"step\":96,\"checkpoint\":false",
        "\"index\":1,\"time\":0.04,\"step\":48,\"checkpoint\":true",
        "\"damage\":null",
    ] {
        assert!(text.contains(key), "inspect --json lacks {key}: {text}");
    }
    // Statistics of frame 1's density, computed here from the demo values.
    let f1 = demo_frame(1, cells as usize);
    let min = f1.density.iter().cloned().fold(f32::INFINITY, f32::min);
    let max = f1.density.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
    let stats = format!("{{\"name\":\"density\",\"count\":24,\"stats\":[{{\"min\":{min},\"max\":{max},");
    assert!(text.contains(&stats), "lacks {stats}: {text}");

    let out = detailflow(&["inspect", p, "--frame", "1", "--field", "velocity", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_json(&text);
    let n = cells as usize;
    let v = &f1.velocity;
    let first = format!(
        "\"data\":[[{},{},{}],[{},{},{}]",
        v[0],
        v[n],
        v[2 * n],
        v[1],
        v[n + 1],
        v[2 * n + 1]
    );
    assert!(text.contains(&first), "lacks {first}: {text}");
    assert!(text.contains("\"field\":\"velocity\",\"type\":\"f32\",\"components\":3,\"count\":24"));
    assert_eq!(text.matches('[').count(), 1 + n, "one array per element plus data");

    let out = detailflow(&["inspect", p, "--frame", "1", "--field", "density", "--csv"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "index,x,y,z,density");
    assert_eq!(lines.len(), n + 1);
    for (i, line) in lines[1..].iter().enumerate() {
        let cols: Vec<&str> = line.split(',').collect();
        assert_eq!(cols[..4], [i.to_string(), i.to_string(), "0".into(), "0".into()]);
        assert_eq!(cols[4].parse::<f32>().unwrap().to_bits(), f1.density[i].to_bits());
    }

    let out = detailflow(&["inspect", p, "--csv"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.lines().count(),
        1 + 3 * (1 + 3 + 1 + 1),
        "one row per frame × field × component"
    );

    let out = detailflow(&["inspect", p]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 frames"));

    let out = detailflow(&["inspect", p, "--frame", "0", "--field", "pressure"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no field `pressure`") && err.contains("density, velocity, flags"),
        "{err}"
    );
}

#[test]
fn inspect_shows_the_intact_prefix_of_a_damaged_dump_and_fails() {
    let path = temp("inspect-cut.dfd");
    let bytes = demo(&path, 3, 8);
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    let out = detailflow(&["inspect", path.to_str().unwrap(), "--json"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("frame 2 is truncated") && err.contains("frames 0–1 are intact"),
        "{err}"
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_json(&text);
    assert!(
        text.contains("\"frame_count\":2") && text.contains("\"damage\":\""),
        "{text}"
    );
}
