//! serde's messages in words: "invalid type: null, expected f64 at line 1 column 136"
//! becomes "must be a number, not null". Field paths are given separately, so positions in
//! the text are dropped.

/// A serde message for a person.
pub fn plain(message: &str) -> String {
    let message = strip_position(message);
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        if let Some((got, expected)) = rest.split_once(", expected ") {
            return format!("must be {}, not {}", kind(expected), found(got));
        }
    }
    if let Some(rest) = message.strip_prefix("invalid value: ") {
        if let Some((got, expected)) = rest.split_once(", expected ") {
            return format!("must be {}, not {}", kind(expected), found(got));
        }
    }
    if let Some(name) = message.strip_prefix("missing field ") {
        return format!("{name} is required");
    }
    if let Some(rest) = message.strip_prefix("unknown variant ") {
        return format!("unknown value {}", rest.replace(", expected", "; expected"));
    }
    if let Some(rest) = message.strip_prefix("unknown field ") {
        return format!("unknown field {}", rest.replace(", expected", "; expected"));
    }
    message.to_string()
}

/// serde_json appends " at line L column C".
fn strip_position(message: &str) -> &str {
    match message.rfind(" at line ") {
        Some(i) if message[i..].contains(" column ") => &message[..i],
        _ => message,
    }
}

fn kind(expected: &str) -> String {
    match expected {
        "f64" | "f32" => "a number".into(),
        "u64" | "u32" | "u16" | "u8" | "usize" | "i64" | "i32" => "a whole number".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" | "string" => "a text string".into(),
        "a sequence" => "a list".into(),
        "an array of length 2" => "a list of 2 numbers".into(),
        "an array of length 3" => "a list of 3 numbers".into(),
        e if e.starts_with("struct ") || e == "a map" => "an object".into(),
        e if e.starts_with("internally tagged enum") || e.starts_with("enum") => "an object with a `kind`".into(),
        e => e.into(),
    }
}

fn found(got: &str) -> String {
    let got = got.trim();
    if got == "null" {
        return "null".into();
    }
    for (prefix, what) in [
        ("string ", "a text string"),
        ("integer ", "a number"),
        ("floating point ", "a number"),
        ("boolean ", "true or false"),
        ("sequence", "a list"),
        ("map", "an object"),
    ] {
        if let Some(rest) = got.strip_prefix(prefix) {
            let shown = rest.trim_matches('`').trim_matches('"');
            return if shown.is_empty() || what == "a list" || what == "an object" {
                what.into()
            } else {
                format!("{what} ({shown})")
            };
        }
    }
    got.into()
}

#[cfg(test)]
mod tests {
    use super::plain;

    #[test]
    fn serde_messages_become_words() {
        assert_eq!(plain("invalid type: null, expected f64 at line 1 column 136"), "must be a number, not null");
        assert_eq!(
            plain("invalid type: string \"12\", expected u64"),
            "must be a whole number, not a text string (12)"
        );
        assert_eq!(plain("invalid type: map, expected a sequence"), "must be a list, not an object");
        assert_eq!(plain("missing field `axes` at line 1 column 20"), "`axes` is required");
        assert_eq!(
            plain("unknown field `colour`, expected one of `a`, `b`"),
            "unknown field `colour`; expected one of `a`, `b`"
        );
        assert_eq!(
            plain("expected a whole non-negative number, got 1.5"),
            "expected a whole non-negative number, got 1.5"
        );
    }
}
