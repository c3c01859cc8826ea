//! Loaded copies of a program's library: one per worker thread, each with
//! its entry points, its writable data (the resident robot image), the boot
//! image taken right after loading, and which robot's image is resident.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};

use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};

use super::image::ImageLayout;
use super::layout::{self, CMessage, Host};
use crate::{KilolibError, cc};

type Boot = unsafe extern "C" fn(*mut Host, u16, u32);
type Call = unsafe extern "C" fn(u32);
type Tx = unsafe extern "C" fn(u32) -> *mut CMessage;
type Rx = unsafe extern "C" fn(u32, *mut CMessage, u16);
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
    /// The region as loaded, before any code of the program ran.
    pub boot: Box<[u8]>,
    /// Where `kilobee_userdata` is in this copy (what `mydata` points at
    /// after loading), when the program registers user data.
    pub userdata: Option<*mut u8>,
    /// The image buffer of the robot whose image is in the region (null:
    /// nobody's, the region may be overwritten).
    resident: Cell<*mut u8>,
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
        // that lives as long as the library.
        let (entry, layout) = unsafe {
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
            let len: *const u32 = symbol(&library, b"kilobee_layout_len\0")?;
            let layout: *const u32 = symbol(&library, b"kilobee_layout\0")?;
            (entry, std::slice::from_raw_parts(layout, *len as usize).to_vec())
        };
        layout::check(&layout)?;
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
        Ok(Instance { library: Some(library), entry, region, spans, boot, userdata, resident, copy: None })
    }

    /// The resident image in memory, for writing a slot of it.
    pub fn region(&self) -> *mut u8 {
        self.region
    }

    /// The region's value of the pointer at `offset` (`mydata`).
    pub fn pointer_at(&self, offset: usize) -> *mut u8 {
        // SAFETY: an 8-aligned pointer-sized slot of the region.
        unsafe { self.region.add(offset).cast::<*mut u8>().read() }
    }

    /// Makes `image` (a robot's buffer of [`Instance::words`] words, the
    /// spans one after another) the resident image, saving the one it
    /// replaces into its own buffer.
    ///
    /// # Safety
    ///
    /// `image` is valid for that many words and not otherwise accessed until
    /// it stops being resident ([`Instance::release`] or another robot's call
    /// here); the resident buffer is still valid.
    #[inline]
    pub unsafe fn make_resident(&self, image: *mut u64) {
        let current = self.resident.get().cast::<u64>();
        if current == image {
            return;
        }
        // SAFETY: as the caller promises; the region is the library's own
        // writable data, disjoint from every robot's buffer.
        unsafe {
            if current.is_null() {
                self.copy(image, false);
            } else {
                self.exchange(current, image);
            }
        }
        self.resident.set(image.cast());
    }

    /// Saves the region into `out` and loads `into` into it, in one pass
    /// over the words.
    ///
    /// # Safety
    ///
    /// As [`Instance::make_resident`], for both images.
    #[inline(always)]
    unsafe fn exchange(&self, out: *mut u64, into: *const u64) {
        let mut k = 0;
        for &(offset, words) in self.spans.iter() {
            // SAFETY: the span lies in the region (8-aligned), the images
            // hold every span's words; blocks of two words, then one.
            unsafe {
                let region = self.region.add(offset).cast::<u64>();
                let mut i = 0;
                while i + 2 <= words {
                    let (r, o, n) = (region.add(i).cast::<Block>(), out.add(k + i).cast::<Block>(), into.add(k + i));
                    o.write_unaligned(r.read_unaligned());
                    r.write_unaligned(n.cast::<Block>().read_unaligned());
                    i += 2;
                }
                if i < words {
                    out.add(k + i).write(region.add(i).read());
                    region.add(i).write(into.add(k + i).read());
                }
            }
            k += words;
        }
    }

    /// Words in a robot's image.
    pub fn words(&self) -> usize {
        self.spans.iter().map(|&(_, n)| n).sum()
    }

    /// Copies the spans between the region and `image`: out of the region
    /// when `out`.
    ///
    /// # Safety
    ///
    /// As [`Instance::make_resident`].
    #[inline]
    unsafe fn copy(&self, image: *mut u64, out: bool) {
        let mut k = 0;
        for &(offset, words) in &self.spans {
            // SAFETY: the span lies in the region (8-aligned), the image holds
            // every span's words.
            unsafe {
                let region = self.region.add(offset).cast::<u64>();
                if out {
                    copy_words(image.add(k), region, words);
                } else {
                    copy_words(region, image.add(k), words);
                }
            }
            k += words;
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

    /// The bytes at `offset..offset + len` of the region as `image` holds
    /// them (the region itself when `image` is resident), if a span holds
    /// them.
    pub fn read(&self, image: *const u64, offset: usize, len: usize) -> Option<Vec<u8>> {
        let mut k = 0;
        for &(o, words) in &self.spans {
            if offset >= o && offset + len <= o + 8 * words {
                let from = if self.resident.get().cast_const() == image.cast() {
                    // SAFETY: within the region.
                    unsafe { self.region.add(offset) }.cast_const()
                } else {
                    // SAFETY: within the image's span.
                    unsafe { image.cast::<u8>().add(8 * k + offset - o) }
                };
                // SAFETY: len bytes inside one span.
                return Some(unsafe { std::slice::from_raw_parts(from, len) }.to_vec());
            }
            k += words;
        }
        None
    }

    /// Marks the region as nobody's if `image` is resident (its robot is
    /// going away).
    ///
    /// # Safety
    ///
    /// As [`Instance::make_resident`].
    pub unsafe fn release(&self, image: *mut u64) {
        if self.resident.get() == image.cast() {
            self.resident.set(std::ptr::null_mut());
        }
    }
}

/// Two words, moved as one 16-byte block.
type Block = [u64; 2];

/// Copies `words` words from `from` to `to` in 16-byte moves: no call to
/// memcpy for a few words, and stores that the program's narrower loads
/// right after can forward from.
///
/// # Safety
///
/// Both hold `words` words and do not overlap.
#[inline(always)]
unsafe fn copy_words(to: *mut u64, from: *const u64, words: usize) {
    let mut i = 0;
    while i + 2 <= words {
        // SAFETY: two words within both.
        unsafe { to.add(i).cast::<Block>().write_unaligned(from.add(i).cast::<Block>().read_unaligned()) };
        i += 2;
    }
    if i < words {
        // SAFETY: the last word of both.
        unsafe { to.add(i).write(from.add(i).read()) };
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
