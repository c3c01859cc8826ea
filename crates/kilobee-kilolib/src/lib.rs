#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod call;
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
