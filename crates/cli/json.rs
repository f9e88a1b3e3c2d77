//! A minimal JSON object writer for summary.json (flat keys, numbers, strings, one level of
//! nesting), so that the program needs no JSON library.

use std::fmt::Write;

/// A JSON value.
pub enum Value {
    Int(u64),
    Num(f64),
    Str(String),
    Obj(Vec<(String, Value)>),
    Arr(Vec<Value>),
}

fn escape(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn write_value(v: &Value, indent: usize, out: &mut String) {
    match v {
        Value::Int(i) => {
            let _ = write!(out, "{i}");
        }
        // JSON has no NaN or infinity: those become null.
        Value::Num(x) if x.is_finite() => {
            let _ = write!(out, "{x:?}");
        }
        Value::Num(_) => out.push_str("null"),
        Value::Str(s) => escape(s, out),
        Value::Obj(fields) => {
            out.push_str("{\n");
            for (k, (key, val)) in fields.iter().enumerate() {
                out.push_str(&"  ".repeat(indent + 1));
                escape(key, out);
                out.push_str(": ");
                write_value(val, indent + 1, out);
                if k + 1 < fields.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            out.push_str(&"  ".repeat(indent));
            out.push('}');
        }
        Value::Arr(items) => {
            out.push('[');
            for (k, val) in items.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                write_value(val, indent + 1, out);
            }
            out.push(']');
        }
    }
}

/// The text of an object.
pub fn to_string(v: &Value) -> String {
    let mut s = String::new();
    write_value(v, 0, &mut s);
    s.push('\n');
    s
}
