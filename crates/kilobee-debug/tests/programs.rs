//! C programs in a session: variables read by name, a variable's and a
//! serial line's breakpoints against a brute-force scan, the serial log and
//! botinfo after rewinds.

use kilobee_debug::memory::Memory;
use kilobee_debug::{Breakpoint, Session};

mod common;

use common::scenario;

fn global(s: &mut Session, robot: u32, name: &str) -> kilobee_debug::memory::Global {
    match s.inspect(robot).unwrap().memory {
        Memory::C { globals } => globals.into_iter().find(|g| g.name == name).unwrap_or_else(|| panic!("{name}")),
        m => panic!("{m:?}"),
    }
}

/// gradient.c's hop count, `mydata->value`, by its name from the DWARF.
fn hops(s: &mut Session, robot: u32) -> u16 {
    let g = global(s, robot, "mydata.value");
    assert_eq!((g.size, g.signed), (2, None), "a uint16_t reads unsigned only");
    u16::try_from(g.unsigned.unwrap()).unwrap()
}

fn bytes(hex: &str) -> Vec<u8> {
    (0..hex.len() / 2).map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap()).collect()
}

#[test]
fn gradient_c_s_user_data_fields_are_its_bytes_at_their_offsets() {
    let s = scenario("gradient.c");
    let mut d = Session::new(&s, 0, 200).unwrap();
    d.goto(600).unwrap();
    let Memory::C { globals } = d.inspect(7).unwrap().memory else { panic!() };
    let at = globals.iter().position(|g| g.name == "mydata").unwrap();
    let userdata = bytes(&globals[at].hex);
    // USERDATA { uint16_t value; message_t message; }: message_t is kilolib's
    // packed { uint8_t data[9]; uint8_t type; uint16_t crc; }.
    let names: Vec<&str> = globals[at + 1..].iter().map(|g| g.name.as_str()).collect();
    let mut expected = vec!["mydata.value".to_string()];
    expected.extend((0..9).map(|i| format!("mydata.message.data[{i}]")));
    expected.extend(["mydata.message.type".to_string(), "mydata.message.crc".to_string()]);
    assert_eq!(names, expected);
    // The offsets from the DWARF of the same build (cached).
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/gradient.c");
    let built =
        kilobee_kilolib::compile::build(&kilobee_kilolib::compile::Source { files: vec![file], defines: vec![] });
    let program = kilobee_kilolib::program::Program::load(&built.unwrap().library).unwrap();
    assert_eq!(program.userdata_fields().len(), globals.len() - at - 1);
    for (g, f) in globals[at + 1..].iter().zip(program.userdata_fields()) {
        assert_eq!(bytes(&g.hex), userdata[f.offset..f.offset + f.size], "{}", g.name);
        let le = userdata[f.offset..f.offset + f.size].iter().rev().fold(0u64, |v, &b| v << 8 | u64::from(b));
        assert_eq!(g.unsigned, Some(le), "{}", g.name);
    }
    // Each field also reads on its own, as breakpoints read it.
    assert_eq!(global(&mut d, 7, "mydata.message.crc"), globals[globals.len() - 1]);
}

#[test]
fn a_program_without_user_data_has_no_mydata_rows() {
    let s = scenario("../crates/kilobee-kilolib/tests/programs/plain.c");
    let mut d = Session::new(&s, 0, 200).unwrap();
    d.goto(100).unwrap();
    let Memory::C { globals } = d.inspect(3).unwrap().memory else { panic!() };
    assert!(globals.iter().all(|g| !g.name.starts_with("mydata")), "{globals:?}");
    // Its own counter reads unsigned, as declared (uint16_t).
    let loops = globals.iter().find(|g| g.name == "loops").unwrap();
    assert_eq!((loops.size, loops.signed), (2, None));
    assert!(loops.unsigned.unwrap() > 0);
}

#[test]
fn gradient_c_s_globals_read_by_name_with_their_values() {
    let s = scenario("gradient.c");
    let mut d = Session::new(&s, 0, 200).unwrap();
    d.goto(600).unwrap();
    // botinfo_text, a static of the program, holds what botinfo wrote at the
    // last trajectory frame (loop 600): the text the run records.
    let robot = 7;
    let text = global(&mut d, robot, "botinfo_text");
    assert_eq!(text.size, 32);
    let bytes: Vec<u8> = (0..32).map(|i| u8::from_str_radix(&text.hex[2 * i..2 * i + 2], 16).unwrap()).collect();
    let shown = String::from_utf8(bytes.split(|&b| b == 0).next().unwrap().to_vec()).unwrap();
    let i = d.inspect(robot).unwrap();
    assert_eq!(Some(shown.clone()), i.botinfo);
    assert_eq!(shown, format!("gradient {}", hops(&mut d, robot)));
    // The seed holds 0 and shows white; the runtime's variables are left out.
    assert_eq!(hops(&mut d, 0), 0);
    assert_eq!(d.inspect(0).unwrap().led, "white");
    let Memory::C { globals } = d.inspect(0).unwrap().memory else { panic!() };
    assert!(globals.iter().all(|g| !g.name.starts_with("kilo")), "{globals:?}");
    // Inspecting (and its botinfo call) changed nothing.
    let before = d.digest();
    d.inspect(robot).unwrap();
    assert_eq!(d.digest(), before);
}

#[test]
fn a_variable_breakpoint_stops_where_a_scan_first_sees_the_value() {
    let s = scenario("gradient.c");
    // The first loop at which each robot has a hop count (value < 0xffff:
    // under 0xff in a swarm of 30), and that count.
    let mut scan = Session::new(&s, 0, 1_000_000).unwrap();
    let mut first = [None; 30];
    while scan.loop_index() < 1600 && first.iter().any(Option::is_none) {
        scan.step(1).unwrap();
        for (r, f) in first.iter_mut().enumerate() {
            let h = hops(&mut scan, r as u32);
            if f.is_none() && h < 0xff {
                *f = Some((scan.loop_index(), h));
            }
        }
    }
    let (robot, (at, value)) =
        (0..30u32).filter_map(|r| first[r as usize].map(|l| (r, l))).max_by_key(|&(_, (l, _))| l).unwrap();
    assert!(at > 1, "robot {robot} gets its value only after loop 1");
    let mut d = Session::new(&s, 0, 100).unwrap();
    // Before it the robot holds GRADIENT_NONE, so the first loop its
    // mydata.value is that count is the first loop it has one.
    d.add_breakpoint(Breakpoint::Global { robot, name: "mydata.value".into(), value: i64::from(value) }).unwrap();
    let stop = d.run_to(1600).unwrap();
    assert_eq!(stop.loop_index, at, "robot {robot}");
    assert_eq!(stop.hit.unwrap().robot, robot);
}

#[test]
fn a_serial_breakpoint_stops_at_the_first_matching_line_and_the_log_follows_rewinds() {
    let s = scenario("timing.c");
    let mut scan = Session::new(&s, 0, 1_000_000).unwrap();
    let pattern = "^ticks: 3[0-9][0-9]$";
    let re = regex_lite::Regex::new(pattern).unwrap();
    let at = loop {
        scan.step(1).unwrap();
        let l = scan.loop_index();
        if scan.inspect(2).unwrap().serial.iter().any(|line| line.loop_index == l && re.is_match(&line.text)) {
            break l;
        }
        assert!(l < 1600);
    };
    let mut d = Session::new(&s, 0, 250).unwrap();
    d.add_breakpoint(Breakpoint::Serial { robot: Some(2), pattern: pattern.into() }).unwrap();
    let stop = d.run_to(1600).unwrap();
    assert_eq!(stop.loop_index, at);
    assert!(stop.hit.unwrap().what.contains("ticks: 3"));
    // timing.c prints three lines every loop: its log holds them up to now,
    // and the same after going back and forth.
    let log = d.inspect(2).unwrap().serial;
    assert_eq!(log.len(), 200);
    assert_eq!(log.last().unwrap().loop_index, at);
    d.goto(100).unwrap();
    let back = d.inspect(2).unwrap().serial;
    assert_eq!(back.last().unwrap().loop_index, 100);
    assert_eq!(back.last().unwrap().text, "window: 0");
    assert_eq!(
        back.iter().filter(|l| l.text.starts_with("loop num")).count(),
        66,
        "the last 200 lines: 66 whole loops and two lines of one more"
    );
    d.goto(at).unwrap();
    assert_eq!(d.inspect(2).unwrap().serial, log);
}

#[test]
fn the_serial_log_keeps_the_newest_lines_within_its_limit() {
    let s = scenario("timing.c");
    // 30 robots print 3 lines a loop: 90 a loop, 18,090 in loops 0..=200.
    let mut d = Session::new(&s, 0, 100).unwrap().with_log_limit(1000);
    let mut all = Session::new(&s, 0, 100).unwrap();
    for l in [50, 120, 200] {
        d.goto(l).unwrap();
        all.goto(l).unwrap();
        assert!(d.log_lines() <= 1000 && d.log_lines() >= 500, "{}", d.log_lines());
        // The newest lines are the same as those of an unlimited log.
        let (kept, full) = (d.inspect(4).unwrap().serial, all.inspect(4).unwrap().serial);
        assert_eq!(kept[kept.len() - 10..], full[full.len() - 10..]);
    }
    assert_eq!(all.log_lines(), 201 * 90);
}
