//! Loaded copies of a program's library: one per worker thread, each with
//! its entry points, its writable data (the resident robot image), the boot
//! image taken right after loading, and which robot's image is resident.

use std::cell::{Cell, RefCell};
use std::mem::size_of;
use std::path::{Path, PathBuf};

use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};

use super::image::ImageLayout;
use super::layout::{self, CMessage, Host};
use crate::{KilolibError, cc};

type Boot = unsafe extern "C" fn(*mut Host, u16, u32);
type Call = unsafe extern "C" fn(u32);
type Tx = unsafe extern "C" fn(u32) -> *mut CMessage;
/// `kilobee_rx(t, message, measurement)`: the low-gain reading in the low
/// 16 bits of `measurement`, the high-gain one in the high 16.
type Rx = unsafe extern "C" fn(u32, *mut CMessage, u32);
type Info = unsafe extern "C" fn(u32) -> *const std::ffi::c_char;

/// The host runtime's entry points (`c/host.c`); each takes the robot's
/// `kilo_ticks` before `delay`.
#[derive(Clone, Copy)]
pub struct Entry {
    pub boot: Boot,
    pub main: Call,
    pub setup: Call,
    pub loop_fn: Call,
    pub tx: Tx,
    pub tx_success: Call,
    pub rx: Rx,
    pub botinfo: Info,
}

/// One loaded copy of the library.
pub struct Instance {
    // Kept alive as long as the entry points are used.
    library: Option<Library>,
    pub entry: Entry,
    /// The writable data in memory.
    region: *mut u8,
    /// What a swap copies: (offset, words) of the region.
    spans: Vec<(usize, usize)>,
    /// The spans as the copies run them.
    runs: Box<[Run]>,
    /// The one run, in whole blocks, when the spans are that (a typical
    /// image; it starts the robot's image): a swap then runs no loop.
    one: Option<Run>,
    /// Where a robot's host state starts in its memory (after its image).
    pub host_at: usize,
    /// Cache lines of a robot's memory worth prefetching (at most 8).
    pub lines: usize,
    /// The region as loaded, before any code of the program ran.
    pub boot: Box<[u8]>,
    /// Where `kilobee_userdata` is in this copy (what `mydata` points at
    /// after loading), when the program registers user data.
    pub userdata: Option<*mut u8>,
    /// The buffer of the robot whose image is in the region (null: nobody's,
    /// the region may be overwritten).
    resident: Cell<*mut u64>,
    /// Robots booted in this copy and not dropped: small swarms need no
    /// prefetching.
    pub robots: Cell<usize>,
    /// The last `kilo_ticks` computed: loop, seconds per loop (bits), ticks
    /// (every robot asks once a loop).
    clock: Cell<(u64, u64, u32)>,
    /// The memory of each robot in the order their `loop` ran in the last
    /// loop (`order_loop`), and how many ran so far in this one.
    order: std::cell::UnsafeCell<Vec<usize>>,
    order_loop: Cell<u64>,
    order_at: Cell<usize>,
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

/// A library symbol's address.
///
/// # Safety
///
/// `T` must be the symbol's type (a function pointer type for a function,
/// a pointer for a variable).
unsafe fn symbol<T: Copy>(library: &Library, name: &[u8]) -> Result<T, KilolibError> {
    // SAFETY: the caller names the symbol's type.
    unsafe { library.get::<T>(name).map(|s| *s).map_err(|e| KilolibError::Load { message: e.to_string() }) }
}

impl Instance {
    /// Loads the library at `path` (every symbol bound now), checks the
    /// layout of the structs it shares with Rust, and snapshots its boot
    /// image. No code of the program runs.
    ///
    /// # Errors
    ///
    /// [`KilolibError::Undefined`] when a symbol cannot be bound,
    /// [`KilolibError::Load`] when it cannot be loaded or lacks an entry
    /// point, [`KilolibError::Layout`] when its shared structs differ.
    pub fn open(path: &Path, image: &ImageLayout, spans: &[(usize, usize)]) -> Result<Instance, KilolibError> {
        // SAFETY: the library was built by kilobee from the program and host.c;
        // loading runs only their initialisers.
        let library = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map_err(|e| {
            let message = e.to_string();
            cc::undefined_error(&message, &path.display().to_string()).unwrap_or(KilolibError::Load { message })
        })?;
        // SAFETY: host.c exports exactly these functions and variables with
        // these types; kilobee_layout is an array of kilobee_layout_len u32
        // that lives as long as the library, and so is kilobee_sink_layout.
        let (entry, layout, sink) = unsafe {
            let entry = Entry {
                boot: symbol(&library, b"kilobee_boot\0")?,
                main: symbol(&library, b"kilobee_main\0")?,
                setup: symbol(&library, b"kilobee_setup\0")?,
                loop_fn: symbol(&library, b"kilobee_loop\0")?,
                tx: symbol(&library, b"kilobee_tx\0")?,
                tx_success: symbol(&library, b"kilobee_tx_success\0")?,
                rx: symbol(&library, b"kilobee_rx\0")?,
                botinfo: symbol(&library, b"kilobee_botinfo\0")?,
            };
            let table = |name: &[u8], len: &[u8]| -> Result<Vec<u32>, KilolibError> {
                let len: *const u32 = symbol(&library, len)?;
                let table: *const u32 = symbol(&library, name)?;
                Ok(std::slice::from_raw_parts(table, *len as usize).to_vec())
            };
            (
                entry,
                table(b"kilobee_layout\0", b"kilobee_layout_len\0")?,
                table(b"kilobee_sink_layout\0", b"kilobee_sink_layout_len\0")?,
            )
        };
        layout::check(&layout)?;
        layout::check_sink(&sink)?;
        // The load base: where kilobee_boot is, less its address in the file.
        let base = (entry.boot as usize).wrapping_sub(image.boot as usize);
        let region = base.wrapping_add(image.start as usize) as *mut u8;
        // SAFETY: the region is the library's .data through .bss (from its
        // section headers, in whole words within its last page), mapped
        // writable while the library is loaded.
        let boot = unsafe { std::slice::from_raw_parts(region, image.len) }.into();
        let userdata = image.userdata.map(|(_, u, _)| base.wrapping_add(u as usize) as *mut u8);
        let resident = Cell::new(std::ptr::null_mut());
        let spans = spans.to_vec();
        let mut image_at = 0;
        let runs = spans
            .iter()
            .map(|&(region, words)| {
                let run = Run { region, image: image_at, blocks: words / 2, word: words % 2 == 1 };
                image_at += 8 * words;
                run
            })
            .collect::<Box<[Run]>>();
        let one = match &*runs {
            [run] if !run.word => Some(*run),
            _ => None,
        };
        let host_at = 8 * spans.iter().map(|&(_, n)| n).sum::<usize>();
        let lines = memory_bytes(host_at, image).div_ceil(64).min(8);
        Ok(Instance {
            library: Some(library),
            entry,
            region,
            spans,
            runs,
            one,
            host_at,
            lines,
            boot,
            userdata,
            resident,
            robots: Cell::new(0),
            clock: Cell::new((u64::MAX, 0, 0)),
            order: Default::default(),
            order_loop: Cell::new(u64::MAX),
            order_at: Cell::new(0),
            copy: None,
        })
    }

    /// The address of the region's byte `offset` (where the resident robot's
    /// variable at that offset is during a call).
    pub fn region_at(&self, offset: usize) -> *mut u8 {
        self.region.wrapping_add(offset)
    }

    /// The region's value of the pointer at `offset` (`mydata`).
    pub fn pointer_at(&self, offset: usize) -> *mut u8 {
        // SAFETY: an 8-aligned pointer-sized slot of the region.
        unsafe { self.region.add(offset).cast::<*mut u8>().read() }
    }

    /// Makes `image` (a robot's buffer of the spans' words, the spans one
    /// after another) the resident image: the region's current image is
    /// saved into its robot's buffer and this one copied in, in one pass,
    /// unless it is resident already.
    ///
    /// # Safety
    ///
    /// `image` is valid for that many words and not otherwise accessed
    /// while resident (until [`Instance::release`] or another robot's call
    /// here); the resident buffer is still valid.
    #[inline]
    pub unsafe fn make_resident(&self, image: *mut u64) {
        let current = self.resident.get();
        if current == image {
            return;
        }
        // SAFETY: as the caller promises; the region is the library's own
        // writable data, disjoint from every robot's buffer.
        unsafe {
            if let Some(run) = &self.one
                && !current.is_null()
            {
                swap_blocks(current.cast(), self.region.add(run.region), image.cast(), run.blocks);
            } else if current.is_null() {
                self.copy_in(image);
            } else {
                self.exchange(current, image);
            }
        }
        self.resident.set(image);
    }

    /// Whether `image` is the resident one (its current bytes are then in
    /// the region).
    pub fn is_resident(&self, image: *mut u64) -> bool {
        self.resident.get() == image
    }

    /// Saves the region into `image` if it is resident, and marks the region
    /// as nobody's: the robot's buffer then holds its whole image (a
    /// checkpoint reads or writes it), and its next call copies it in.
    ///
    /// # Safety
    ///
    /// As [`Instance::make_resident`].
    pub unsafe fn evict(&self, image: *mut u64) {
        if self.resident.get() != image {
            return;
        }
        for run in self.runs.iter() {
            // SAFETY: the run lies in the region and in the image.
            unsafe {
                let (from, to) = (self.region.add(run.region), image.cast::<u8>().add(run.image));
                move_blocks(to, from, run.blocks);
                if run.word {
                    let at = 16 * run.blocks;
                    to.add(at).cast::<u64>().write_unaligned(from.add(at).cast::<u64>().read_unaligned());
                }
            }
        }
        self.resident.set(std::ptr::null_mut());
    }

    /// Marks the region as nobody's if `image` is resident (its robot is
    /// going away: nothing is saved).
    pub fn release(&self, image: *mut u64) {
        if self.resident.get() == image {
            self.resident.set(std::ptr::null_mut());
        }
    }

    /// Saves the region into `out` and loads `into` into it, run by run.
    ///
    /// # Safety
    ///
    /// As [`Instance::make_resident`], for both buffers.
    #[inline(always)]
    unsafe fn exchange(&self, out: *mut u64, into: *const u64) {
        for run in self.runs.iter() {
            // SAFETY: the run lies in the region and in both images.
            unsafe {
                let region = self.region.add(run.region);
                let (out, into) = (out.cast::<u8>().add(run.image), into.cast::<u8>().add(run.image));
                move_blocks(out, region, run.blocks);
                move_blocks(region, into, run.blocks);
                if run.word {
                    let at = 16 * run.blocks;
                    out.add(at).cast::<u64>().write_unaligned(region.add(at).cast::<u64>().read_unaligned());
                    region.add(at).cast::<u64>().write_unaligned(into.add(at).cast::<u64>().read_unaligned());
                }
            }
        }
    }

    /// The region's current bytes `offset..offset + len`.
    pub fn region_bytes(&self, offset: usize, len: usize) -> Vec<u8> {
        // SAFETY: within the region (a variable of it).
        unsafe { std::slice::from_raw_parts(self.region.add(offset), len) }.to_vec()
    }

    /// `kilo_ticks` at loop `loops` of `loop_s` s ([`super::robot::ticks_of`]),
    /// kept for the last loop asked.
    #[inline]
    pub fn ticks(&self, loops: u64, loop_s: f64) -> u32 {
        let (l, s, t) = self.clock.get();
        if l == loops && s == loop_s.to_bits() {
            return t;
        }
        let t = super::robot::ticks_of(loops, loop_s);
        self.clock.set((loops, loop_s.to_bits(), t));
        t
    }

    /// Notes that the robot whose memory starts at `mine` runs its `loop` now, at loop `loops`, and prefetches the memory
    /// of the robot that ran [`AHEAD`] calls later in the loop before:
    /// robots run in the same order loop after loop (but after a storage
    /// reorder), and their memory lies apart from them. A stale address is
    /// harmless: a prefetch never faults.
    #[inline]
    pub fn ahead(&self, loops: u64, mine: *const u8) {
        let lines = self.lines;
        if loops != self.order_loop.get() {
            self.order_loop.set(loops);
            self.order_at.set(0);
        }
        let at = self.order_at.get();
        // SAFETY: only this thread uses this copy, and no reference to the
        // order outlives this call.
        let order = unsafe { &mut *self.order.get() };
        match order.get_mut(at) {
            Some(slot) => *slot = mine as usize,
            None => order.push(mine as usize),
        }
        if let Some(&next) = order.get(at + AHEAD) {
            for line in 0..lines {
                prefetch(next.wrapping_add(64 * line));
            }
        }
        self.order_at.set(at + 1);
    }

    /// Copies `image` into the region.
    ///
    /// # Safety
    ///
    /// As [`Instance::make_resident`].
    #[inline]
    unsafe fn copy_in(&self, image: *const u64) {
        for run in self.runs.iter() {
            // SAFETY: the run lies in the region and in the image (the spans
            // one after another), in whole blocks then maybe a word.
            unsafe {
                let (to, from) = (self.region.add(run.region), image.cast::<u8>().add(run.image));
                move_blocks(to, from, run.blocks);
                if run.word {
                    let at = 16 * run.blocks;
                    to.add(at).cast::<u64>().write_unaligned(from.add(at).cast::<u64>().read_unaligned());
                }
            }
        }
    }

    /// Fills `image` with the boot image's spans.
    pub fn boot_into(&self, image: *mut u64) {
        let mut k = 0;
        for &(offset, words) in &self.spans {
            for i in 0..words {
                let mut w = [0u8; 8];
                w.copy_from_slice(&self.boot[offset + 8 * i..offset + 8 * i + 8]);
                // SAFETY: the image holds every span's words.
                unsafe { image.add(k + i).write(u64::from_ne_bytes(w)) };
            }
            k += words;
        }
    }

    /// Where the region's bytes `offset..offset + len` are in a robot's
    /// image buffer, if a span holds them.
    pub fn image_offset(&self, offset: usize, len: usize) -> Option<usize> {
        let mut k = 0;
        for &(o, words) in &self.spans {
            if offset >= o && offset + len <= o + 8 * words {
                return Some(8 * k + offset - o);
            }
            k += words;
        }
        None
    }
}

/// The bytes of a robot's memory (see `memory.rs`): its image of
/// `image_bytes`, its host state, then its user data kept out of the swap.
pub fn memory_bytes(image_bytes: usize, image: &ImageLayout) -> usize {
    (image_bytes + size_of::<Host>()).next_multiple_of(16) + image.userdata.map_or(0, |(_, _, n)| n)
}

/// How many robots ahead [`Instance::ahead`] prefetches.
const AHEAD: usize = 3;

/// The swarm size from which robots prefetch ([`Instance::ahead`]): smaller
/// ones stay in cache.
pub const PREFETCH_FROM: usize = 256;

/// Prefetches the cache line at `address` (a hint: any address will do).
#[inline(always)]
fn prefetch(address: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and never faults.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(address as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = address;
}

/// A span as a swap copies it: byte offsets in the region and in a robot's
/// image, 16-byte blocks, and whether one more word follows.
#[derive(Clone, Copy)]
struct Run {
    region: usize,
    image: usize,
    blocks: usize,
    word: bool,
}

/// Saves `blocks` 16-byte blocks of `region` into `out` and loads those of
/// `into` into it: a few blocks (a typical image) in straight-line moves
/// with one dispatch, more in a loop.
///
/// # Safety
///
/// The three hold that many blocks and do not overlap.
#[inline(always)]
unsafe fn swap_blocks(out: *mut u8, region: *mut u8, into: *const u8, blocks: usize) {
    // SAFETY: as the caller promises, for each block moved.
    let one = |b: usize| unsafe {
        let (o, r, i) = (out.add(16 * b).cast::<Block>(), region.add(16 * b).cast::<Block>(), into.add(16 * b));
        o.write_unaligned(r.read_unaligned());
        r.write_unaligned(i.cast::<Block>().read_unaligned());
    };
    match blocks {
        1 => one(0),
        2 => (0..2).for_each(one),
        3 => (0..3).for_each(one),
        4 => (0..4).for_each(one),
        n => (0..n).for_each(one),
    }
}

/// Two words, moved as one 16-byte block.
type Block = [u64; 2];

/// Moves `blocks` 16-byte blocks from `from` to `to`: a few blocks (a
/// typical image) in straight-line moves, more in a loop.
///
/// # Safety
///
/// Both hold that many blocks and do not overlap.
#[inline(always)]
unsafe fn move_blocks(to: *mut u8, from: *const u8, blocks: usize) {
    // SAFETY: as the caller promises, for each block moved.
    let one = |b: usize| unsafe {
        to.add(16 * b).cast::<Block>().write_unaligned(from.add(16 * b).cast::<Block>().read_unaligned())
    };
    match blocks {
        0 => {}
        1 => one(0),
        2 => {
            one(0);
            one(1);
        }
        3 => {
            one(0);
            one(1);
            one(2);
        }
        n => (0..n).for_each(one),
    }
}

thread_local! {
    /// This thread's copies of each program's library, by library path
    /// (boxed: robots keep their address). Dropped, and unloaded, when the
    /// thread ends.
    static INSTANCES: RefCell<Vec<(PathBuf, Box<Instance>)>> = const { RefCell::new(Vec::new()) };
    /// This thread's number (0 until first asked). Numbers, unlike
    /// thread-local addresses, are never reused by a later thread.
    static THREAD: Cell<u64> = const { Cell::new(0) };
}

/// A thread of the process: never the same for two threads.
pub type ThreadId = u64;

/// The calling thread's number.
#[inline]
pub fn this_thread() -> ThreadId {
    THREAD.with(|t| {
        let id = t.get();
        if id != 0 {
            return id;
        }
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        let id = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        t.set(id);
        id
    })
}

/// This thread's copy of the library at `path`, loading one (from a copy of
/// the file under a temporary name) on first use. The copy lives until the
/// thread ends.
///
/// # Errors
///
/// [`KilolibError::ThreadCopy`] when the copy cannot be written; as
/// [`Instance::open`] when it cannot be loaded.
pub fn for_this_thread(
    path: &Path,
    image: &ImageLayout,
    spans: &[(usize, usize)],
) -> Result<*const Instance, KilolibError> {
    INSTANCES.with(|all| {
        let mut all = all.borrow_mut();
        if let Some((_, i)) = all.iter().find(|(p, _)| p == path) {
            return Ok(&**i as *const Instance);
        }
        static COPIES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = COPIES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let copy = path.with_file_name(format!(".thread.{}.{n}.so", std::process::id()));
        let opened = std::fs::copy(path, &copy)
            .map_err(|e| KilolibError::ThreadCopy { file: path.display().to_string(), message: e.to_string() })
            .and_then(|_| Instance::open(&copy, image, spans));
        let mut instance = match opened {
            Ok(instance) => Box::new(instance),
            Err(e) => {
                let _ = std::fs::remove_file(&copy);
                return Err(e);
            }
        };
        instance.copy = Some(copy);
        let ptr = &*instance as *const Instance;
        all.push((path.to_path_buf(), instance));
        Ok(ptr)
    })
}

/// Removes per-thread copies left beside `path` by processes that ended
/// without dropping them.
pub fn remove_stale_copies(path: &Path) {
    let Some(dir) = path.parent().and_then(|d| std::fs::read_dir(d).ok()) else { return };
    for e in dir.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix(".thread.").and_then(|r| r.split('.').next()) else { continue };
        if pid.parse::<u32>().is_ok_and(|p| p != std::process::id() && !Path::new(&format!("/proc/{p}")).exists()) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}
