//! A compiled program loaded once and shared by every robot, and the
//! controller that runs it for one robot.

use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread::ThreadId;

use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::controller::{Controller, Kilo, Led, Message, Motion};
use kilobee_kilobots::record::{Fault, Recorded};
use object::{Object, ObjectSection, ObjectSymbol, SectionKind, SymbolKind};
use rand::Rng;

use crate::KilolibError;

/// One robot's state on the C side (`kilobee_robot` in `c/host.c`; the
/// layout is checked on load against [`LAYOUT`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
struct RobotState {
    left: u8,
    right: u8,
    color: u8,
    obstacles: u8,
    initial: u8,
    detection_ready: u8,
    detection_sites: u8,
    reserved: u8,
    soft: u32,
    hard: u32,
    detection_window: u32,
    detected: u16,
    per_site: [u16; 8],
}

/// `kilolib`'s `message_t`.
#[repr(C, packed)]
#[derive(Debug, Clone, Copy, Default)]
struct CMessage {
    data: [u8; 9],
    kind: u8,
    crc: u16,
}

/// Sizes and offsets of the structs shared with C, in the order of
/// `kilobee_layout` in `c/host.c`.
const LAYOUT: [(&str, usize); 18] = [
    ("sizeof(kilobee_robot)", size_of::<RobotState>()),
    ("offsetof(kilobee_robot, left)", offset_of!(RobotState, left)),
    ("offsetof(kilobee_robot, right)", offset_of!(RobotState, right)),
    ("offsetof(kilobee_robot, color)", offset_of!(RobotState, color)),
    ("offsetof(kilobee_robot, obstacles)", offset_of!(RobotState, obstacles)),
    ("offsetof(kilobee_robot, initial)", offset_of!(RobotState, initial)),
    ("offsetof(kilobee_robot, detection_ready)", offset_of!(RobotState, detection_ready)),
    ("offsetof(kilobee_robot, detection_sites)", offset_of!(RobotState, detection_sites)),
    ("offsetof(kilobee_robot, soft)", offset_of!(RobotState, soft)),
    ("offsetof(kilobee_robot, hard)", offset_of!(RobotState, hard)),
    ("offsetof(kilobee_robot, detection_window)", offset_of!(RobotState, detection_window)),
    ("offsetof(kilobee_robot, detected)", offset_of!(RobotState, detected)),
    ("offsetof(kilobee_robot, per_site)", offset_of!(RobotState, per_site)),
    ("sizeof(kilobee_robot.per_site)", size_of::<[u16; 8]>()),
    ("sizeof(message_t)", size_of::<CMessage>()),
    ("offsetof(message_t, data)", offset_of!(CMessage, data)),
    ("offsetof(message_t, type)", offset_of!(CMessage, kind)),
    ("offsetof(message_t, crc)", offset_of!(CMessage, crc)),
];

/// Compares the layout a library's C runtime reports (`kilobee_layout`) with
/// Rust's.
///
/// # Errors
///
/// [`KilolibError::Layout`] at the first size or offset that differs.
fn check_layout(c: &[u32]) -> Result<(), KilolibError> {
    if c.len() != LAYOUT.len() {
        let (c, rust) = (c.len() as u64, LAYOUT.len() as u64);
        return Err(KilolibError::Layout { item: "entries of kilobee_layout".into(), c, rust });
    }
    for (&(item, rust), &c) in LAYOUT.iter().zip(c) {
        if u64::from(c) != rust as u64 {
            return Err(KilolibError::Layout { item: item.into(), c: c.into(), rust: rust as u64 });
        }
    }
    Ok(())
}

type Enter = unsafe extern "C" fn(*mut RobotState, *mut u8, u16, u32);
type Call = unsafe extern "C" fn();
type Tx = unsafe extern "C" fn() -> *mut CMessage;
type Rx = unsafe extern "C" fn(*mut CMessage, u16);

/// Symbols in writable memory that robots may share: kilobee's own, the user
/// data pointer and what the C runtime adds to every shared library.
fn allowed(name: &str) -> bool {
    name.starts_with("kilo_")
        || name.starts_with("kilobee_")
        || name == "mydata"
        || name.starts_with("__")
        || name.starts_with('_')
        || name.starts_with("completed.")
        || name.is_empty()
}

/// Refuses writable globals (and statics) that all robots would share.
fn check_globals(path: &Path) -> Result<(), KilolibError> {
    let bytes = std::fs::read(path).map_err(|e| KilolibError::Load { message: e.to_string() })?;
    let file = object::File::parse(&*bytes).map_err(|e| KilolibError::Load { message: e.to_string() })?;
    for sym in file.symbols() {
        if !matches!(sym.kind(), SymbolKind::Data | SymbolKind::Tls | SymbolKind::Unknown) || sym.is_undefined() {
            continue;
        }
        let Some(index) = sym.section_index() else { continue };
        let Ok(section) = file.section_by_index(index) else { continue };
        let writable = matches!(
            section.kind(),
            SectionKind::Data | SectionKind::UninitializedData | SectionKind::Tls | SectionKind::UninitializedTls
        );
        let name = sym.name().unwrap_or("");
        if writable && !allowed(name) {
            return Err(KilolibError::SharedGlobal { symbol: name.to_string() });
        }
    }
    Ok(())
}

/// The entry points of one loaded copy of the library.
#[derive(Clone, Copy)]
struct Entry {
    enter: Enter,
    setup: Call,
    tick: Enter,
    tx: Tx,
    tx_success: Call,
    rx: Rx,
}

/// One loaded copy of the library and its entry points.
struct Instance {
    // Kept alive as long as the entry points are used.
    library: Option<libloading::Library>,
    entry: Entry,
    /// The copy's file: it stays while the copy is loaded, so that its inode
    /// cannot be reused by another copy (the loader would take that for an
    /// already loaded library).
    copy: Option<PathBuf>,
}

impl Drop for Instance {
    fn drop(&mut self) {
        drop(self.library.take());
        if let Some(copy) = self.copy.take() {
            let _ = std::fs::remove_file(copy);
        }
    }
}

impl Instance {
    /// Loads the library at `path` and checks the layout of the structs it
    /// shares with Rust; returns it and the size of the program's user data.
    ///
    /// # Errors
    ///
    /// [`KilolibError::Load`] when it cannot be loaded or lacks an entry
    /// point, [`KilolibError::Layout`] when its shared structs differ.
    fn open(path: &Path) -> Result<(Instance, usize), KilolibError> {
        let load = |e: libloading::Error| KilolibError::Load { message: e.to_string() };
        // SAFETY: the library was built by kilobee from the program and host.c
        // (loading runs only their initialisers), whose exported functions
        // have exactly these signatures and whose kilobee_layout is an array
        // of kilobee_layout_len u32 that lives as long as the library.
        let (library, entry, size, layout) = unsafe {
            let library = libloading::Library::new(path).map_err(load)?;
            let entry = Entry {
                enter: *library.get::<Enter>(b"kilobee_enter\0").map_err(load)?,
                setup: *library.get::<Call>(b"kilobee_setup\0").map_err(load)?,
                tick: *library.get::<Enter>(b"kilobee_tick\0").map_err(load)?,
                tx: *library.get::<Tx>(b"kilobee_tx\0").map_err(load)?,
                tx_success: *library.get::<Call>(b"kilobee_tx_success\0").map_err(load)?,
                rx: *library.get::<Rx>(b"kilobee_rx\0").map_err(load)?,
            };
            let size = **library.get::<*const u32>(b"kilobee_userdata_size\0").map_err(load)?;
            let len = **library.get::<*const u32>(b"kilobee_layout_len\0").map_err(load)?;
            let layout = *library.get::<*const u32>(b"kilobee_layout\0").map_err(load)?;
            (library, entry, size, std::slice::from_raw_parts(layout, len as usize).to_vec())
        };
        // Before any entry point is called.
        check_layout(&layout)?;
        Ok((Instance { library: Some(library), entry, copy: None }, size as usize))
    }
}

thread_local! {
    /// This thread's copies of each program's library, by library path: the
    /// program's globals (the kilolib state, `mydata`, its callbacks) exist once
    /// per copy, so robots on different threads never share them.
    static INSTANCES: std::cell::RefCell<Vec<(PathBuf, Instance)>> = const { std::cell::RefCell::new(Vec::new()) };
    /// This thread's id, read once. Ids, unlike thread-local addresses, are
    /// never reused by a later thread of the process.
    static THREAD: ThreadId = std::thread::current().id();
}

fn this_thread() -> ThreadId {
    THREAD.with(|t| *t)
}

/// The entry points of this thread's copy of the library at `path`, loading
/// a copy (under a temporary name, removed once loaded) on first use.
///
/// # Errors
///
/// [`KilolibError::ThreadCopy`] when the copy cannot be written; as
/// [`Instance::open`] when it cannot be loaded.
fn entry_for_this_thread(path: &Path) -> Result<Entry, KilolibError> {
    INSTANCES.with(|all| {
        let mut all = all.borrow_mut();
        if let Some((_, i)) = all.iter().find(|(p, _)| p == path) {
            return Ok(i.entry);
        }
        static COPIES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = COPIES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let copy = path.with_file_name(format!(".thread.{}.{n}.so", std::process::id()));
        let opened = std::fs::copy(path, &copy)
            .map_err(|e| KilolibError::ThreadCopy { file: path.display().to_string(), message: e.to_string() })
            .and_then(|_| Instance::open(&copy));
        let mut instance = match opened {
            Ok((instance, _)) => instance,
            Err(e) => {
                let _ = std::fs::remove_file(&copy);
                return Err(e);
            }
        };
        instance.copy = Some(copy);
        let entry = instance.entry;
        all.push((path.to_path_buf(), instance));
        Ok(entry)
    })
}

/// Removes per-thread copies left beside `path` by processes that ended
/// without dropping them.
fn remove_stale_copies(path: &Path) {
    let Some(dir) = path.parent().and_then(|d| std::fs::read_dir(d).ok()) else { return };
    for e in dir.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix(".thread.").and_then(|r| r.split('.').next()) else { continue };
        if pid.parse::<u32>().is_ok_and(|p| p != std::process::id() && !Path::new(&format!("/proc/{p}")).exists()) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A program built by [`crate::compile::build`], checked and ready for robots.
#[derive(Debug)]
pub struct Program {
    library: PathBuf,
    userdata_size: usize,
    /// Whether `main` sets Kilombo's `obstacles` callback (kilobee's arena
    /// wall replaces it).
    pub obstacles_callback: bool,
}

impl Program {
    /// Checks and loads a library built by [`crate::compile::build`].
    ///
    /// # Errors
    ///
    /// [`KilolibError::SharedGlobal`] for a writable global other than the
    /// user data; [`KilolibError::Load`] when the library cannot be loaded;
    /// [`KilolibError::Layout`] when its C runtime lays out the structs it
    /// shares with Rust differently.
    pub fn load(path: &Path) -> Result<Arc<Program>, KilolibError> {
        check_globals(path)?;
        remove_stale_copies(path);
        let (probe, userdata_size) = Instance::open(path)?;
        // Boot a throwaway robot on this copy: main registers the callbacks.
        let mut state = RobotState::default();
        let mut userdata = vec![0u64; userdata_size.div_ceil(8).max(1)];
        crate::call::enter(0, crate::call::Callback::Main, 0);
        // SAFETY: a robot state and user data of the program's size, alive
        // through the call.
        unsafe { (probe.entry.enter)(&mut state, userdata.as_mut_ptr().cast(), 0, 0) };
        crate::call::leave();
        Ok(Arc::new(Program { library: path.to_path_buf(), userdata_size, obstacles_callback: state.obstacles != 0 }))
    }
}

/// One robot running a C program.
pub struct CRobot {
    program: Arc<Program>,
    /// This thread's entry points, and the thread they belong to.
    entry: Option<(ThreadId, Entry)>,
    /// Why the program stopped working on this robot (it then stands still).
    fault: Option<KilolibError>,
    state: RobotState,
    /// The program's user data (8-byte aligned).
    userdata: Vec<u64>,
    /// Seconds per loop, for the 31 Hz `kilo_ticks`.
    loop_s: f64,
    /// Observed state of each LED colour: off, red, green, blue, white.
    led_states: [u8; 5],
    led: Led,
    uid: u32,
    outbox: CMessage,
    /// The last detection the program reported, until the recorder takes it.
    detection: Option<Detection>,
}

// SAFETY: the robot owns its state and user data; the only thread-bound
// things it holds are the entry points it cached, tagged with the ThreadId of
// the thread whose copy of the library they belong to. ThreadIds are never
// reused within a process, so on any other thread, or on a later thread after
// that one ended and unloaded its copy, the tag differs and that thread's own
// copy is looked up before any call.
unsafe impl Send for CRobot {}

impl CRobot {
    /// A robot of `program` whose `kilo_ticks` follow loops of `loop_s` s and
    /// whose camera state is `led_states` for an LED off, red, green, blue or
    /// white.
    pub fn new(program: Arc<Program>, loop_s: f64, led_states: [u8; 5]) -> Self {
        let words = program.userdata_size.div_ceil(8).max(1);
        CRobot {
            program,
            entry: None,
            fault: None,
            state: RobotState::default(),
            userdata: vec![0; words],
            loop_s,
            led_states,
            led: Led::Off,
            uid: 0,
            outbox: CMessage::default(),
            detection: None,
        }
    }

    /// The robot's user data (`*mydata`) as bytes, for inspection.
    pub fn userdata(&self) -> &[u8] {
        // SAFETY: a u64 slice viewed as its bytes.
        let bytes = unsafe { std::slice::from_raw_parts(self.userdata.as_ptr().cast::<u8>(), self.userdata.len() * 8) };
        &bytes[..self.program.userdata_size]
    }

    /// Starts the robot in `state` (what `kilobee_initial_state()` returns).
    pub fn with_initial_state(mut self, state: u8) -> Self {
        self.state.initial = state;
        self
    }

    /// Whether the program set Kilombo's `obstacles` callback (kilobee's arena
    /// wall replaces it); known after `setup`.
    pub fn obstacles_callback(&self) -> bool {
        self.state.obstacles != 0
    }

    /// The entry points of the copy of the library on this thread.
    ///
    /// # Errors
    ///
    /// As [`entry_for_this_thread`]; once failed, the same error again.
    #[inline]
    fn entry(&mut self) -> Result<Entry, KilolibError> {
        let thread = this_thread();
        match self.entry {
            Some((t, e)) if t == thread => Ok(e),
            _ => self.load_entry(thread),
        }
    }

    #[cold]
    fn load_entry(&mut self, thread: ThreadId) -> Result<Entry, KilolibError> {
        if let Some(f) = &self.fault {
            return Err(f.clone());
        }
        let e = entry_for_this_thread(&self.program.library)?;
        self.entry = Some((thread, e));
        Ok(e)
    }

    /// Keeps `e` as the robot's fault ([`Recorded::fault`]) and stops it: the
    /// controller's calls cannot return errors.
    #[cold]
    fn fail(&mut self, e: KilolibError, kilo: &mut Kilo) {
        self.fault.get_or_insert(e);
        kilo.set_motion(Motion::Stop);
    }

    /// `kilo_ticks` at loop `loops`.
    fn ticks(&self, loops: u64) -> u32 {
        (loops as f64 * self.loop_s * 31.0) as u32
    }

    /// Points this thread's copy of the program at this robot.
    ///
    /// # Errors
    ///
    /// As [`CRobot::entry`].
    fn enter(&mut self, loops: u64) -> Result<Entry, KilolibError> {
        let ticks = self.ticks(loops);
        let e = self.entry()?;
        // SAFETY: the pointers are to this robot's own state and user data,
        // which outlive the call.
        unsafe {
            (e.enter)(&mut self.state, self.userdata.as_mut_ptr().cast(), self.uid as u16, ticks);
        }
        Ok(e)
    }

    /// Motors, LED and any detection as the program left them.
    fn leave(&mut self, kilo: &mut Kilo) {
        if self.state.detection_ready != 0 {
            self.state.detection_ready = 0;
            let s = &self.state;
            let per_site = s.per_site[..s.detection_sites as usize].iter().map(|&c| u32::from(c)).collect();
            self.detection =
                Some(Detection { window: u64::from(s.detection_window), detected: u32::from(s.detected), per_site });
        }
        let motion = match (self.state.left > 0, self.state.right > 0) {
            (true, true) => Motion::Straight,
            (true, false) => Motion::Left,
            (false, true) => Motion::Right,
            (false, false) => Motion::Stop,
        };
        kilo.set_motion(motion);
        self.led = led_of(self.state.color);
        kilo.set_led(self.led);
    }
}

impl Recorded for CRobot {
    /// What the program last reported with `kilobee_report_detection`.
    fn detection(&mut self) -> Option<Detection> {
        self.detection.take()
    }

    /// Why this thread's copy of the program could not be loaded, if so.
    fn fault(&mut self) -> Option<Fault> {
        self.fault.clone().map(|e| Box::new(e) as Fault)
    }
}

/// The LED shown for an `RGB(r, g, b)` colour: off, white when all three
/// channels are on, else the brightest channel (red before green before blue
/// on a tie).
pub fn led_of(color: u8) -> Led {
    let (r, g, b) = (color & 3, (color >> 2) & 3, (color >> 4) & 3);
    if r == 0 && g == 0 && b == 0 {
        Led::Off
    } else if r > 0 && g > 0 && b > 0 {
        Led::White
    } else if r >= g && r >= b {
        Led::Red
    } else if g >= b {
        Led::Green
    } else {
        Led::Blue
    }
}

impl Controller for CRobot {
    fn setup(&mut self, kilo: &mut Kilo) {
        self.uid = kilo.uid();
        let seed = kilo.rng().next_u64();
        self.state.soft = (seed as u32) | 1;
        self.state.hard = ((seed >> 32) as u32) | 1;
        let e = match self.enter(kilo.ticks()) {
            Ok(e) => e,
            Err(f) => return self.fail(f, kilo),
        };
        crate::call::enter(self.uid, crate::call::Callback::Setup, kilo.ticks());
        // SAFETY: entered above: the program's state points at this robot.
        unsafe { (e.setup)() };
        crate::call::leave();
        self.leave(kilo);
    }

    fn tick(&mut self, kilo: &mut Kilo) {
        let ticks = self.ticks(kilo.ticks());
        let e = match self.entry() {
            Ok(e) => e,
            Err(f) => return self.fail(f, kilo),
        };
        crate::call::enter(self.uid, crate::call::Callback::Loop, kilo.ticks());
        // SAFETY: the pointers are to this robot's own state and user data,
        // which outlive the call.
        unsafe {
            (e.tick)(&mut self.state, self.userdata.as_mut_ptr().cast(), self.uid as u16, ticks);
        }
        crate::call::leave();
        self.leave(kilo);
    }

    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        let e = match self.enter(kilo.ticks()) {
            Ok(e) => e,
            Err(f) => {
                self.fail(f, kilo);
                return None;
            }
        };
        crate::call::enter(self.uid, crate::call::Callback::MessageTx, kilo.ticks());
        // SAFETY: entered above; a non-null result points to a message_t.
        let m = unsafe { (e.tx)() };
        crate::call::leave();
        if m.is_null() {
            return None;
        }
        // SAFETY: checked non-null; message_t is 12 packed bytes (its layout
        // checked on load).
        self.outbox = unsafe { std::ptr::read_unaligned(m) };
        // The medium sends every message it is given.
        crate::call::enter(self.uid, crate::call::Callback::MessageTxSuccess, kilo.ticks());
        // SAFETY: still entered on this robot (tx returned); the callback
        // takes no arguments.
        unsafe { (e.tx_success)() };
        crate::call::leave();
        self.leave(kilo);
        Some(Message { data: self.outbox.data, kind: self.outbox.kind, crc: self.outbox.crc })
    }

    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, distance: f64) {
        let e = match self.enter(kilo.ticks()) {
            Ok(e) => e,
            Err(f) => return self.fail(f, kilo),
        };
        let mut m = CMessage { data: message.data, kind: message.kind, crc: message.crc };
        let mm = (distance * 10.0).ceil().clamp(0.0, u16::MAX as f64) as u16;
        crate::call::enter(self.uid, crate::call::Callback::MessageRx, kilo.ticks());
        // SAFETY: entered above; `m` lives through the call.
        unsafe { (e.rx)(&mut m, mm) };
        crate::call::leave();
        self.leave(kilo);
    }

    fn observed_state(&self) -> u8 {
        self.led_states[self.led.code() as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_check_names_the_first_size_or_offset_that_differs() {
        let rust: Vec<u32> = LAYOUT.iter().map(|&(_, v)| v as u32).collect();
        assert_eq!(check_layout(&rust), Ok(()));
        let mut wrong = rust.clone();
        wrong[8] += 2;
        let item = "offsetof(kilobee_robot, soft)".to_string();
        let expect = KilolibError::Layout { item, c: u64::from(rust[8]) + 2, rust: u64::from(rust[8]) };
        assert_eq!(check_layout(&wrong), Err(expect));
        let e = check_layout(&rust[..17]).unwrap_err();
        assert!(matches!(e, KilolibError::Layout { c: 17, rust: 18, .. }), "{e}");
    }
}
