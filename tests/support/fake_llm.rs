//! A scripted OpenAI-compatible server for the tests: a thread on 127.0.0.1 that records every
//! request and answers from a script — a status with a body and headers, a stall, or the rules
//! reasoner's answer to the request it finds in the prompt, wrapped in the reply shape of OpenAI,
//! Gemini's compatibility layer, vLLM or Ollama.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use rco::rco::hazard_inference::HazardInferenceRequest;
use rco::rco::reasoner::{Reasoner, SafetyConstraintRequest};
use rco::rco::rules::RulesReasoner;
use rco::rco::short_term_motion_planner::MotionPlanRequest;
use serde_json::{Value, json};

/// A reply shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// OpenAI: id, object, created, usage, finish_reason "stop".
    OpenAi,
    /// Gemini's compatibility layer: no id, an empty finish_reason, content as text parts.
    Gemini,
    /// vLLM: extra fields (reasoning_content, stop_reason, prompt_logprobs).
    Vllm,
    /// Ollama: a fenced JSON block in the content, system_fingerprint fp_ollama.
    Ollama,
}

/// What to answer.
pub enum Answer {
    /// Status, headers, body.
    Raw(u16, Vec<(String, String)>, String),
    /// Sleep, then answer like `Rules`.
    Stall(Duration, Shape),
    /// The rules reasoner's answer, in a shape.
    Rules(Shape),
    /// This content as the assistant's message, OpenAI shape.
    Content(String),
}

/// One recorded request.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// Request line path.
    pub path: String,
    /// Headers, lower-case names.
    pub headers: Vec<(String, String)>,
    /// Body.
    pub body: Value,
}

type Script = dyn Fn(usize, &Recorded) -> Answer + Send + Sync;

/// The server.
pub struct FakeLlm {
    /// `http://127.0.0.1:PORT/v1`.
    pub base_url: String,
    /// Every request so far.
    pub requests: Arc<Mutex<Vec<Recorded>>>,
    stop: Arc<AtomicBool>,
}

impl Drop for FakeLlm {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

impl FakeLlm {
    /// Starts a server answering by `script(request number, request)`.
    pub fn start(script: impl Fn(usize, &Recorded) -> Answer + Send + Sync + 'static) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
        listener.set_nonblocking(true).expect("nonblocking");
        let port = listener.local_addr().expect("addr").port();
        let requests: Arc<Mutex<Vec<Recorded>>> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let script: Arc<Script> = Arc::new(script);
        {
            let requests = requests.clone();
            let stop = stop.clone();
            std::thread::spawn(move || {
                while !stop.load(Ordering::SeqCst) {
                    match listener.accept() {
                        Ok((stream, _)) => {
                            let requests = requests.clone();
                            let script = script.clone();
                            std::thread::spawn(move || serve(stream, &requests, &*script));
                        }
                        Err(_) => std::thread::sleep(Duration::from_millis(5)),
                    }
                }
            });
        }
        Self {
            base_url: format!("http://127.0.0.1:{port}/v1"),
            requests,
            stop,
        }
    }

    /// The recorded requests.
    pub fn recorded(&self) -> Vec<Recorded> {
        self.requests.lock().expect("lock").clone()
    }
}

fn serve(stream: TcpStream, requests: &Mutex<Vec<Recorded>>, script: &Script) {
    let _ = stream.set_nonblocking(false);
    let mut reader = BufReader::new(stream.try_clone().expect("clone"));
    let mut line = String::new();
    if reader.read_line(&mut line).is_err() {
        return;
    }
    let path = line.split_whitespace().nth(1).unwrap_or("").to_owned();
    let mut headers = Vec::new();
    let mut length = 0usize;
    loop {
        let mut h = String::new();
        if reader.read_line(&mut h).is_err() || h == "\r\n" || h.is_empty() {
            break;
        }
        if let Some((k, v)) = h.trim_end().split_once(':') {
            let (k, v) = (k.trim().to_ascii_lowercase(), v.trim().to_owned());
            if k == "content-length" {
                length = v.parse().unwrap_or(0);
            }
            headers.push((k, v));
        }
    }
    let mut body = vec![0u8; length];
    if reader.read_exact(&mut body).is_err() {
        return;
    }
    let rec = Recorded {
        path,
        headers,
        body: serde_json::from_slice(&body).unwrap_or(Value::Null),
    };
    let n = {
        let mut r = requests.lock().expect("lock");
        r.push(rec.clone());
        r.len() - 1
    };
    let (status, extra, text) = match script(n, &rec) {
        Answer::Raw(s, h, b) => (s, h, b),
        Answer::Stall(d, shape) => {
            std::thread::sleep(d);
            (200, vec![], wrap(shape, &rules_answer(&rec.body)))
        }
        Answer::Rules(shape) => (200, vec![], wrap(shape, &rules_answer(&rec.body))),
        Answer::Content(c) => (200, vec![], wrap_content(Shape::OpenAi, &c)),
    };
    let mut out = stream;
    let mut head = format!(
        "HTTP/1.1 {status} X\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n",
        text.len()
    );
    for (k, v) in extra {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    let _ = out.write_all(head.as_bytes());
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}

/// The user text of a request body.
pub fn user_text(body: &Value) -> String {
    let content = &body["messages"][1]["content"];
    match content {
        Value::String(s) => s.clone(),
        Value::Array(parts) => parts
            .iter()
            .filter_map(|p| p["text"].as_str())
            .collect::<Vec<_>>()
            .join("\n"),
        _ => String::new(),
    }
}

/// The request JSON in the prompt (the first fenced json block).
pub fn request_json(body: &Value) -> Value {
    let text = user_text(body);
    let start = text.find("```json\n").expect("a json block") + 8;
    let end = text[start..].find("\n```").expect("its end") + start;
    serde_json::from_str(&text[start..end]).expect("request JSON")
}

/// The rules reasoner's answer to the request in `body`, as JSON text.
pub fn rules_answer(body: &Value) -> String {
    let text = user_text(body);
    let request = request_json(body);
    let mut rules = RulesReasoner;
    let reply = if text.starts_with("Task: hazard_inference") {
        let r: HazardInferenceRequest = serde_json::from_value(request).expect("HI request");
        serde_json::to_value(rules.hazard_inference(&r).expect("rules"))
    } else if text.starts_with("Task: motion_planning") {
        let r: MotionPlanRequest = serde_json::from_value(request).expect("MP request");
        serde_json::to_value(rules.motion_planning(&r).expect("rules"))
    } else {
        let r: SafetyConstraintRequest = serde_json::from_value(request).expect("SC request");
        serde_json::to_value(rules.safety_constraints(&r).expect("rules"))
    };
    reply.expect("json").to_string()
}

/// A reply body of `shape` carrying JSON text `answer`.
pub fn wrap(shape: Shape, answer: &str) -> String {
    wrap_content(shape, answer)
}

/// A reply body of `shape` with `content` as the assistant's message.
pub fn wrap_content(shape: Shape, content: &str) -> String {
    let v = match shape {
        Shape::OpenAi => json!({
            "id": "chatcmpl-1", "object": "chat.completion", "created": 1, "model": "m",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": content, "refusal": null}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 100, "completion_tokens": 20, "total_tokens": 120}
        }),
        Shape::Gemini => json!({
            "object": "chat.completion", "created": 1, "model": "gemini-2.0-flash",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": [{"type": "text", "text": content}]}, "finish_reason": ""}],
            "usage": {"prompt_tokens": 90, "completion_tokens": 25}
        }),
        Shape::Vllm => json!({
            "id": "cmpl-9", "object": "chat.completion", "created": 1, "model": "qwen-lora",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": content, "reasoning_content": null, "tool_calls": []}, "logprobs": null, "finish_reason": "stop", "stop_reason": null}],
            "usage": {"prompt_tokens": 80, "total_tokens": 110, "completion_tokens": 30, "prompt_tokens_details": null},
            "prompt_logprobs": null
        }),
        Shape::Ollama => json!({
            "id": "chatcmpl-7", "object": "chat.completion", "created": 1, "model": "qwen2.5vl:3b",
            "system_fingerprint": "fp_ollama",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": format!("```json\n{content}\n```")}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 70, "completion_tokens": 35, "total_tokens": 105}
        }),
    };
    v.to_string()
}
