//! A robot's own memory: its image (the swapped spans of the program's
//! writable data, one after another), its host state and its user data, in
//! one block allocated apart from the robot, since the loaded copy and the C
//! side keep addresses into it while the robot itself moves (the emulator
//! reorders its storage).

use std::alloc::{Layout, alloc_zeroed, dealloc, handle_alloc_error};
use std::mem::size_of;
use std::ptr::NonNull;

use super::Program;
use super::instance::{self, Instance};
use super::layout::Host;

/// A robot's memory block: the image first, the host state right after (the
/// image and the host state's hot first 16 bytes share cache lines), then
/// (16-aligned, with no gap: fewer cache lines per robot) the user data when
/// it is kept out of the swap.
pub struct Memory {
    block: NonNull<u8>,
    layout: Layout,
    pub image: *mut u64,
    pub host: *mut Host,
    pub userdata: *mut u8,
}

impl Memory {
    /// A robot's memory as the program boots in `inst`: its boot image, its
    /// user data as loaded, its host state zero, and the image's pointers to
    /// the host state (`kilobee_h`) and, with the user data kept in place,
    /// to the user data (`mydata`).
    pub fn new(program: &Program, inst: &Instance) -> Self {
        let image_bytes = inst.host_at;
        let userdata_at = (image_bytes + size_of::<Host>()).next_multiple_of(16);
        let size =
            if program.redirect.is_some() { instance::memory_bytes(image_bytes, &program.image) } else { userdata_at };
        let layout = Layout::from_size_align(size, 64).expect("a robot's memory is a few KB");
        // SAFETY: a non-zero size (the host state).
        let Some(block) = NonNull::new(unsafe { alloc_zeroed(layout) }) else { handle_alloc_error(layout) };
        let base = block.as_ptr();
        // SAFETY: the three parts lie within the block, the host state
        // 8-aligned after whole words.
        let (image, host, userdata) =
            unsafe { (base.cast::<u64>(), base.add(image_bytes).cast::<Host>(), base.add(userdata_at)) };
        let memory = Memory { block, layout, image, host, userdata };
        inst.boot_into(image);
        let p = program;
        if let (Some((_, n)), Some((_, u, _))) = (p.redirect, p.image.userdata) {
            let at = (u - p.image.start) as usize;
            // SAFETY: the user data's bytes of the boot image, into its part.
            unsafe { std::ptr::copy_nonoverlapping(inst.boot[at..at + n].as_ptr(), userdata, n) };
        }
        memory.set_pointer(inst, (p.image.host - p.image.start) as usize, host as usize);
        if let Some((offset, _)) = p.redirect {
            memory.set_pointer(inst, offset, userdata as usize);
        }
        memory
    }

    /// The whole block: image, host state and user data.
    pub fn bytes(&self) -> &[u8] {
        // SAFETY: the block allocated in `new`, `layout.size()` bytes, all
        // initialised (zeroed).
        unsafe { std::slice::from_raw_parts(self.block.as_ptr(), self.layout.size()) }
    }

    /// Writes `bytes` (what [`Memory::bytes`] gave) over the block, in
    /// place: the pointers into it stay valid.
    ///
    /// # Panics
    ///
    /// When `bytes` is not the block's length.
    pub fn put_back(&mut self, bytes: &[u8]) {
        assert_eq!(bytes.len(), self.layout.size(), "a block of another program");
        // SAFETY: the block, `layout.size()` bytes, disjoint from `bytes`
        // (a saved copy).
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), self.block.as_ptr(), bytes.len()) };
    }

    /// Writes `value` into the image's pointer at region offset `offset`.
    fn set_pointer(&self, inst: &Instance, offset: usize, value: usize) {
        if let Some(at) = inst.image_offset(offset, 8) {
            // SAFETY: an 8-aligned pointer word of the image (spans hold
            // whole words).
            unsafe { self.image.cast::<u8>().add(at).cast::<usize>().write(value) };
        }
    }
}

impl Drop for Memory {
    fn drop(&mut self) {
        // SAFETY: allocated in `new` with this layout, freed once here.
        unsafe { dealloc(self.block.as_ptr(), self.layout) };
    }
}
