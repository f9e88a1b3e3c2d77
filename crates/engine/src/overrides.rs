//! Scene overrides from the command line: `--set numerics.spacing_m=0.00365` replaces one value
//! of a scene, found by its path, so that a user sweeps a parameter without copying scenes.
//!
//! An override edits the scene's RON *text*: the value at the path is replaced by the
//! override's text (a field the file leaves at its default is added), and the result is parsed
//! and validated as a file is, with the same errors, which then name the override. Editing the
//! text rather than a parsed tree keeps every rule of the format (unknown fields refused, enum
//! variants, defaults) in one place, the scene's own parser, and the text is what a run stores
//! in its checkpoints, so that a resumed run is the overridden one.
//!
//! A path is field names joined by `.`, with `[k]` for the `k`-th entry of a list (from 0):
//! `end_time_s`, `numerics.spacing_m`, `fluid[0].max_m`, `tank.slope.angle_deg` (through a
//! `Some(...)`). The value is RON: `0.5`, `(0.2, 0.3)`, `PerLevel`, `Some(2)`.

/// One override: the path and the value's RON text.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// Field path, e.g. `numerics.spacing_m`.
    pub path: String,
    /// The new value as RON text.
    pub value: String,
}

impl Override {
    /// Parses `PATH=VALUE`.
    pub fn parse(arg: &str) -> Result<Self, String> {
        let (path, value) = arg.split_once('=').ok_or_else(|| format!("--set takes PATH=VALUE, e.g. numerics.spacing_m=0.00365 (got {arg:?})"))?;
        let (path, value) = (path.trim(), value.trim());
        if path.is_empty() || value.is_empty() {
            return Err(format!("--set takes PATH=VALUE with both parts (got {arg:?})"));
        }
        segments(path)?;
        Ok(Self { path: path.to_string(), value: value.to_string() })
    }
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.path, self.value)
    }
}

/// A step of a path: a field, or an entry of a list.
#[derive(Debug, PartialEq)]
enum Segment<'a> {
    Field(&'a str),
    Index(usize),
}

fn segments(path: &str) -> Result<Vec<Segment<'_>>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("--set {path}: {part:?} is not a field name"));
        }
        out.push(Segment::Field(name));
        while !rest.is_empty() {
            let close = rest.find(']').filter(|_| rest.starts_with('[')).ok_or_else(|| format!("--set {path}: bad index in {part:?}"))?;
            let k = rest[1..close].parse().map_err(|_| format!("--set {path}: bad index in {part:?}"))?;
            out.push(Segment::Index(k));
            rest = &rest[close + 1..];
        }
    }
    Ok(out)
}

/// Applies `o` to the RON `text` of a scene: the text with the value at `o.path` replaced (or
/// the field added, if the file leaves it at its default). Only finds the place; whether the
/// result is a valid scene is for the scene's parser to say.
pub fn apply(text: &str, o: &Override) -> Result<String, String> {
    let segs = segments(&o.path)?;
    let b = text.as_bytes();
    let fail = |what: String| format!("--set {}: {what}", o.path);
    let mut at = skip_ws(b, 0);
    for (k, seg) in segs.iter().enumerate() {
        let last = k + 1 == segs.len();
        let shown = || path_prefix(&segs[..=k]);
        // Into the value: past a struct's name (`Scene(`) or an option's `Some(`.
        at = open_of(b, at).ok_or_else(|| fail(format!("{} is not a struct or list in the scene", path_prefix(&segs[..k]))))?;
        match *seg {
            Segment::Field(name) => {
                if b[at] != b'(' {
                    return Err(fail(format!("{} is a list: give an index, e.g. {}[0]", path_prefix(&segs[..k]), path_prefix(&segs[..k]))));
                }
                match find_field(b, at, name) {
                    Some((start, end)) if last => return Ok(format!("{}{}{}", &text[..start], o.value, &text[end..])),
                    Some((start, _)) => at = start,
                    // Not in the file: added (the parser refuses a name the scene does not have).
                    None if last => return Ok(format!("{}{}: {}, {}", &text[..=at], name, o.value, &text[at + 1..])),
                    None => return Err(fail(format!("{} is not in the scene file (set its fields once it is there)", shown()))),
                }
            }
            Segment::Index(i) => {
                if b[at] != b'[' {
                    return Err(fail(format!("{} is not a list", path_prefix(&segs[..k]))));
                }
                let (start, end) = list_entry(b, at, i).ok_or_else(|| fail(format!("{} has no entry {i}", path_prefix(&segs[..k]))))?;
                if last {
                    return Ok(format!("{}{}{}", &text[..start], o.value, &text[end..]));
                }
                at = start;
            }
        }
    }
    Err(fail("empty path".into()))
}

fn path_prefix(segs: &[Segment<'_>]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Segment::Field(n) if s.is_empty() => s.push_str(n),
            Segment::Field(n) => {
                s.push('.');
                s.push_str(n);
            }
            Segment::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    if s.is_empty() { "the scene".into() } else { s }
}

/// Skips white space and comments (`//` to the end of the line, nested `/* */`).
fn skip_ws(b: &[u8], mut i: usize) -> usize {
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else {
            return i;
        }
    }
}

fn is_word(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'.' | b'+' | b'-')
}

/// The end of the value that starts at `i` (white space skipped before it).
fn skip_value(b: &[u8], i: usize) -> Option<usize> {
    let i = skip_ws(b, i);
    match *b.get(i)? {
        // A string or a char, to its closing quote (escapes skipped).
        quote @ (b'"' | b'\'') => {
            let mut k = i + 1;
            while k < b.len() && b[k] != quote {
                k += if b[k] == b'\\' { 2 } else { 1 };
            }
            (k < b.len()).then_some(k + 1)
        }
        b'(' | b'[' | b'{' => {
            let close = match b[i] {
                b'(' => b')',
                b'[' => b']',
                _ => b'}',
            };
            let mut k = skip_ws(b, i + 1);
            while *b.get(k)? != close {
                // An entry, a `name:` or `key:` before it, and the comma after it.
                k = skip_value(b, k)?;
                k = skip_ws(b, k);
                if matches!(b.get(k), Some(b':') | Some(b',')) {
                    k = skip_ws(b, k + 1);
                }
            }
            Some(k + 1)
        }
        c if is_word(c) => {
            let mut k = i;
            while k < b.len() && is_word(b[k]) {
                k += 1;
            }
            // A named struct, an enum variant with data, `Some(...)`.
            let after = skip_ws(b, k);
            if b.get(after) == Some(&b'(') { skip_value(b, after) } else { Some(k) }
        }
        _ => None,
    }
}

/// The opening bracket of the value at `i`: `(` or `[`, past a name (`Scene(`, `Some(`).
fn open_of(b: &[u8], i: usize) -> Option<usize> {
    let i = skip_ws(b, i);
    match *b.get(i)? {
        b'(' | b'[' => Some(i),
        c if c.is_ascii_alphabetic() => {
            let mut end = i;
            while end < b.len() && (b[end].is_ascii_alphanumeric() || b[end] == b'_') {
                end += 1;
            }
            let k = skip_ws(b, end);
            let inner = (b.get(k) == Some(&b'(')).then_some(k)?;
            // `Some(x)`: into x, if x is itself a struct or a list.
            if &b[i..end] == b"Some" { open_of(b, inner + 1).or(Some(inner)) } else { Some(inner) }
        }
        _ => None,
    }
}

/// The span of field `name`'s value in the struct whose `(` is at `open`.
fn find_field(b: &[u8], open: usize, name: &str) -> Option<(usize, usize)> {
    let mut k = skip_ws(b, open + 1);
    while *b.get(k)? != b')' {
        let key_end = {
            let mut e = k;
            while e < b.len() && (b[e].is_ascii_alphanumeric() || b[e] == b'_') {
                e += 1;
            }
            e
        };
        let colon = skip_ws(b, key_end);
        if key_end == k || b.get(colon) != Some(&b':') {
            // A tuple, not a struct with named fields.
            return None;
        }
        let start = skip_ws(b, colon + 1);
        let end = skip_value(b, start)?;
        if &b[k..key_end] == name.as_bytes() {
            return Some((start, end));
        }
        k = skip_ws(b, end);
        if b.get(k) == Some(&b',') {
            k = skip_ws(b, k + 1);
        }
    }
    None
}

/// The span of entry `index` of the list whose `[` is at `open`.
fn list_entry(b: &[u8], open: usize, index: usize) -> Option<(usize, usize)> {
    let mut k = skip_ws(b, open + 1);
    let mut n = 0;
    while *b.get(k)? != b']' {
        let end = skip_value(b, k)?;
        if n == index {
            return Some((k, end));
        }
        n += 1;
        k = skip_ws(b, end);
        if b.get(k) == Some(&b',') {
            k = skip_ws(b, k + 1);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"// a scene
Scene(
    name: "t", /* a (nested /* comment */ ) */
    numerics: (spacing_m: 0.01, kernel_ratio: 3.1),
    tank: (width_m: 1.0, slope: Some((angle_deg: 15.0, toe_x_m: 2.0))),
    fluid: [(min_m: (0.0, 0.0), max_m: (0.5, 0.5)), (min_m: (0.5, 0.0), max_m: (1.0, 0.2), level: 1)],
    probes: [Front(name: "front"), Pressure(name: "p", at_m: (0.1, "x)")) ],
)"#;

    fn set(path: &str, value: &str) -> Result<String, String> {
        apply(TEXT, &Override { path: path.into(), value: value.into() })
    }

    #[test]
    fn replaces_the_value_at_a_path() {
        assert!(set("numerics.spacing_m", "0.005").unwrap().contains("(spacing_m: 0.005, kernel_ratio: 3.1)"));
        assert!(set("name", "\"u\"").unwrap().contains("name: \"u\", /*"));
        assert!(set("tank.slope.angle_deg", "20.0").unwrap().contains("Some((angle_deg: 20.0, toe_x_m"));
        assert!(set("fluid[1].max_m", "(1.0, 0.3)").unwrap().contains("max_m: (1.0, 0.3), level: 1"));
        assert!(
            set("fluid[0]", "(min_m: (0.0, 0.0), max_m: (0.1, 0.1))")
                .unwrap()
                .contains("fluid: [(min_m: (0.0, 0.0), max_m: (0.1, 0.1)), (min_m: (0.5")
        );
        assert!(set("probes[1].at_m", "(0.2, 0.0)").unwrap().contains("Pressure(name: \"p\", at_m: (0.2, 0.0))"));
        // A field the file leaves at its default is added.
        assert!(set("numerics.time_stepping", "PerLevel").unwrap().contains("numerics: (time_stepping: PerLevel, spacing_m: 0.01"));
        assert!(set("end_time_s", "0.5").unwrap().contains("Scene(end_time_s: 0.5, \n"));
    }

    #[test]
    fn bad_paths_say_what_is_wrong() {
        for (path, says) in [
            ("fluid[2].max_m", "fluid has no entry 2"),
            ("fluid.max_m", "fluid is a list"),
            ("numerics.spacing_m.x", "numerics.spacing_m is not a struct"),
            ("nothere.x", "nothere is not in the scene file"),
            ("numerics[0]", "numerics is not a list"),
        ] {
            let e = set(path, "1").unwrap_err();
            assert!(e.starts_with(&format!("--set {path}: ")) && e.contains(says), "{path}: {e}");
        }
        for arg in ["numerics.spacing_m", "=1", "a..b=1", "a[x]=1", "a[1=1"] {
            assert!(Override::parse(arg).is_err(), "{arg}");
        }
        assert_eq!(Override::parse(" a.b[2] = (1, 2) ").unwrap(), Override { path: "a.b[2]".into(), value: "(1, 2)".into() });
    }
}
