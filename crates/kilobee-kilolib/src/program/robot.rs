//! One robot running a C program: its own memory image, booted as on the
//! robot (`main` with its image resident, then `setup`), every call into the
//! program marked with [`crate::call`], and its motors, LED, detections,
//! serial lines and botinfo read back from its image.

use std::alloc::{Layout, alloc_zeroed, dealloc, handle_alloc_error};
use std::mem::size_of;
use std::sync::Arc;

use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::controller::{Controller, Kilo, Led, Message, Motion};
use kilobee_kilobots::record::{Fault, Recorded};
use rand::Rng;

use super::instance::{self, Instance, ThreadId};
use super::layout::{self, CMessage, Host};
use super::serial::{self, Serial};
use super::Program;
use crate::KilolibError;
use crate::call::{self, Callback};
use crate::motors::Calibration;

/// The longest botinfo text kept, bytes.
pub const BOTINFO_MAX: usize = 4096;

/// A robot's memory, allocated apart from the robot (the loaded copy and
/// the C side keep its addresses): its host state, its user data (when kept
/// out of the swap) and its image (the swapped spans, one after another).
struct Memory {
    block: *mut u8,
    layout: Layout,
    host: *mut Host,
    userdata: *mut u8,
    image: *mut u64,
}

impl Memory {
    /// A robot's memory as the program boots: the boot image of `inst`.
    fn new(program: &Program, inst: &Instance) -> Self {
        let host_bytes = size_of::<Host>().next_multiple_of(64);
        let userdata_bytes = program.redirect.map_or(0, |(_, n)| n.next_multiple_of(64));
        let words = inst.words();
        let size = host_bytes + userdata_bytes + 8 * words.max(1);
        let layout = Layout::from_size_align(size, 64).expect("a robot's memory is a few KB");
        // SAFETY: a non-zero size.
        let block = unsafe { alloc_zeroed(layout) };
        if block.is_null() {
            handle_alloc_error(layout);
        }
        // SAFETY: the three parts lie within the block.
        let (host, userdata, image) =
            unsafe { (block.cast::<Host>(), block.add(host_bytes), block.add(host_bytes + userdata_bytes).cast::<u64>()) };
        if let (Some((_, n)), Some((_, u, _))) = (program.redirect, program.image.userdata) {
            let at = (u - program.image.start) as usize;
            // SAFETY: the user data's bytes of the boot image, into its part.
            unsafe { std::ptr::copy_nonoverlapping(inst.boot[at..at + n].as_ptr(), userdata, n) };
        }
        inst.boot_into(image);
        Memory { block, layout, host, userdata, image }
    }
}

impl Drop for Memory {
    fn drop(&mut self) {
        // SAFETY: allocated in `new` with this layout, freed once here.
        unsafe { dealloc(self.block, self.layout) };
    }
}

/// Where a booted robot runs: the thread and its copy of the library.
struct Bound {
    thread: ThreadId,
    instance: *const Instance,
    memory: Memory,
}

/// One robot running a C program.
pub struct CRobot {
    program: Arc<Program>,
    /// Set at boot; `None` before, or after a fault.
    bound: Option<Bound>,
    /// Why the program stopped working on this robot (it then stands still).
    fault: Option<KilolibError>,
    serial: Serial,
    /// Seconds per loop, for the 31 Hz `kilo_ticks`.
    loop_s: f64,
    /// Observed state of each LED colour: off, red, green, blue, white.
    led_states: [u8; 5],
    led: Led,
    uid: u32,
    initial: u8,
    calibration: Calibration,
    /// The outputs word (`left`, `right`, `color`, `flags`) last seen.
    outputs: u32,
    /// The flags the program set (botinfo, obstacles).
    flags: u8,
    /// Whether whole serial lines wait in `serial`.
    printed: bool,
    /// `kilo_ticks` of the loop `ticks_at`.
    ticks_at: u64,
    ticks: u32,
    /// The last detection the program reported, until the recorder takes it.
    detection: Option<Detection>,
}

// SAFETY: the robot owns its image and serial buffers; the only thread-bound
// thing it holds is the pointer to the copy of the library it booted in,
// tagged with that thread's ThreadId. ThreadIds are never reused within a
// process, and the pointer is dereferenced only on the thread with that id
// (where the copy lives until the thread ends); on any other thread the robot
// reports KilolibError::ForeignThread instead.
unsafe impl Send for CRobot {}

impl Drop for CRobot {
    fn drop(&mut self) {
        let Some(bound) = self.bound.take() else { return };
        if bound.thread == instance::this_thread() {
            // SAFETY: this thread's copy, alive while the thread is; the image
            // is going away, so the region becomes nobody's.
            unsafe { (*bound.instance).release(bound.memory.image) };
        } else {
            // The copy on the robot's thread may still hold the image's
            // address (and its image the serial buffers'): leave them be.
            std::mem::forget(bound.memory);
            std::mem::replace(&mut self.serial, Serial::new()).leak();
        }
    }
}

impl CRobot {
    /// A robot of `program` whose `kilo_ticks` follow loops of `loop_s` s and
    /// whose camera state is `led_states` for an LED off, red, green, blue or
    /// white. It boots in [`Controller::setup`].
    pub fn new(program: Arc<Program>, loop_s: f64, led_states: [u8; 5]) -> Self {
        CRobot {
            program,
            bound: None,
            fault: None,
            serial: Serial::new(),
            loop_s,
            led_states,
            led: Led::Off,
            uid: 0,
            initial: 0,
            calibration: Calibration::NOMINAL,
            outputs: 0,
            flags: 0,
            printed: false,
            ticks_at: u64::MAX,
            ticks: 0,
            detection: None,
        }
    }

    /// Starts the robot in `state` (what `kilobee_initial_state()` returns).
    pub fn with_initial_state(mut self, state: u8) -> Self {
        self.initial = state;
        self
    }

    /// Whether the program set Kilombo's `obstacles` callback (kilobee's arena
    /// wall replaces it); known after `setup`.
    pub fn obstacles_callback(&self) -> bool {
        self.flags & layout::OBSTACLES != 0
    }

    /// The robot's calibrated duties (drawn at `setup`).
    pub fn calibration(&self) -> Calibration {
        self.calibration
    }

    /// The bytes of the program's global `name` in this robot's memory
    /// (`None` before boot, for no such variable, or on another thread than
    /// the robot's).
    pub fn global(&self, name: &str) -> Option<Vec<u8>> {
        let &(address, size) = self.program.image.symbols.get(name)?;
        let b = self.bound.as_ref()?;
        if let (Some((_, n)), Some((_, u, _))) = (self.program.redirect, self.program.image.userdata)
            && address >= u
            && address as usize + size <= u as usize + n
        {
            // SAFETY: within the robot's user data.
            let at = unsafe { b.memory.userdata.add((address - u) as usize) };
            // SAFETY: size bytes of the user data.
            return Some(unsafe { std::slice::from_raw_parts(at, size) }.to_vec());
        }
        if b.thread != instance::this_thread() {
            return None;
        }
        // SAFETY: this thread's copy, alive while the thread is.
        let inst = unsafe { &*b.instance };
        inst.read(b.memory.image, (address - self.program.image.start) as usize, size)
    }

    /// The robot's user data (Kilombo's `*mydata`, `kilobee_userdata`), for
    /// inspection; empty when the program registers none.
    pub fn userdata(&self) -> Vec<u8> {
        self.global("kilobee_userdata").unwrap_or_default()
    }

    /// Keeps `e` as the robot's fault ([`Recorded::fault`]) and stops it: the
    /// controller's calls cannot return errors.
    #[cold]
    fn fail(&mut self, e: KilolibError, kilo: &mut Kilo) {
        self.fault.get_or_insert(e);
        kilo.set_motion(Motion::Stop);
    }

    /// This robot's copy of the program with its image resident, or `None`
    /// (and the robot stopped) when it cannot run here.
    #[inline]
    fn resident(&mut self, kilo: &mut Kilo) -> Option<&'static Instance> {
        let b = self.bound.as_ref()?;
        if b.thread != instance::this_thread() {
            return self.foreign(kilo);
        }
        // SAFETY: this thread's copy, which lives until the thread ends (the
        // 'static stands for that: the reference is used within the call).
        let inst: &'static Instance = unsafe { &*b.instance };
        // SAFETY: the image is this robot's, of the copy's length; the robot
        // touches it only through the copy while it is resident.
        unsafe { inst.make_resident(b.memory.image) };
        Some(inst)
    }

    #[cold]
    fn foreign(&mut self, kilo: &mut Kilo) -> Option<&'static Instance> {
        self.fail(KilolibError::ForeignThread { robot: self.uid }, kilo);
        None
    }

    /// `kilo_ticks` at loop `loops` (before any `delay`).
    #[inline]
    fn ticks(&mut self, loops: u64) -> u32 {
        if loops != self.ticks_at {
            self.ticks_at = loops;
            let ticks = loops as f64 * self.loop_s * 31.0;
            // Truncated as `as u32` would, without its saturation: a run
            // never reaches 2^32 ticks (4.4 years).
            self.ticks = if (0.0..4.0e9).contains(&ticks) {
                // SAFETY: finite and within u32.
                unsafe { ticks.to_int_unchecked::<u32>() }
            } else {
                ticks as u32
            };
        }
        self.ticks
    }

    /// The robot's host state.
    #[inline]
    fn host(&self) -> *mut Host {
        self.bound.as_ref().map_or(std::ptr::null_mut(), |b| b.memory.host)
    }

    /// Reads motors, LED and flags after a call.
    #[inline]
    fn after(&mut self, kilo: &mut Kilo) {
        let host = self.host();
        // SAFETY: the robot's host state (booted: `call` ran); OUTPUTS is the
        // 4-aligned offset of left, right, color, flags.
        let word = unsafe { host.cast::<u8>().add(layout::OUTPUTS).cast::<u32>().read() };
        if word != self.outputs {
            self.changed(word, host, kilo);
        }
    }

    /// The outputs changed: the new motion, LED, detection and flags.
    fn changed(&mut self, word: u32, host: *mut Host, kilo: &mut Kilo) {
        let [left, right, color, flags] = word.to_le_bytes();
        let [old_left, old_right, old_color, _] = self.outputs.to_le_bytes();
        if (left, right) != (old_left, old_right) {
            kilo.set_motion(self.calibration.motion(left, right));
        }
        if color != old_color {
            self.led = led_of(color);
            kilo.set_led(self.led);
        }
        let mut flags = flags;
        // SAFETY: the robot's host state, and no call runs.
        let host = unsafe { &mut *host };
        if flags & layout::DETECTION != 0 {
            let per_site = host.per_site[..usize::from(host.detection_sites.min(8))].iter().map(|&c| u32::from(c));
            self.detection = Some(Detection {
                window: u64::from(host.detection_window),
                detected: u32::from(host.detected),
                per_site: per_site.collect(),
            });
        }
        if flags & layout::SERIAL != 0 {
            self.printed = true;
        }
        flags &= !(layout::DETECTION | layout::SERIAL);
        host.flags = flags;
        self.flags |= flags;
        self.outputs = u32::from_le_bytes([left, right, color, flags]);
    }

    /// Runs `f` as callback `callback` of this robot at loop `loops`: marked
    /// for crash handlers and watchdogs, outputs read back after.
    #[inline]
    fn call<T>(
        &mut self,
        kilo: &mut Kilo,
        callback: Callback,
        f: impl FnOnce(&Instance, u32) -> T,
    ) -> Option<T> {
        let loops = kilo.ticks();
        let t = self.ticks(loops);
        let inst = self.resident(kilo)?;
        call::enter(self.uid, callback, loops);
        let out = f(inst, t);
        call::leave();
        self.after(kilo);
        Some(out)
    }

    /// Binds the robot to this thread's copy of the program and boots it:
    /// its image from the boot image, kilolib's EEPROM values, then `main`.
    fn boot(&mut self, kilo: &mut Kilo) -> Result<(), KilolibError> {
        self.uid = kilo.uid();
        let seed = kilo.rng().next_u64();
        self.calibration = Calibration::draw(kilo.rng());
        let p = &self.program;
        let instance = instance::for_this_thread(&p.library, &p.image, &p.spans)?;
        // SAFETY: just found or loaded on this thread, alive while it is.
        let memory = Memory::new(p, unsafe { &*instance });
        // SAFETY: the robot's own host state, not yet seen by the program.
        unsafe {
            let host = &mut *memory.host;
            (host.soft, host.hard) = ((seed as u32) | 1, ((seed >> 32) as u32) | 1);
            host.initial = self.initial;
            (host.sink, host.line) = (self.serial.sink(), self.serial.line());
            host.emit = Some(serial::emit);
        }
        let (host, userdata) = (memory.host, memory.userdata);
        self.bound = Some(Bound { thread: instance::this_thread(), instance, memory });
        let redirect = self.program.redirect;
        let (uid, calibration) = (self.uid as u16, self.calibration.packed());
        let Some(inst) = self.resident(kilo) else { return Ok(()) };
        // SAFETY: the robot's image is resident: its mydata slot (an aligned
        // pointer of the region) gets the robot's own user data, and boot
        // gets its host state, which outlives every call.
        unsafe {
            if let Some((offset, _)) = redirect {
                inst.region().add(offset).cast::<*mut u8>().write(userdata);
            }
            (inst.entry.boot)(host, uid, calibration);
        }
        // SAFETY: booted above: main runs with this robot's image resident.
        self.call(kilo, Callback::Main, |i, t| unsafe { (i.entry.main)(t) });
        Ok(())
    }
}

impl Recorded for CRobot {
    /// What the program last reported with `kilobee_report_detection`.
    fn detection(&mut self) -> Option<Detection> {
        self.detection.take()
    }

    /// Why the program cannot run on this robot, if so.
    fn fault(&mut self) -> Option<Fault> {
        self.fault.clone().map(|e| Box::new(e) as Fault)
    }

    fn serial(&mut self, lines: &mut Vec<String>) {
        if self.printed {
            self.printed = false;
            // SAFETY: no call into the program runs now.
            unsafe { self.serial.drain_into(lines) };
        }
    }

    fn botinfo(&mut self) -> Option<String> {
        if self.flags & layout::BOTINFO == 0 || self.fault.is_some() {
            return None;
        }
        let loops = self.ticks_at;
        let t = self.ticks;
        let b = self.bound.as_ref()?;
        if b.thread != instance::this_thread() {
            self.fault.get_or_insert(KilolibError::ForeignThread { robot: self.uid });
            return None;
        }
        // SAFETY: as in `resident`.
        let inst: &Instance = unsafe { &*b.instance };
        // SAFETY: as in `resident`.
        unsafe { inst.make_resident(b.memory.image) };
        call::enter(self.uid, Callback::Botinfo, loops);
        // SAFETY: the image is resident; the result is NUL-terminated text in
        // the program's memory, or NULL.
        let text = unsafe { (inst.entry.botinfo)(t) };
        let text = (!text.is_null()).then(|| {
            // SAFETY: read up to its NUL, at most BOTINFO_MAX bytes.
            let bytes = unsafe { bounded(text.cast::<u8>(), BOTINFO_MAX) };
            String::from_utf8_lossy(bytes).into_owned()
        });
        call::leave();
        text
    }
}

thread_local! {
    /// The message last checked on this thread and whether it was intact:
    /// the medium hands one broadcast to every receiver in turn.
    static CHECKED: std::cell::Cell<Option<(Message, bool)>> = const { std::cell::Cell::new(None) };
}

/// Whether `m`'s checksum matches ([`Message::is_intact`]), computed once
/// for consecutive deliveries of the same message.
#[inline]
fn intact(m: &Message) -> bool {
    CHECKED.with(|c| match c.get() {
        Some((last, ok)) if last == *m => ok,
        _ => {
            let ok = m.is_intact();
            c.set(Some((*m, ok)));
            ok
        }
    })
}

/// The bytes at `p` up to a NUL or `max` bytes.
///
/// # Safety
///
/// `p` points to text ending with a NUL or at least `max` bytes long.
unsafe fn bounded<'a>(p: *const u8, max: usize) -> &'a [u8] {
    let mut n = 0;
    // SAFETY: as the caller promises.
    while n < max && unsafe { *p.add(n) } != 0 {
        n += 1;
    }
    // SAFETY: the n bytes were just read.
    unsafe { std::slice::from_raw_parts(p, n) }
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
        if let Err(e) = self.boot(kilo) {
            return self.fail(e, kilo);
        }
        // SAFETY: the image is resident within `call`.
        self.call(kilo, Callback::Setup, |i, t| unsafe { (i.entry.setup)(t) });
    }

    #[inline]
    fn tick(&mut self, kilo: &mut Kilo) {
        // SAFETY: the image is resident within `call`.
        self.call(kilo, Callback::Loop, |i, t| unsafe { (i.entry.loop_fn)(t) });
    }

    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        // SAFETY: the image is resident within `call`; a non-null result
        // points to a message_t (12 bytes, its layout checked on load).
        let m = self.call(kilo, Callback::MessageTx, |i, t| unsafe {
            let m = (i.entry.tx)(t);
            (!m.is_null()).then(|| m.read_unaligned())
        })??;
        // The medium sends every message it is given.
        // SAFETY: the image is resident within `call`.
        self.call(kilo, Callback::MessageTxSuccess, |i, t| unsafe { (i.entry.tx_success)(t) });
        Some(Message { data: m.data, kind: m.kind, crc: m.crc })
    }

    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, distance: f64) {
        // kilolib's firmware drops what fails its checksum and keeps system
        // messages (from BOOT on) to itself.
        if message.kind >= 0x80 || !intact(message) {
            return;
        }
        let mut m = CMessage { data: message.data, kind: message.kind, crc: message.crc };
        let mm = (distance * 10.0).ceil().clamp(0.0, f64::from(u16::MAX)) as u16;
        // SAFETY: the image is resident within `call`; `m` lives through it.
        self.call(kilo, Callback::MessageRx, |i, t| unsafe { (i.entry.rx)(t, &mut m, mm) });
    }

    fn observed_state(&self) -> u8 {
        self.led_states[self.led.code() as usize]
    }
}
