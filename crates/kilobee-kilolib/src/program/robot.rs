//! One robot running a C program: its own memory, booted as on the robot
//! (`main` with its image resident, then `setup`), every call into the
//! program marked with [`crate::call`], and its motors, LED, detections,
//! serial lines and botinfo read back from its host state.

use std::sync::Arc;

use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::checkpoint::Checkpoint;
use kilobee_kilobots::controller::{Controller, Kilo, Led, Message, Motion, Reception};
use kilobee_kilobots::record::{Fault, Recorded, colour_class};
use rand::Rng;

use super::Program;
use super::instance::{self, Instance, ThreadId};
use super::layout::{self, CMessage, Host};
use super::memory::Memory;
use super::serial::{self, Serial, SerialSaved};
use crate::KilolibError;
use crate::call::{self, Callback};
use crate::motors::Calibration;

/// The longest botinfo text kept, bytes.
pub const BOTINFO_MAX: usize = 4096;

/// One robot running a C program.
// What every call reads, in one cache line (repr(C) keeps the order); the
// rest apart.
#[repr(C)]
pub struct CRobot {
    /// The thread the robot booted on (0 before boot, or when it could not).
    thread: ThreadId,
    /// That thread's copy of the program, and the robot's image (its host
    /// state follows at the copy's `host_at`).
    instance: *const Instance,
    image: *mut u64,
    /// Seconds per loop, for the 31 Hz `kilo_ticks`.
    loop_s: f64,
    /// `kilo_ticks` of the loop `ticks_at` (before any `delay`): the robot's
    /// own clock when the emulator keeps one, else [`ticks_of`] the loop.
    ticks_at: u64,
    ticks: u32,
    /// The outputs word (`left`, `right`, `color`, `flags`) last seen.
    outputs: u32,
    uid: u32,
    /// The camera's colour class of the program's `RGB` byte
    /// ([`kilobee_kilobots::record::colour_class`]).
    class: u8,
    /// Whether whole serial lines wait in the serial buffers.
    printed: bool,
    /// The flags the program set (botinfo, obstacles).
    flags: u8,
    initial: u8,
    /// Observed state of each colour class ([`kilobee_kilobots::record::COLOURS`]).
    led_states: [u8; 8],
    cold: Box<Cold>,
}

/// What calls rarely touch.
struct Cold {
    program: Arc<Program>,
    calibration: Calibration,
    /// The robot's memory (owned here; `CRobot` keeps its hot pointers).
    memory: Option<Memory>,
    serial: Serial,
    /// Why the program stopped working on this robot (it then stands still).
    fault: Option<KilolibError>,
    /// The last detection the program reported, until the recorder takes it.
    detection: Option<Detection>,
}

impl Drop for CRobot {
    fn drop(&mut self) {
        if self.thread == 0 {
            return;
        }
        if self.thread == instance::this_thread() {
            // SAFETY: this thread's copy, alive while the thread is.
            let inst = unsafe { &*self.instance };
            inst.robots.set(inst.robots.get().saturating_sub(1));
            inst.release(self.image);
        } else if let Some(memory) = self.cold.memory.take() {
            // The copy on the robot's thread may still hold its image as the
            // resident one (and save into it): leave the memory allocated.
            std::mem::forget(memory);
        }
    }
}

// SAFETY: the robot owns its memory and serial buffers (a loaded copy keeps
// the address of the resident robot's image, which stays allocated: released
// when the robot is dropped on its thread, never freed when dropped on
// another); the only thread-bound thing it holds is the pointer
// to the copy of the library it booted in, tagged with that thread's number.
// Numbers are never reused within a process, and the pointer is dereferenced
// only on the thread with that number (where the copy lives until the thread
// ends); on any other thread the robot reports KilolibError::ForeignThread.
unsafe impl Send for CRobot {}

impl CRobot {
    /// A robot of `program` whose `kilo_ticks` follow loops of `loop_s` s and
    /// whose camera state is `led_states[class]` for the colour class its
    /// LED shows (off, red, green, blue, white, yellow, magenta, cyan:
    /// [`kilobee_kilobots::record::COLOURS`]). It boots in [`Controller::setup`].
    pub fn new(program: Arc<Program>, loop_s: f64, led_states: [u8; 8]) -> Self {
        let cold = Cold {
            program,
            calibration: Calibration::NOMINAL,
            memory: None,
            serial: Serial::new(),
            fault: None,
            detection: None,
        };
        CRobot {
            thread: 0,
            instance: std::ptr::null(),
            image: std::ptr::null_mut(),
            loop_s,
            ticks_at: u64::MAX,
            ticks: 0,
            outputs: 0,
            uid: 0,
            class: 0,
            printed: false,
            flags: 0,
            initial: 0,
            led_states,
            cold: Box::new(cold),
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

    /// The program this robot runs.
    pub fn program(&self) -> &Arc<Program> {
        &self.cold.program
    }

    /// The robot's calibrated duties (drawn at `setup`).
    pub fn calibration(&self) -> Calibration {
        self.cold.calibration
    }

    /// The bytes of the program's global `name` in this robot's memory
    /// (`None` before boot, for no such variable, or on another thread than
    /// the robot's).
    pub fn global(&self, name: &str) -> Option<Vec<u8>> {
        let p = &self.cold.program;
        let &(address, size) = p.image.symbols.get(name)?;
        let memory = self.cold.memory.as_ref()?;
        if let (Some((_, n)), Some((_, u, _))) = (p.redirect, p.image.userdata)
            && address >= u
            && address as usize + size <= u as usize + n
        {
            // SAFETY: size bytes within the robot's user data.
            let bytes = unsafe { std::slice::from_raw_parts(memory.userdata.add((address - u) as usize), size) };
            return Some(bytes.to_vec());
        }
        if self.thread != instance::this_thread() {
            return None;
        }
        // SAFETY: this thread's copy, alive while the thread is.
        let inst = unsafe { &*self.instance };
        let offset = (address - p.image.start) as usize;
        let at = inst.image_offset(offset, size)?;
        if inst.is_resident(memory.image) {
            return Some(inst.region_bytes(offset, size));
        }
        // SAFETY: size bytes of the robot's image (its buffer holds it while
        // not resident).
        Some(unsafe { std::slice::from_raw_parts(memory.image.cast::<u8>().add(at), size) }.to_vec())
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
        self.cold.fault.get_or_insert(e);
        kilo.set_motion(Motion::Stop);
    }

    /// This robot's copy of the program with its image resident, or `None`
    /// (and the robot stopped) when it cannot run here.
    #[inline]
    fn resident(&mut self, kilo: &mut Kilo) -> Option<&'static Instance> {
        if self.thread != instance::this_thread() {
            return self.elsewhere(kilo);
        }
        // SAFETY: this thread's copy, which lives until the thread ends (the
        // 'static stands for that: the reference is used within the call).
        let inst: &'static Instance = unsafe { &*self.instance };
        // SAFETY: the image is this robot's, of the copy's length.
        unsafe { inst.make_resident(self.image) };
        Some(inst)
    }

    /// Not booted here: before boot (or after a failed boot) nothing runs;
    /// booted on another thread, a fault.
    #[cold]
    fn elsewhere(&mut self, kilo: &mut Kilo) -> Option<&'static Instance> {
        if self.thread != 0 {
            self.fail(KilolibError::ForeignThread { robot: self.uid }, kilo);
        }
        None
    }

    /// `kilo_ticks` now (before any `delay`): the robot's own clock when the
    /// emulator keeps one, else those of loop `loops`. A robot runs under one
    /// model: the two are not mixed.
    #[inline]
    fn ticks(&mut self, loops: u64, clock: Option<u32>) -> u32 {
        if let Some(t) = clock {
            (self.ticks_at, self.ticks) = (loops, t);
        } else if loops != self.ticks_at {
            self.ticks_at = loops;
            self.ticks = if self.thread == 0 {
                ticks_of(loops, self.loop_s)
            } else {
                // SAFETY: booted: the copy lives while its thread does, and a
                // call on another thread stops before using the ticks.
                unsafe { (*self.instance).ticks(loops, self.loop_s) }
            };
        }
        self.ticks
    }

    /// The robot's host state, right after its image in its memory.
    #[inline]
    fn host(&self, inst: &Instance) -> *mut Host {
        self.image.cast::<u8>().wrapping_add(inst.host_at).cast()
    }

    /// Reads motors, LED and flags after a call.
    #[inline]
    fn after(&mut self, inst: &Instance, kilo: &mut Kilo) {
        // SAFETY: the robot's host state (booted: a call ran); OUTPUTS is the
        // 4-aligned offset of left, right, color, flags.
        let word = unsafe { self.host(inst).cast::<u8>().add(layout::OUTPUTS).cast::<u32>().read() };
        if word != self.outputs {
            self.changed(word, self.host(inst), kilo);
        }
    }

    /// The outputs changed: the new motion, LED, detection and flags.
    #[cold]
    fn changed(&mut self, word: u32, host: *mut Host, kilo: &mut Kilo) {
        let [left, right, color, mut flags] = word.to_le_bytes();
        let [old_left, old_right, old_color, _] = self.outputs.to_le_bytes();
        if (left, right) != (old_left, old_right) {
            kilo.set_motion(self.cold.calibration.motion(left, right));
        }
        if color != old_color {
            self.class = colour_class(color);
            kilo.set_led(led_of(color));
        }
        // SAFETY: the robot's host state, and no call runs.
        let host = unsafe { &mut *host };
        if flags & layout::PRINTED != 0 {
            // What this callback printed lengthens the robot's loop (robot
            // model). SAFETY: no call runs.
            let (lines, bytes) = unsafe { self.cold.serial.take_printed() };
            kilo.printed(lines, bytes);
        }
        if flags & layout::DETECTION != 0 {
            let per_site = host.per_site[..usize::from(host.detection_sites.min(8))].iter().map(|&c| u32::from(c));
            self.cold.detection = Some(Detection {
                window: u64::from(host.detection_window),
                detected: u32::from(host.detected),
                per_site: per_site.collect(),
            });
        }
        self.printed |= flags & layout::SERIAL != 0;
        flags &= !(layout::DETECTION | layout::SERIAL | layout::PRINTED);
        host.flags = flags;
        self.flags |= flags;
        self.outputs = u32::from_le_bytes([left, right, color, flags]);
    }

    /// Runs `f` as callback `callback` of this robot: its image resident,
    /// the call marked for crash handlers and
    /// watchdogs, the outputs read back after.
    #[inline]
    fn call<T>(&mut self, kilo: &mut Kilo, callback: Callback, f: impl FnOnce(&Instance, u32) -> T) -> Option<T> {
        let loops = kilo.ticks();
        let t = self.ticks(loops, kilo.clock_ticks());
        let inst = self.resident(kilo)?;
        call::enter(self.uid, callback, loops);
        let out = f(inst, t);
        call::leave();
        self.after(inst, kilo);
        Some(out)
    }

    /// Binds the robot to this thread's copy of the program and boots it:
    /// its memory from the boot image, kilolib's EEPROM values (the motor
    /// duties and, under the robot model, the distance calibration), then
    /// `main`.
    fn boot(&mut self, kilo: &mut Kilo) -> Result<(), KilolibError> {
        self.uid = kilo.uid();
        let ir = kilo.calibration().copied();
        let seed = kilo.rng().next_u64();
        let cold = &mut *self.cold;
        cold.calibration = Calibration::draw(kilo.rng());
        let p = &cold.program;
        let instance = instance::for_this_thread(&p.library, &p.image, &p.spans)?;
        // SAFETY: just found or loaded on this thread, alive while it is.
        let memory = Memory::new(p, unsafe { &*instance });
        if let Some(ir) = ir {
            // SAFETY: as above.
            let inst = unsafe { &*instance };
            let high = tables(p, inst, &memory, "kilo_irhigh", &ir.high);
            let low = tables(p, inst, &memory, "kilo_irlow", &ir.low);
            // SAFETY: nothing of the program ran yet; the image's tables are
            // where the region holds them during calls.
            unsafe { cold.serial.calibrate(ir, high.zip(low)) };
        }
        // SAFETY: the robot's own host state, not yet seen by the program.
        unsafe {
            let host = &mut *memory.host;
            (host.soft, host.hard) = ((seed as u32) | 1, ((seed >> 32) as u32) | 1);
            host.initial = self.initial;
            (host.sink, host.line) = (cold.serial.sink(), cold.serial.line());
            host.emit = Some(serial::emit);
        }
        let host = memory.host;
        // SAFETY: as above.
        let robots = unsafe { &(*instance).robots };
        robots.set(robots.get() + 1);
        (self.instance, self.image) = (instance, memory.image);
        cold.memory = Some(memory);
        self.thread = instance::this_thread();
        let (uid, calibration) = (self.uid as u16, cold.calibration.packed());
        let inst = self.resident(kilo).expect("booted on this thread");
        // SAFETY: the robot's image is resident; boot gets its host state,
        // which outlives every call.
        unsafe { (inst.entry.boot)(host, uid, calibration) };
        // SAFETY: booted above: main runs with this robot's image resident.
        self.call(kilo, Callback::Main, |i, t| unsafe { (i.entry.main)(t) });
        Ok(())
    }
}

impl Recorded for CRobot {
    const PRINTS: bool = true;

    /// What the program last reported with `kilobee_report_detection`.
    fn detection(&mut self) -> Option<Detection> {
        self.cold.detection.take()
    }

    /// Why the program cannot run on this robot, if so.
    fn fault(&mut self) -> Option<Fault> {
        self.cold.fault.clone().map(|e| Box::new(e) as Fault)
    }

    /// The colour class of the program's `RGB` byte, mixes included.
    #[inline]
    fn colour(&self) -> Option<u8> {
        Some(self.class)
    }

    #[inline]
    fn serial(&mut self, lines: &mut Vec<String>) {
        if self.printed {
            self.printed = false;
            // SAFETY: no call into the program runs now.
            unsafe { self.cold.serial.drain_into(lines) };
        }
    }

    fn botinfo(&mut self) -> Option<String> {
        if self.flags & layout::BOTINFO == 0 || self.cold.fault.is_some() {
            return None;
        }
        if self.thread != instance::this_thread() {
            self.cold.fault.get_or_insert(KilolibError::ForeignThread { robot: self.uid });
            return None;
        }
        // SAFETY: as in `resident`.
        let inst: &Instance = unsafe { &*self.instance };
        // SAFETY: as in `resident`.
        unsafe { inst.make_resident(self.image) };
        call::enter(self.uid, Callback::Botinfo, self.ticks_at);
        // SAFETY: the image is resident; the result is NUL-terminated text in
        // the program's memory, or NULL.
        let text = unsafe { (inst.entry.botinfo)(self.ticks) };
        let text = (!text.is_null()).then(|| {
            // SAFETY: read up to its NUL, at most BOTINFO_MAX bytes.
            let bytes = unsafe { bounded(text.cast::<u8>(), BOTINFO_MAX) };
            String::from_utf8_lossy(bytes).into_owned()
        });
        call::leave();
        text
    }
}

/// A C robot's state, saved ([`Checkpoint::save`]): its memory block
/// (image, host state, user data) and what the Rust side keeps of it.
#[derive(Debug, Clone)]
pub struct CRobotSaved {
    /// The block's bytes; `None` before boot (or when it could not boot).
    block: Option<Vec<u8>>,
    serial: SerialSaved,
    ticks_at: u64,
    ticks: u32,
    outputs: u32,
    class: u8,
    printed: bool,
    flags: u8,
    calibration: Calibration,
    fault: Option<KilolibError>,
    detection: Option<Detection>,
}

impl CRobot {
    /// Whether the robot booted on another thread than this one (it then
    /// cannot be saved or restored here: its image may be resident there).
    fn foreign(&self) -> bool {
        self.thread != 0 && self.thread != instance::this_thread()
    }

    /// Moves the robot's image out of the loaded program into its memory
    /// block, which then holds its whole state.
    fn evict(&self) {
        if self.thread != 0 {
            // SAFETY: booted on this thread (checked by the callers): the
            // copy lives while the thread does; the image is this robot's.
            unsafe { (*self.instance).evict(self.image) };
        }
    }
}

impl Checkpoint for CRobot {
    type Saved = CRobotSaved;

    /// On another thread than the robot's, nothing of its memory can be
    /// read: the robot stops with [`KilolibError::ForeignThread`] (its
    /// [`Recorded::fault`]).
    fn save(&mut self) -> CRobotSaved {
        let block = if self.foreign() {
            self.cold.fault.get_or_insert(KilolibError::ForeignThread { robot: self.uid });
            None
        } else {
            self.evict();
            self.cold.memory.as_ref().map(|m| m.bytes().to_vec())
        };
        CRobotSaved {
            block,
            // SAFETY: no call into the program runs now.
            serial: unsafe { self.cold.serial.save() },
            ticks_at: self.ticks_at,
            ticks: self.ticks,
            outputs: self.outputs,
            class: self.class,
            printed: self.printed,
            flags: self.flags,
            calibration: self.cold.calibration,
            fault: self.cold.fault.clone(),
            detection: self.cold.detection.clone(),
        }
    }

    /// Writes the saved block back over the robot's own (so the program's
    /// pointers into it stay valid). On another thread, as [`CRobot::save`].
    fn restore(&mut self, saved: &CRobotSaved) {
        if self.foreign() {
            self.cold.fault.get_or_insert(KilolibError::ForeignThread { robot: self.uid });
            return;
        }
        self.evict();
        if let (Some(memory), Some(block)) = (self.cold.memory.as_mut(), saved.block.as_ref()) {
            memory.put_back(block);
        }
        // SAFETY: no call into the program runs now.
        unsafe { self.cold.serial.restore(&saved.serial) };
        self.ticks_at = saved.ticks_at;
        self.ticks = saved.ticks;
        self.outputs = saved.outputs;
        self.class = saved.class;
        self.printed = saved.printed;
        self.flags = saved.flags;
        self.cold.calibration = saved.calibration;
        self.cold.fault.clone_from(&saved.fault);
        self.cold.detection.clone_from(&saved.detection);
    }

    fn saved_bytes(saved: &CRobotSaved) -> usize {
        std::mem::size_of::<CRobotSaved>() + saved.block.as_ref().map_or(0, Vec::len) + saved.serial.bytes()
    }
}

/// The program's calibration table `name` (kilolib's `kilo_irhigh` or
/// `kilo_irlow`), when it names it: filled with `values` in the robot's
/// image, as kilolib fills it from the EEPROM, and where the variable is
/// during the robot's calls (`estimate_distance` reads it there). `None`
/// when the program does not name it.
fn tables(p: &Program, inst: &Instance, memory: &Memory, name: &str, values: &[u16; 14]) -> Option<*const u16> {
    let bytes = std::mem::size_of_val(values);
    let &(address, size) = p.image.symbols.get(name)?;
    let offset = (address - p.image.start) as usize;
    let at = inst.image_offset(offset, bytes).filter(|_| size == bytes)?;
    // SAFETY: the table's bytes in the robot's image (a span holds them),
    // not resident yet.
    unsafe { std::ptr::copy_nonoverlapping(values.as_ptr().cast::<u8>(), memory.image.cast::<u8>().add(at), bytes) };
    Some(inst.region_at(offset).cast_const().cast())
}

/// `ceil(distance * 10)` in 0..=65535 (0 for NaN), without a call to libm's
/// `ceil` (x86-64's baseline has no rounding instruction).
#[inline]
fn distance_mm(distance: f64) -> u16 {
    let x = distance * 10.0;
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    if x >= f64::from(u16::MAX) {
        return u16::MAX;
    }
    let t = x as u16;
    if f64::from(t) < x { t + 1 } else { t }
}

/// The `distance_measurement_t` a program gets, as `kilobee_rx` takes it
/// (low gain in the low 16 bits, high gain in the high 16): the raw readings
/// under the robot model, else the estimated distance in mm
/// ([`distance_mm`]) in both.
#[inline]
fn packed(reception: &Reception) -> u32 {
    let (low, high) = match reception.measurement {
        Some(m) => (m.low_gain as u16, m.high_gain as u16),
        None => {
            let mm = distance_mm(reception.distance);
            (mm, mm)
        }
    };
    u32::from(low) | (u32::from(high) << 16)
}

/// `floor(loops * loop_s * 31)`: the robots' 31 Hz clock at loop `loops`.
#[inline]
pub fn ticks_of(loops: u64, loop_s: f64) -> u32 {
    (loops as f64 * loop_s * 31.0) as u32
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
        if self.thread != instance::this_thread() {
            self.elsewhere(kilo);
            return;
        }
        let loops = kilo.ticks();
        // SAFETY: this thread's copy, alive while the thread is.
        let inst: &Instance = unsafe { &*self.instance };
        if inst.robots.get() >= instance::PREFETCH_FROM {
            inst.ahead(loops, self.image.cast_const().cast());
        }
        // Booted here: the robot's own clock, or the copy's, with no check for
        // an unbooted robot.
        let t = match kilo.clock_ticks() {
            None => {
                if loops != self.ticks_at {
                    (self.ticks_at, self.ticks) = (loops, inst.ticks(loops, self.loop_s));
                }
                self.ticks
            }
            Some(t) => {
                (self.ticks_at, self.ticks) = (loops, t);
                t
            }
        };
        // SAFETY: the image is this robot's, of the copy's length.
        unsafe { inst.make_resident(self.image) };
        call::enter(self.uid, Callback::Loop, loops);
        // SAFETY: the robot's image is resident.
        unsafe { (inst.entry.loop_fn)(t) };
        call::leave();
        self.after(inst, kilo);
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

    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        // kilolib's firmware drops what fails its checksum and keeps system
        // messages (from BOOT on) to itself.
        if message.kind >= 0x80 || !intact(message) {
            return;
        }
        let mut m = CMessage { data: message.data, kind: message.kind, crc: message.crc };
        let measurement = packed(reception);
        // SAFETY: the image is resident within `call`; `m` lives through it.
        self.call(kilo, Callback::MessageRx, |i, t| unsafe { (i.entry.rx)(t, &mut m, measurement) });
    }

    fn observed_state(&self) -> u8 {
        self.led_states[self.class as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::{Source, build};
    use kilobee_kilobots::params::Params;
    use kilobee_kilobots::record::{COLOURS, Collect, Plan, RecordError, record};
    use kilobee_kilobots::swarm;
    use kilobee_space::Arena;

    /// Robot `i` shows the colour `RGB` byte `i % 8` of a table with one
    /// colour of each class, at mixed intensities.
    const PAINTER: &str = "#include <kilolib.h>
static const uint8_t colours[8] = {
    RGB(0, 0, 0), RGB(2, 0, 0), RGB(0, 1, 0), RGB(0, 0, 3),
    RGB(1, 3, 1), RGB(1, 2, 0), RGB(3, 0, 1), RGB(0, 1, 2),
};
static void setup(void) { set_color(colours[kilo_uid % 8]); }
static void loop(void) {}
int main(void) { kilo_init(); kilo_start(setup, loop); return 0; }
";

    fn painter() -> Arc<Program> {
        let dir = std::env::temp_dir().join(format!("kilobee-kilolib-{}-painter", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("painter.c");
        std::fs::write(&file, PAINTER).unwrap();
        Program::load(&build(&Source { files: vec![file], defines: vec![] }).unwrap().library).unwrap()
    }

    #[test]
    fn the_camera_sees_the_colour_class_and_the_trajectory_the_led() {
        let program = painter();
        let params = Params::default();
        let arena = Arena::new(20.0, 3.3).unwrap();
        let states = [7, 6, 5, 4, 3, 2, 1, 0];
        let mut e =
            swarm::programs(8, &arena, None, &params, 1, 0, |_| CRobot::new(program.clone(), 0.0103, states)).unwrap();
        e.step();
        let leds = [Led::Off, Led::Red, Led::Green, Led::Blue, Led::White, Led::Green, Led::Red, Led::Blue];
        for id in 0..8u32 {
            let k = e.bodies().slot(id);
            let robot = &e.controllers()[k];
            assert_eq!(robot.colour(), Some(id as u8), "robot {id} shows {}", COLOURS[id as usize]);
            assert_eq!(robot.observed_state(), 7 - id as u8);
            assert_eq!(e.leds()[k], leds[id as usize], "robot {id}");
        }
        // A colour mapped beyond the sites is named, with led_states.
        let mut e = swarm::programs(8, &arena, None, &params, 1, 0, |_| {
            CRobot::new(program.clone(), 0.0103, [0, 0, 1, 1, 0, 0, 2, 0])
        })
        .unwrap();
        let err = record(&mut e, &Plan::windows(1, 10, 1), &mut Collect::default()).unwrap_err();
        assert!(matches!(err, RecordError::State { robot: 6, state: 2, sites: 1, colour: Some(6) }), "{err}");
        assert_eq!(
            err.to_string(),
            "robot 6 shows magenta, which led_states maps to state 2, but the model has 1 site: set led_states or add a site"
        );
        // Counted by a camera: one robot per class.
        let mut seen = Collect::default();
        let plan = Plan { camera: true, ..Plan::windows(1, 10, 1) };
        record(&mut e, &plan, &mut seen).unwrap();
        assert_eq!(seen.windows, vec![vec![1; 8]; 2]);
    }

    #[test]
    fn distance_mm_is_the_clamped_ceiling_of_tenths() {
        let ceil = |d: f64| (d * 10.0).ceil().clamp(0.0, f64::from(u16::MAX)) as u16;
        let cases = [
            f64::NAN,
            -1.0,
            -0.05,
            -0.0,
            0.0,
            1e-9,
            0.1,
            0.15,
            3.3,
            6.99999,
            7.0,
            6553.4,
            6553.45,
            6553.5,
            1e9,
            f64::INFINITY,
        ];
        for d in cases.into_iter().chain((0..20_000).map(|i| f64::from(i) * 0.0137)) {
            assert_eq!(distance_mm(d), ceil(d), "distance {d}");
        }
    }
}
