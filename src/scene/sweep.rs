//! Parameter sweeps (`detailflow batch --sweep FILE`): one base scene file
//! and lists of values for some of its keys, expanded into one resolved scene
//! file per combination.
//!
//! ```toml
//! scene = "t_junction.toml"     # the base scene, relative to this file
//! zip = false                   # optional: true pairs the lists (equal lengths) instead of
//!                               # taking every combination
//!
//! [vary]                        # dotted keys of the base scene; a number indexes an array
//! "control.mode" = ["off", "direct", "detail_preserving"]
//! "control.set.0.w_v" = [1.0, 4.0]
//! ```
//!
//! * **Combinations**: the cartesian product, the first key varying slowest
//!   (keys in the order they are written); with `zip = true` the k-th values
//!   of every list together.
//! * **Resolved scene**: the base scene's text with each varied value's text
//!   replaced by the sweep's literal, so comments and layout stay; relative
//!   file references (`mesh = ...`, `recording.file`) become absolute, so the
//!   resolved file runs from any folder.
//! * **Refused**, naming the sweep file, the line and the key: a key the
//!   base scene does not set (a sweep only varies what the base scene
//!   writes), a value of another type than the base scene's (an integer may
//!   stand for a float), an empty list, a value that is not a list, a section
//!   or array of tables as the varied value, a key inside another varied
//!   key, lists of different lengths with `zip`, a missing or unparsable base
//!   file. Whether each combination is a valid scene is the scene checks'
//!   business ([`super::Scene`]), run by run.

use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// A sweep file that cannot be expanded.
#[derive(Debug, Error)]
pub enum SweepError {
    // not `source`: the message holds the reason, and an error chain would repeat it
    #[error("{file}: cannot read: {reason}")]
    Read { file: String, reason: std::io::Error },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}:{line}: `{key}`: {what}")]
    At {
        file: String,
        line: usize,
        key: String,
        what: String,
    },
}

/// One value of a varied key, as the sweep file writes it.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepValue {
    Str(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    /// Arrays, inline tables, dates: the TOML literal.
    Literal(String),
}

impl fmt::Display for SweepValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepValue::Str(s) | SweepValue::Literal(s) => f.write_str(s),
            SweepValue::Int(i) => write!(f, "{i}"),
            SweepValue::Float(x) => write!(f, "{x:?}"),
            SweepValue::Bool(b) => write!(f, "{b}"),
        }
    }
}

/// Most runs one sweep expands to.
pub const MAX_RUNS: usize = 10_000;

/// One combination: the value of every varied key and the resolved scene text.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRun {
    /// In the order of [`Sweep::keys`].
    pub values: Vec<SweepValue>,
    /// The base scene with these values, a complete scene file.
    pub text: String,
}

/// An expanded sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// The base scene file.
    pub base: PathBuf,
    /// The varied keys, in the order written.
    pub keys: Vec<String>,
    pub runs: Vec<SweepRun>,
}

/// A varied key: its name, line, and values (value, literal text).
struct Varied {
    key: String,
    line: usize,
    values: Vec<(SweepValue, String)>,
}

impl Sweep {
    /// Read and expand the sweep file at `path`.
    ///
    /// # Errors
    /// [`SweepError`] naming the file, line and key.
    pub fn read(path: &Path) -> Result<Self, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|reason| SweepError::Read {
            file: path.display().to_string(),
            reason,
        })?;
        Self::parse(&text, path)
    }

    /// Expand sweep text (`path` names it and anchors the base scene).
    ///
    /// # Errors
    /// [`SweepError`] naming the file, line and key.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SweepError> {
        let file = path.display().to_string();
        let at = |span: std::ops::Range<usize>, key: &str, what: String| SweepError::At {
            file: file.clone(),
            line: line_of(text, span.start),
            key: key.to_string(),
            what,
        };
        let doc = DeTable::parse(text).map_err(|e| SweepError::Parse {
            file: file.clone(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let doc = doc.get_ref();
        let mut scene = None;
        let mut zip = false;
        let mut vary = None;
        for (k, v) in doc.iter() {
            match k.get_ref().as_ref() {
                "scene" => match v.get_ref().as_str() {
                    Some(s) => scene = Some((s.to_string(), v.span())),
                    None => return Err(at(v.span(), "scene", "must be a string: the base scene file".into())),
                },
                "zip" => match v.get_ref().as_bool() {
                    Some(b) => zip = b,
                    None => return Err(at(v.span(), "zip", "must be true or false".into())),
                },
                "vary" => match v.get_ref().as_table() {
                    Some(t) => vary = Some((t, k.span())),
                    None => return Err(at(v.span(), "vary", "must be a table of key = [values]".into())),
                },
                other => {
                    return Err(at(
                        k.span(),
                        other,
                        "unknown key; a sweep file has `scene`, `zip` and `[vary]`".into(),
                    ))
                }
            }
        }
        let Some((scene, scene_span)) = scene else {
            return Err(SweepError::Parse {
                file,
                message: "missing `scene = \"base.toml\"` (the base scene file, relative to the sweep file)".into(),
            });
        };
        let Some((vary, vary_span)) = vary else {
            return Err(SweepError::Parse {
                file,
                message: "missing `[vary]` (dotted scene keys with lists of values)".into(),
            });
        };
        let base = {
            let p = Path::new(&scene);
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                path.parent().unwrap_or(Path::new(".")).join(p)
            }
        };
        let base_text = std::fs::read_to_string(&base).map_err(|e| {
            at(
                scene_span.clone(),
                "scene",
                format!("cannot read the base scene {}: {e}", base.display()),
            )
        })?;
        let base_doc = DeTable::parse(&base_text).map_err(|e| {
            at(
                scene_span.clone(),
                "scene",
                format!(
                    "the base scene {} is not valid TOML: {}",
                    base.display(),
                    e.to_string().trim_end()
                ),
            )
        })?;
        let base_root = DeValue::Table(base_doc.get_ref().clone());
        // the varied keys, flattened ("a.b" = [..] or a.b = [..]), in the order written
        let mut leaves: Vec<(String, &Spanned<DeString>, &Spanned<DeValue>)> = Vec::new();
        flatten(vary, "", &mut leaves);
        leaves.sort_by_key(|(_, k, _)| k.span().start);
        if leaves.is_empty() {
            return Err(at(
                vary_span,
                "vary",
                "lists no keys; give at least one `\"key\" = [values]`".into(),
            ));
        }
        let mut varied: Vec<Varied> = Vec::new();
        let mut spans: Vec<(std::ops::Range<usize>, String)> = Vec::new();
        for (key, k, v) in &leaves {
            let here = |what: String| at(k.span(), key, what);
            let Some(list) = v.get_ref().as_array() else {
                return Err(here(format!(
                    "must be a list of values, e.g. [1.0, 2.0]; found {}",
                    article(v.get_ref().type_str())
                )));
            };
            let list: &[Spanned<DeValue>] = list.as_ref();
            if list.is_empty() {
                return Err(here("the list of values is empty; give at least one value".into()));
            }
            let target = lookup(&base_root, key).map_err(|missing| {
                here(format!(
                    "the base scene {} does not set `{missing}`; a sweep varies keys the base scene writes \
                     (set it there first)",
                    base.display()
                ))
            })?;
            let t = target.get_ref();
            let target_text = &base_text[target.span()];
            if (t.is_table() && !target_text.trim_start().starts_with('{'))
                || t.as_array().is_some_and(|a| {
                    let a: &[Spanned<DeValue>] = a.as_ref();
                    !a.is_empty() && a.iter().all(|e| e.get_ref().is_table())
                })
            {
                return Err(here(format!(
                    "is a section or a list of sections in {}; vary the keys inside it instead",
                    base.display()
                )));
            }
            let mut values = Vec::new();
            for item in list {
                let iv = item.get_ref();
                let fits = iv.same_type(t) || (iv.is_integer() && t.is_float());
                if !fits {
                    return Err(at(
                        item.span(),
                        key,
                        format!(
                            "value {} is {} but the base scene has {} there ({})",
                            &text[item.span()],
                            article(iv.type_str()),
                            article(t.type_str()),
                            target_text.trim()
                        ),
                    ));
                }
                values.push((value_of(iv, &text[item.span()]), text[item.span()].to_string()));
            }
            if let Some((_, other)) = spans
                .iter()
                .find(|(s, _)| s.start < target.span().end && target.span().start < s.end)
            {
                return Err(here(format!(
                    "overlaps the varied key `{other}`; vary one or the other"
                )));
            }
            spans.push((target.span(), key.clone()));
            varied.push(Varied {
                key: key.clone(),
                line: line_of(text, k.span().start),
                values,
            });
        }
        let combos = if zip {
            let n = varied[0].values.len();
            if let Some(v) = varied.iter().find(|v| v.values.len() != n) {
                return Err(SweepError::At {
                    file,
                    line: v.line,
                    key: v.key.clone(),
                    what: format!(
                        "has {} values but `{}` has {n}; with `zip = true` every list needs the same length",
                        v.values.len(),
                        varied[0].key
                    ),
                });
            }
            (0..n).map(|i| vec![i; varied.len()]).collect::<Vec<_>>()
        } else {
            let count = varied.iter().try_fold(1usize, |p, v| p.checked_mul(v.values.len()));
            if count.is_none_or(|c| c > MAX_RUNS) {
                return Err(SweepError::At {
                    file,
                    line: varied[0].line,
                    key: varied[0].key.clone(),
                    what: format!(
                        "the lists of [vary] ({}) give {} combinations; a sweep runs at most {MAX_RUNS}: \
                         vary fewer keys or give shorter lists (or `zip = true` to pair them)",
                        varied
                            .iter()
                            .map(|v| v.values.len().to_string())
                            .collect::<Vec<_>>()
                            .join(" × "),
                        count.map_or("more than 2^64".to_string(), |c| c.to_string())
                    ),
                });
            }
            let mut all: Vec<Vec<usize>> = vec![Vec::new()];
            for v in &varied {
                all = all
                    .into_iter()
                    .flat_map(|c| {
                        (0..v.values.len()).map(move |i| {
                            let mut c = c.clone();
                            c.push(i);
                            c
                        })
                    })
                    .collect();
            }
            all
        };
        let anchor = base.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut runs = Vec::with_capacity(combos.len());
        for c in combos {
            let mut edits: Vec<(std::ops::Range<usize>, String)> = spans
                .iter()
                .zip(&varied)
                .zip(&c)
                .map(|(((s, _), v), &i)| (s.clone(), v.values[i].1.clone()))
                .collect();
            let resolved = splice(&base_text, &mut edits);
            let resolved = anchor_files(&resolved, &anchor).map_err(|e| {
                at(
                    scene_span.clone(),
                    "scene",
                    format!("a combination is not valid TOML: {e}"),
                )
            })?;
            runs.push(SweepRun {
                values: varied.iter().zip(&c).map(|(v, &i)| v.values[i].0.clone()).collect(),
                text: resolved,
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            base,
            keys: varied.into_iter().map(|v| v.key).collect(),
            runs,
        })
    }
}

type DeString<'i> = std::borrow::Cow<'i, str>;

/// Line (1-based) of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    1 + text[..offset.min(text.len())].matches('\n').count()
}

/// The leaves of `[vary]`: nested tables become dotted keys.
fn flatten<'a, 'i>(
    t: &'a DeTable<'i>,
    prefix: &str,
    out: &mut Vec<(String, &'a Spanned<DeString<'i>>, &'a Spanned<DeValue<'i>>)>,
) {
    for (k, v) in t.iter() {
        let key = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        match v.get_ref() {
            DeValue::Table(inner) if !inner.is_empty() => flatten(inner, &key, out),
            _ => out.push((key, k, v)),
        }
    }
}

/// The value at dotted `key` (numbers index arrays), or the longest prefix that is missing.
fn lookup<'a, 'i>(root: &'a DeValue<'i>, key: &str) -> Result<&'a Spanned<DeValue<'i>>, String> {
    let mut cur: Option<&Spanned<DeValue<'i>>> = None;
    let mut path = String::new();
    for seg in key.split('.') {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(seg);
        let here = cur.map_or(root, |c| c.get_ref());
        let next = match here {
            DeValue::Array(_) => seg.parse::<usize>().ok().and_then(|i| here.get(i)),
            DeValue::Table(_) => here.get(seg),
            _ => None,
        };
        cur = Some(next.ok_or(path.clone())?);
    }
    cur.ok_or_else(|| key.to_string())
}

fn value_of(v: &DeValue<'_>, literal: &str) -> SweepValue {
    match v {
        DeValue::String(s) => SweepValue::Str(s.to_string()),
        DeValue::Integer(_) => literal
            .replace('_', "")
            .parse()
            .map_or(SweepValue::Literal(literal.to_string()), SweepValue::Int),
        DeValue::Float(_) => literal
            .replace('_', "")
            .parse()
            .map_or(SweepValue::Literal(literal.to_string()), SweepValue::Float),
        DeValue::Boolean(b) => SweepValue::Bool(*b),
        _ => SweepValue::Literal(literal.to_string()),
    }
}

/// `text` with each span replaced by its text (spans disjoint).
fn splice(text: &str, edits: &mut [(std::ops::Range<usize>, String)]) -> String {
    edits.sort_by_key(|(s, _)| s.start);
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for (s, new) in edits.iter() {
        out.push_str(&text[at..s.start]);
        out.push_str(new);
        at = s.end;
    }
    out.push_str(&text[at..]);
    out
}

/// The `recording.file` values of a scene's text that name no file, resolved against `dir`
/// (the scene file's folder), with the line of each: `(line, path)`. A batch checks them before
/// its first run, since its own runs write to their run folders, never to the path a scene reads.
pub fn missing_recordings(text: &str, dir: &Path) -> Vec<(usize, PathBuf)> {
    let Ok(doc) = DeTable::parse(text) else {
        return Vec::new(); // the scene's own parse reports it
    };
    let mut refs = Vec::new();
    collect_recordings(&DeValue::Table(doc.get_ref().clone()), false, &mut refs);
    refs.into_iter()
        .filter_map(|(at, file)| {
            let path = dir.join(file); // an absolute `file` stays as it is
            let line = 1 + text[..at].matches('\n').count();
            (!path.exists()).then_some((line, path))
        })
        .collect()
}

/// `(byte offset, value)` of every `file` key inside a `recording` table.
fn collect_recordings(v: &DeValue<'_>, in_recording: bool, out: &mut Vec<(usize, String)>) {
    match v {
        DeValue::Table(t) => {
            for (k, val) in t.iter() {
                let name = k.get_ref().as_ref();
                match val.get_ref().as_str() {
                    Some(file) if in_recording && name == "file" => out.push((val.span().start, file.to_string())),
                    _ => collect_recordings(val.get_ref(), name == "recording", out),
                }
            }
        }
        DeValue::Array(a) => {
            let a: &[Spanned<DeValue>] = a.as_ref();
            for e in a {
                collect_recordings(e.get_ref(), false, out);
            }
        }
        _ => {}
    }
}

/// Relative `mesh = "..."` and `recording.file` values made absolute against `dir`.
fn anchor_files(text: &str, dir: &Path) -> Result<String, String> {
    let doc = DeTable::parse(text).map_err(|e| e.to_string().trim_end().to_string())?;
    let mut edits = Vec::new();
    collect_files(&DeValue::Table(doc.get_ref().clone()), false, dir, &mut edits);
    Ok(splice(text, &mut edits))
}

fn collect_files(v: &DeValue<'_>, in_recording: bool, dir: &Path, out: &mut Vec<(std::ops::Range<usize>, String)>) {
    match v {
        DeValue::Table(t) => {
            for (k, val) in t.iter() {
                let name = k.get_ref().as_ref();
                let is_file = name == "mesh" || (in_recording && name == "file");
                match val.get_ref().as_str() {
                    Some(s) if is_file && !Path::new(s).is_absolute() => {
                        let abs = dir.join(s);
                        let abs = abs.canonicalize().unwrap_or(abs);
                        out.push((val.span(), quote(&abs.display().to_string())));
                    }
                    _ => collect_files(val.get_ref(), name == "recording", dir, out),
                }
            }
        }
        DeValue::Array(a) => {
            let a: &[Spanned<DeValue>] = a.as_ref();
            for e in a {
                collect_files(e.get_ref(), false, dir, out);
            }
        }
        _ => {}
    }
}

/// "a string", "an integer".
fn article(kind: &str) -> String {
    if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        format!("an {kind}")
    } else {
        format!("a {kind}")
    }
}

/// A TOML basic string.
fn quote(s: &str) -> String {
    let mut q = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            c if (c as u32) < 0x20 => q.push_str(&format!("\\u{:04X}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}
