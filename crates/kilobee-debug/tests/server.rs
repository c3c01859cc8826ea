//! The protocol end to end over a real socket: the token is required on
//! every request, unknown paths are 404, and step, goto and inspect answer
//! what the session itself gives.

use std::io::{Read, Write};
use std::net::TcpStream;

use kilobee_debug::{Server, Session};
use kilobee_run::{Overrides, Scenario};

fn scenario() -> Scenario {
    let text = r#"
level = "kilobots"
seed = 2
[model]
lambda = 0.6
sites = [ { quality = 7, discovery = 0.3 }, { quality = 10, discovery = 0.3 } ]
[swarm]
n = 15
initial = [5, 5, 5]
[time]
steps = 3
transient = 1
[arena]
radius = 12.0
"#;
    Scenario::from_toml(text, "server.toml", &Overrides::default()).unwrap()
}

/// One HTTP/1.0 request: (status, body).
fn request(port: u16, method: &str, path: &str, headers: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let text =
        format!("{method} {path} HTTP/1.0\r\nHost: 127.0.0.1\r\n{headers}Content-Length: {}\r\n\r\n{body}", body.len());
    s.write_all(text.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let status = out.split(' ').nth(1).unwrap().parse().unwrap();
    let body = out.split_once("\r\n\r\n").map(|(_, b)| b.to_string()).unwrap_or_default();
    (status, body)
}

fn value(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn the_protocol_answers_with_the_token_only_and_as_the_session_does() {
    let s = scenario();
    let server = Server::bind(0).unwrap();
    let (port, token) = (server.port(), server.token().to_string());
    assert_eq!(token.len(), 32);
    assert!(token.bytes().all(|b| b.is_ascii_hexdigit()));
    assert_eq!(server.url(), format!("http://127.0.0.1:{port}/?token={token}"));
    // A second server draws another token.
    assert_ne!(Server::bind(0).unwrap().token(), token);
    // The expected answers, from a session of its own.
    let mut own = Session::new(&s, 0, 100).unwrap();
    own.goto(250).unwrap();
    // As text: every float printed in full (a parse would round some).
    let frame_250 = serde_json::to_string(&own.frame()).unwrap();
    let robot_3 = serde_json::to_string(&own.inspect(3).unwrap()).unwrap();
    own.goto(40).unwrap();
    let frame_40 = serde_json::to_string(&own.frame()).unwrap();

    let client = std::thread::spawn(move || {
        let t = |path: &str| format!("{path}{}token={token}", if path.contains('?') { '&' } else { '?' });
        // No token, a wrong one, one of another length: refused.
        for path in ["/", "/api/info", "/api/frame"] {
            assert_eq!(request(port, "GET", path, "", "").0, 403, "{path}");
        }
        let wrong = format!("{:032x}", 7);
        assert_eq!(request(port, "GET", &format!("/api/info?token={wrong}"), "", "").0, 403);
        assert_eq!(request(port, "POST", "/api/step?loops=5&token=abc", "", "").0, 403);
        // The header works as the query does.
        let (code, info) = request(port, "GET", "/api/info", &format!("X-Kilobee-Token: {token}\r\n"), "");
        assert_eq!(code, 200);
        assert_eq!(value(&info)["loop_index"], 0);
        assert_eq!(value(&info)["robots"], 15);
        // The page, and nothing outside the session.
        let (code, page) = request(port, "GET", &t("/"), "", "");
        assert_eq!(code, 200);
        assert!(page.contains("<canvas"));
        for path in ["/etc/passwd", "/../Cargo.toml", "/api", "/api/infox"] {
            assert_eq!(request(port, "GET", &t(path), "", "").0, 404, "{path}");
        }
        assert_eq!(request(port, "DELETE", &t("/api/info"), "", "").0, 404);
        // Step, goto forward and back.
        let (code, r) = request(port, "POST", &t("/api/step?loops=250"), "", "");
        assert_eq!(code, 200);
        assert_eq!(value(&r)["stop"]["loop_index"], 250);
        assert!(r.ends_with(&format!(",\"frame\":{frame_250}}}")), "{r}");
        let (_, i) = request(port, "GET", &t("/api/inspect?robot=3"), "", "");
        assert_eq!(i, robot_3);
        let (_, r) = request(port, "POST", &t("/api/goto?loop=40"), "", "");
        assert!(r.ends_with(&format!(",\"frame\":{frame_40}}}")), "{r}");
        // Bad values: 400, naming the field.
        let (code, e) = request(port, "POST", &t("/api/goto?loop=99999"), "", "");
        assert_eq!(code, 400);
        assert_eq!(value(&e)["error"], "loop = 99999: allowed 0..=2400 (the run's last loop)");
        let (code, e) = request(port, "POST", &t("/api/step?loops=x"), "", "");
        assert_eq!((code, value(&e)["error"].as_str().unwrap()), (400, "loops = x: allowed a whole number"));
        assert_eq!(request(port, "GET", &t("/api/inspect?robot=15"), "", "").0, 400);
        // Breakpoints: set, listed, run to the first hit, cleared.
        let (code, e) = request(port, "POST", &t("/api/breakpoints"), "", r#"{"kind": "led", "robot": 99}"#);
        assert_eq!(code, 400, "{e}");
        let (code, e) = request(port, "POST", &t("/api/breakpoints"), "", r#"{"kind": "nothing"}"#);
        assert_eq!(code, 400, "{e}");
        let (code, _) = request(port, "POST", &t("/api/breakpoints"), "", r#"{"kind": "led"}"#);
        assert_eq!(code, 200);
        let (_, list) = request(port, "GET", &t("/api/breakpoints"), "", "");
        assert_eq!(value(&list), serde_json::json!([{ "kind": "led", "robot": null }]));
        let (_, r) = request(port, "POST", &t("/api/run_to?loop=2400"), "", "");
        let r = value(&r);
        assert!(r["stop"]["hit"].is_object(), "{r}");
        assert_eq!(request(port, "DELETE", &t("/api/breakpoints"), "", "").0, 200);
        let (_, list) = request(port, "GET", &t("/api/breakpoints"), "", "");
        assert_eq!(value(&list), serde_json::json!([]));
        assert_eq!(request(port, "POST", &t("/api/quit"), "", "").0, 200);
    });
    let mut session = Session::new(&s, 0, 100).unwrap();
    // Stops on quit, or as soon as the client is gone (a failed check).
    server.serve(&mut session, &|| client.is_finished()).unwrap();
    client.join().unwrap();
    // The session the server drove is where the client left it.
    assert!(session.loop_index() > 40);
}
