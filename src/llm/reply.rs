//! Lenient reading of chat-completions replies, whatever the server: the content may be a string
//! or an array of text parts, `finish_reason` may be empty or missing, `usage` may be absent or
//! name its fields differently; and the JSON object inside the content may come bare, in a
//! fenced code block, or after some prose.

use serde_json::Value;

/// What a reply carried.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChatReply {
    /// The assistant's text.
    pub content: String,
    /// Prompt tokens, if reported.
    pub prompt_tokens: u64,
    /// Completion tokens, if reported.
    pub completion_tokens: u64,
    /// Finish reason, if any (may be empty).
    pub finish_reason: Option<String>,
}

/// Reads a reply body.
///
/// # Errors
/// What is missing: no choices, no content.
pub fn parse_reply(body: &Value) -> Result<ChatReply, String> {
    let choice = body
        .get("choices")
        .and_then(Value::as_array)
        .and_then(|c| c.first())
        .ok_or_else(|| format!("no choices in the reply: {}", preview(body)))?;
    let message = choice.get("message").unwrap_or(&Value::Null);
    let content = match message.get("content").or_else(|| choice.get("text")) {
        Some(Value::String(s)) => s.clone(),
        Some(Value::Array(parts)) => parts
            .iter()
            .filter_map(|p| match p {
                Value::String(s) => Some(s.as_str()),
                other => other.get("text").and_then(Value::as_str),
            })
            .collect::<Vec<_>>()
            .join(""),
        _ => String::new(),
    };
    if content.trim().is_empty() {
        return Err(format!("the reply has no content: {}", preview(body)));
    }
    let usage = body.get("usage").unwrap_or(&Value::Null);
    let count = |keys: &[&str]| {
        keys.iter()
            .find_map(|k| usage.get(*k).and_then(Value::as_u64))
            .unwrap_or(0)
    };
    Ok(ChatReply {
        content,
        prompt_tokens: count(&["prompt_tokens", "input_tokens"]),
        completion_tokens: count(&["completion_tokens", "output_tokens"]),
        finish_reason: choice
            .get("finish_reason")
            .and_then(Value::as_str)
            .map(str::to_owned),
    })
}

/// The JSON object in a reply's text: the whole text, else a fenced block, else the first
/// balanced `{…}`.
///
/// # Errors
/// Why none parses.
pub fn extract_json(text: &str) -> Result<Value, String> {
    let trimmed = text.trim();
    if let Ok(v) = serde_json::from_str::<Value>(trimmed)
        && v.is_object()
    {
        return Ok(v);
    }
    let mut rest = trimmed;
    while let Some(start) = rest.find("```") {
        let after = &rest[start + 3..];
        let body_start = after.find('\n').map_or(0, |i| i + 1);
        let Some(end) = after[body_start..].find("```") else {
            break;
        };
        let block = after[body_start..body_start + end].trim();
        if let Ok(v) = serde_json::from_str::<Value>(block)
            && v.is_object()
        {
            return Ok(v);
        }
        rest = &after[body_start + end + 3..];
    }
    if let Some(obj) = first_balanced_object(trimmed)
        && let Ok(v) = serde_json::from_str::<Value>(obj)
    {
        return Ok(v);
    }
    Err(format!(
        "no JSON object in the reply: {}",
        preview_str(trimmed)
    ))
}

/// The first `{…}` with balanced braces, strings respected.
fn first_balanced_object(text: &str) -> Option<&str> {
    let start = text.find('{')?;
    let (mut depth, mut in_string, mut escaped) = (0usize, false, false);
    for (i, ch) in text[start..].char_indices() {
        if in_string {
            match ch {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ => {}
            }
            continue;
        }
        match ch {
            '"' => in_string = true,
            '{' => depth += 1,
            '}' => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return Some(&text[start..start + i + 1]);
                }
            }
            _ => {}
        }
    }
    None
}

fn preview(v: &Value) -> String {
    preview_str(&v.to_string())
}

/// The first 200 characters of a text, for error messages.
pub fn preview_str(s: &str) -> String {
    let mut out: String = s.chars().take(200).collect();
    if s.chars().count() > 200 {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn string_and_part_contents_and_missing_usage_parse() {
        let a = parse_reply(&json!({
            "choices": [{"message": {"content": "{\"a\": 1}"}, "finish_reason": ""}]
        }))
        .unwrap();
        assert_eq!(a.content, "{\"a\": 1}");
        assert_eq!(a.finish_reason.as_deref(), Some(""));
        assert_eq!(a.prompt_tokens, 0);
        let b = parse_reply(&json!({
            "choices": [{"message": {"content": [{"type": "text", "text": "{\"a\""}, {"type": "text", "text": ": 2}"}]}}],
            "usage": {"input_tokens": 7, "output_tokens": 3}
        }))
        .unwrap();
        assert_eq!(b.content, "{\"a\": 2}");
        assert_eq!((b.prompt_tokens, b.completion_tokens), (7, 3));
        assert!(parse_reply(&json!({"choices": []})).is_err());
        assert!(parse_reply(&json!({"choices": [{"message": {"content": null}}]})).is_err());
    }

    #[test]
    fn json_is_found_bare_fenced_or_in_prose() {
        assert_eq!(extract_json("{\"x\": 1}").unwrap(), json!({"x": 1}));
        assert_eq!(
            extract_json("Here:\n```json\n{\"x\": 2}\n```\nDone.").unwrap(),
            json!({"x": 2})
        );
        assert_eq!(
            extract_json("Sure! {\"x\": {\"y\": \"}\"}} hope that helps").unwrap(),
            json!({"x": {"y": "}"}})
        );
        assert!(extract_json("{\"x\": 1, \"y\": [1, 2").is_err());
        assert!(extract_json("no json here").is_err());
    }
}
