//! The page in headless Chromium against a live session: step, rewind,
//! click a robot, and its memory panel shows the values the session holds.

use kilobee_debug::{Server, Session, browser};

mod common;

fn gradient() -> kilobee_run::Scenario {
    common::scenario("gradient.c")
}

#[test]
fn the_page_steps_rewinds_and_shows_a_clicked_robots_memory() {
    let s = gradient();
    // What the panel must show, from a session of its own at loop 500.
    let mut own = Session::new(&s, 0, 100).unwrap();
    own.goto(500).unwrap();
    let robot = 7;
    let kilobee_debug::memory::Memory::C { globals } = own.inspect(robot).unwrap().memory else { panic!() };
    let expect = |name: &str| globals.iter().find(|g| g.name == name).unwrap().hex.clone();
    let text = globals.iter().find(|g| g.name == "botinfo_text").unwrap().text.clone().expect("botinfo_text is text");
    let botinfo = own.inspect(robot).unwrap().botinfo.unwrap();

    let server = Server::bind(0).unwrap();
    // Forward 600 loops, one more, back 101: loop 500, then a click on robot 7.
    let url = format!("{}#script=step:600,step:1,back:101,click:{robot}", server.url());
    let chromium = std::thread::spawn(move || browser::dom(&url));
    let mut session = Session::new(&s, 0, 100).unwrap();
    server.serve(&mut session, &|| chromium.is_finished()).unwrap();
    let dom = chromium.join().unwrap().unwrap();
    let result = browser::result(&dom).unwrap_or_else(|| panic!("no result in {dom}"));
    let r: serde_json::Value = serde_json::from_str(&result).unwrap();
    assert_eq!(r["loop_index"], 500, "{r}");
    assert_eq!(r["selected"], robot, "{r}");
    assert!(r["robot"].as_str().unwrap().starts_with(&format!("robot {robot} (C")), "{r}");
    // The memory table's rows: name, bytes, unsigned, signed, then a C
    // string's text or the bytes in hex.
    assert_eq!(r["memory"]["botinfo_text"][4], format!("\"{text}\""), "{r}");
    assert!(botinfo.starts_with(&text), "{text} / {botinfo}");
    assert_eq!(r["memory"]["botinfo_text"][1], "32");
    assert_eq!(r["memory"]["mydata"][4], expect("mydata"), "{r}");
    // Its fields follow by name: the hop count, a uint16_t, unsigned only.
    let value = globals.iter().find(|g| g.name == "mydata.value").unwrap();
    assert_eq!(r["memory"]["mydata.value"][2], value.unsigned.unwrap().to_string(), "{r}");
    assert_eq!(r["memory"]["mydata.value"][3], "", "{r}");
    assert_eq!(r["botinfo"], botinfo.as_str());
    assert_eq!(session.loop_index(), 500);
}
