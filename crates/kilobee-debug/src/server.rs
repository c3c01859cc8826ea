//! The session behind a local web page: JSON over HTTP (`tiny_http`), on
//! 127.0.0.1 only, every request carrying the session's token (128 random
//! bits from the operating system, as hex) in `?token=` or the
//! `X-Kilobee-Token` header; without it, 403. Only the page and the
//! session's own data are served: nothing is read from files.
//!
//! | request | answer |
//! |---|---|
//! | `GET /` | the page (`page/debug.html`) |
//! | `GET /api/info` | [`crate::session::Info`] |
//! | `GET /api/frame` | [`crate::session::Frame`] |
//! | `POST /api/step?loops=N` | `{stop, frame}`: N loops forward, stopping at breakpoints |
//! | `POST /api/run_to?loop=L` | `{stop, frame}`: forward to L, stopping at breakpoints (back: exact) |
//! | `POST /api/goto?loop=L` | `{stop, frame}`: exactly to L, forward or back (rewind) |
//! | `GET /api/inspect?robot=I` | [`crate::session::Inspection`] |
//! | `GET`, `POST`, `DELETE /api/breakpoints` | the list; add one (a [`crate::Breakpoint`] as JSON); clear them |
//! | `POST /api/quit` | ends [`Server::serve`] |
//!
//! A bad value is 400 with `{"error": "..."}` naming the field, the value
//! and the allowed range; an unknown path 404.

use std::io::Read;
use std::time::Duration;

use kilobee_model::ParamError;
use serde::Serialize;
use tiny_http::{Header, Method, Request, Response};

use crate::session::{Frame, Session, Stop};
use crate::{Breakpoint, DebugError};

/// The page, one self-contained file.
pub const PAGE: &str = include_str!("../page/debug.html");

/// The largest request body read (a breakpoint is a few hundred bytes).
const MAX_BODY: u64 = 64 * 1024;

/// A debugging server bound to 127.0.0.1.
pub struct Server {
    http: tiny_http::Server,
    token: String,
    port: u16,
}

/// 128 bits from the operating system's random source, as 32 hex digits.
///
/// # Errors
///
/// When the operating system gives no random bytes.
pub fn token() -> Result<String, DebugError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| DebugError::Io(std::io::Error::other(e.to_string())))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// `a == b` in time that does not depend on where they differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// The value of `key` in a query string.
fn query<'a>(url: &'a str, key: &str) -> Option<&'a str> {
    let q = url.split_once('?')?.1;
    q.split('&').find_map(|kv| kv.split_once('=').filter(|(k, _)| *k == key).map(|(_, v)| v))
}

/// The number `key` of a query string.
fn number(url: &str, key: &str) -> Result<u64, DebugError> {
    let v = query(url, key).ok_or_else(|| ParamError::new(key, "nothing", "a whole number"))?;
    v.parse().map_err(|_| ParamError::new(key, v, "a whole number").into())
}

/// A step's answer: where it stopped and the frame there.
#[derive(Serialize)]
struct Stepped {
    stop: Stop,
    frame: Frame,
}

type Reply = (u16, String, &'static str);

fn json<T: Serialize>(value: &T) -> Reply {
    (200, serde_json::to_string(value).expect("plain data serialises"), "application/json")
}

fn error(code: u16, message: &str) -> Reply {
    (code, serde_json::json!({ "error": message }).to_string(), "application/json")
}

impl Server {
    /// Binds 127.0.0.1 at `port` (0: a free port) with a fresh token.
    ///
    /// # Errors
    ///
    /// When the port cannot be bound or no random token can be drawn.
    pub fn bind(port: u16) -> Result<Self, DebugError> {
        let token = token()?;
        let http = tiny_http::Server::http(("127.0.0.1", port)).map_err(|e| {
            DebugError::Io(std::io::Error::new(std::io::ErrorKind::AddrInUse, format!("127.0.0.1:{port}: {e}")))
        })?;
        let port = http.server_addr().to_ip().map_or(port, |a| a.port());
        Ok(Server { http, token, port })
    }

    /// The port bound.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The session's token.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// The page's address, token included.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/?token={}", self.port, self.token)
    }

    /// Answers requests on this thread (the session's C robots live on it)
    /// until `POST /api/quit`, or until `stop()` holds (asked at least every
    /// 200 ms).
    ///
    /// # Errors
    ///
    /// When the socket fails.
    pub fn serve(&self, session: &mut Session, stop: &dyn Fn() -> bool) -> Result<(), DebugError> {
        while !stop() {
            let Some(request) = self.http.recv_timeout(Duration::from_millis(200))? else { continue };
            if self.handle(session, request)? {
                break;
            }
        }
        Ok(())
    }

    /// Answers one request; returns whether it asked to quit.
    fn handle(&self, session: &mut Session, mut request: Request) -> Result<bool, DebugError> {
        let url = request.url().to_string();
        let header =
            request.headers().iter().find(|h| h.field.equiv("X-Kilobee-Token")).map(|h| h.value.as_str().to_string());
        let given = header.as_deref().or(query(&url, "token")).unwrap_or("");
        let (reply, quit) = if !same(given, &self.token) {
            (error(403, "this session's token is required"), false)
        } else {
            let mut body = String::new();
            let read = request.as_reader().take(MAX_BODY).read_to_string(&mut body);
            match read {
                Err(_) => (error(400, "the request body is not UTF-8 text"), false),
                Ok(_) => route(session, request.method(), &url, &body),
            }
        };
        let (code, text, kind) = reply;
        let content = Header::from_bytes("Content-Type", kind).expect("a valid header");
        let nosniff = Header::from_bytes("X-Content-Type-Options", "nosniff").expect("a valid header");
        let response = Response::from_string(text).with_status_code(code).with_header(content).with_header(nosniff);
        // A client that went away is no failure of the session.
        let _ = request.respond(response);
        Ok(quit)
    }
}

/// What a request asks for, answered from the session.
fn route(session: &mut Session, method: &Method, url: &str, body: &str) -> (Reply, bool) {
    let path = url.split('?').next().unwrap_or("");
    let answer = |r: Result<Reply, DebugError>| r.unwrap_or_else(|e| error(400, &e.to_string()));
    let stepped = |s: &mut Session, stop: Result<Stop, DebugError>| -> Result<Reply, DebugError> {
        Ok(json(&Stepped { stop: stop?, frame: s.frame() }))
    };
    let reply = match (method, path) {
        (Method::Get, "/") => (200, PAGE.to_string(), "text/html; charset=utf-8"),
        (Method::Get, "/api/info") => json(&session.info()),
        (Method::Get, "/api/frame") => json(&session.frame()),
        (Method::Post, "/api/step") => answer(number(url, "loops").and_then(|n| {
            let stop = session.step(n);
            stepped(session, stop)
        })),
        (Method::Post, "/api/run_to") => answer(number(url, "loop").and_then(|l| {
            let stop = session.run_to(l);
            stepped(session, stop)
        })),
        (Method::Post, "/api/goto") => answer(number(url, "loop").and_then(|l| {
            let stop = session.goto(l);
            stepped(session, stop)
        })),
        (Method::Get, "/api/inspect") => answer(
            number(url, "robot")
                .and_then(|r| u32::try_from(r).map_err(|_| ParamError::new("robot", r, "a robot id").into()))
                .and_then(|r| session.inspect(r))
                .map(|i| json(&i)),
        ),
        (Method::Get, "/api/breakpoints") => json(&session.info().breakpoints),
        (Method::Post, "/api/breakpoints") => match serde_json::from_str::<Breakpoint>(body) {
            Err(e) => error(400, &format!("breakpoint: {e}")),
            Ok(b) => answer(session.add_breakpoint(b).map(|i| json(&serde_json::json!({ "index": i })))),
        },
        (Method::Delete, "/api/breakpoints") => {
            session.clear_breakpoints();
            json(&serde_json::json!({ "cleared": true }))
        }
        (Method::Post, "/api/quit") => return (json(&serde_json::json!({ "quit": true })), true),
        _ => error(404, &format!("no such request: {method} {path}")),
    };
    (reply, false)
}
