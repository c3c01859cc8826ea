//! A compiled program, loaded and checked once, and the controller that runs
//! it for one robot ([`CRobot`]), each robot with its own copy of the
//! program's writable data.

mod dwarf;
mod image;
mod instance;
mod layout;
mod memory;
mod robot;
mod serial;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use dwarf::{ELEMENTS, Encoding, Field};
pub use robot::{CRobot, CRobotSaved, led_of};
pub use serial::LINE as SERIAL_LINE;

use crate::KilolibError;
use image::ImageLayout;

/// A program built by [`crate::compile::build`], checked and ready for robots.
#[derive(Debug)]
pub struct Program {
    library: PathBuf,
    image: ImageLayout,
    /// What a swap copies (see [`ImageLayout::spans`]).
    spans: Vec<(usize, usize)>,
    /// Where `mydata` is in the region and the user data's size, when each
    /// robot's `mydata` points at its own user data (kept out of the swap).
    redirect: Option<(usize, usize)>,
    /// Whether the program sets Kilombo's `obstacles` callback (kilobee's
    /// arena wall replaces it).
    pub obstacles_callback: bool,
}

impl Program {
    /// Checks and loads a library built by [`crate::compile::build`]: binds
    /// every symbol, compares the structs shared with Rust and finds the
    /// program's writable data. Runs none of the program's code.
    ///
    /// # Errors
    ///
    /// [`KilolibError::ThreadLocal`] for a `__thread` variable;
    /// [`KilolibError::Undefined`] for a symbol nobody defines;
    /// [`KilolibError::Load`] when the library cannot be loaded;
    /// [`KilolibError::Layout`] when its C runtime lays out the structs it
    /// shares with Rust differently.
    pub fn load(path: &Path) -> Result<Arc<Program>, KilolibError> {
        let image = image::read(path)?;
        instance::remove_stale_copies(path);
        // A probe copy: everything binds and the layouts agree.
        let probe = instance::Instance::open(path, &image, &[])?;
        // Kilombo's user data, reached through mydata only, stays in place
        // per robot when mydata points at it as REGISTER_USERDATA leaves it.
        let redirect = image.userdata.and_then(|(p, _, n)| {
            let offset = (p - image.start) as usize;
            (probe.userdata == Some(probe.pointer_at(offset))).then_some((offset, n))
        });
        let spans = image.spans(redirect.is_some());
        let obstacles_callback = image.obstacles;
        Ok(Arc::new(Program { library: path.to_path_buf(), image, spans, redirect, obstacles_callback }))
    }

    /// Bytes of one robot's image: the program's writable data (`.data`
    /// through `.bss`, its user data and kilolib's state included), what each
    /// robot of a swarm holds as its own (besides kilobee's host state, a
    /// fixed [`Program::HOST_BYTES`]).
    pub fn footprint(&self) -> usize {
        self.image.len
    }

    /// Bytes of kilobee's host state per robot (motors, LED, random state,
    /// callbacks, serial line).
    pub const HOST_BYTES: usize = std::mem::size_of::<layout::Host>() + serial::LINE + 1;

    /// Words copied in and out when the robot whose image is resident
    /// changes (the image less the user data, which stays in place, and
    /// `kilo_ticks`, which every call sets).
    pub fn swapped(&self) -> usize {
        self.spans.iter().map(|&(_, n)| n).sum()
    }

    /// The named variables of the program's writable data (its globals and
    /// statics, kilolib's and the host runtime's among them), as (name,
    /// bytes), in address order; read a robot's with [`CRobot::global`].
    pub fn variables(&self) -> Vec<(String, usize)> {
        let mut v: Vec<(&String, &(u64, usize))> = self.image.symbols.iter().collect();
        v.sort_by_key(|&(name, &(address, _))| (address, name));
        v.into_iter().map(|(name, &(_, size))| (name.clone(), size)).collect()
    }

    /// The fields of Kilombo's user data (`REGISTER_USERDATA(T)`'s `T`),
    /// flattened, from the program's debug information (every program is
    /// built with `-g`): empty without user data or DWARF. A field's bytes
    /// are `CRobot::userdata()[offset..offset + size]`.
    pub fn userdata_fields(&self) -> &[Field] {
        &self.image.types.userdata
    }

    /// How the program's file-scope variable `name` reads, from its debug
    /// information (`None`: not known).
    pub fn encoding(&self, name: &str) -> Option<Encoding> {
        self.image.types.globals.get(name).copied()
    }

    /// The loaded library.
    pub fn library(&self) -> &Path {
        &self.library
    }
}
