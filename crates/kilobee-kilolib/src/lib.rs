#![warn(missing_docs)]
//! Kilobot programs written in C against the kilolib API (and Kilombo's
//! additions) run in kilobee's emulator, unchanged.
//!
//! - `c/include/`: `kilolib.h`, `message.h`, `kilombo.h`, written for kilobee
//!   from the public kilolib and Kilombo documentation; the same headers
//!   compile a program for the robot's ATmega328P.
//! - [`compile`]: the program's files, these headers and the host runtime
//!   (`c/host.c`) built by the system C compiler into a shared library,
//!   cached by a hash of sources, defines, headers and compiler.
//! - [`program`]: the library loaded once for every robot; writable globals
//!   other than the user data are refused (robots would share them). Each
//!   [`program::CRobot`] holds its robot's state and user data, switched in
//!   before every call; each worker thread loads its own copy of the library
//!   (robots find it by the thread's `ThreadId`), so replicates run in
//!   parallel and multi-file Kilombo programs link as is. The sizes and
//!   offsets of the structs `c/host.c` shares with Rust are compared on load
//!   ([`KilolibError::Layout`]); a copy that cannot be made on a thread stops
//!   the robot and ends the recording with the reason
//!   ([`kilobee_kilobots::record::Recorded::fault`]).
//!
//! Mapping onto the emulator: both motors on = straight, only the left = turn
//! left (pivoting on the left rear leg), only the right = turn right, none =
//! stop; motor values other than 0 all mean on. `set_color` sets the LED
//! ([`program::led_of`]). `kilo_ticks` is the loop counter times `loop_s`
//! times 31. Messages go through the emulator's IR medium;
//! `estimate_distance` returns the noisy distance in whole mm rounded up (at
//! most 255), so a filter `<= D` mm is exactly the emulator's `<= D / 10` cm, and
//! `kilo_message_tx_success` follows every broadcast.
//!
//! # Example
//!
//! ```no_run
//! use kilobee_kilolib::compile::{Source, build};
//! use kilobee_kilolib::program::{CRobot, Program};
//!
//! let lib = build(&Source { files: vec!["robots/walk.c".into()], defines: vec![] })?;
//! let program = Program::load(&lib)?;
//! let robot = CRobot::new(program, 0.0103, [0, 0, 1, 2, 0]);
//! # Ok::<(), kilobee_kilolib::KilolibError>(())
//! ```

pub mod compile;
pub mod program;

use thiserror::Error;

/// Why a C program could not run.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum KilolibError {
    /// A program file could not be read, or the build cache could not be
    /// written.
    #[error("cannot read {file}: {message}")]
    Read {
        /// The file or cache directory.
        file: String,
        /// The system's reason.
        message: String,
    },
    /// The C compiler (`$CC`, else `cc`) could not be started.
    #[error("cannot run the C compiler `{compiler}` ({message}): install gcc or set CC")]
    Compiler {
        /// The compiler command.
        compiler: String,
        /// The system's reason.
        message: String,
    },
    /// The compiler rejected the program.
    #[error("{files} does not compile:\n{message}")]
    Compile {
        /// The program's files, comma-separated.
        files: String,
        /// The compiler's error output.
        message: String,
    },
    /// The program has a writable global (or static) outside the user data:
    /// every robot would share it.
    #[error(
        "the program has a writable global `{symbol}`, which every robot would share: keep per-robot state in REGISTER_USERDATA (mydata), or make it const"
    )]
    SharedGlobal {
        /// The global's symbol name.
        symbol: String,
    },
    /// The compiled library could not be read, parsed or loaded, or lacks an
    /// entry point of the host runtime.
    #[error("cannot load the compiled program: {message}")]
    Load {
        /// The loader's reason.
        message: String,
    },
    /// The C runtime and Rust disagree on a struct they share (`c/host.c`
    /// against `src/program.rs`).
    #[error(
        "the program's C runtime does not match kilobee: {item} is {c} there, {rust} in Rust (host.c and program.rs disagree, or the C compiler packs structs differently)"
    )]
    Layout {
        /// What differs: a `sizeof(..)` or `offsetof(..)`, or the number of
        /// entries of `kilobee_layout`.
        item: String,
        /// Its value in the C runtime (bytes, or entries).
        c: u64,
        /// Its value in Rust (bytes, or entries).
        rust: u64,
    },
    /// A worker thread's copy of the library could not be made.
    #[error("cannot copy the compiled program {file} for a worker thread: {message}")]
    ThreadCopy {
        /// The compiled library.
        file: String,
        /// The system's reason.
        message: String,
    },
}
