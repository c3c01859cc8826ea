//! Why a C program could not be built, loaded or run.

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
    /// The compiler ran longer than its time limit and was stopped.
    #[error(
        "the C compiler `{compiler}` took more than {seconds} s on {file} and was stopped (KILOBEE_CC_TIMEOUT sets the limit in seconds)"
    )]
    CompilerTimeout {
        /// The compiler command.
        compiler: String,
        /// The limit, in seconds.
        seconds: u64,
        /// The file being compiled (or `link`).
        file: String,
    },
    /// An environment variable kilobee reads has a value it cannot use.
    #[error("{name}={value}: allowed {allowed}")]
    Environment {
        /// The variable.
        name: String,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The compiler rejected the program.
    #[error("{files} does not compile:\n{message}")]
    Compile {
        /// The program's files, comma-separated.
        files: String,
        /// The compiler's error output.
        message: String,
    },
    /// The program calls (or uses) functions or variables that neither it
    /// nor kilobee defines: found when it is linked, before it runs.
    #[error(
        "{files} uses {} that kilobee does not provide: {}; docs/emulator.md (\"the kilolib API in the emulator\") lists what exists",
        if symbols.len() == 1 { "a function or variable" } else { "functions or variables" },
        symbols.join(", ")
    )]
    Undefined {
        /// The missing names, in the order the linker reported them.
        symbols: Vec<String>,
        /// The program's files, comma-separated.
        files: String,
    },
    /// The program defines no `main`.
    #[error("{files} has no main(): a Kilobot program defines int main(void), which calls kilo_start(setup, loop)")]
    NoMain {
        /// The program's files, comma-separated.
        files: String,
    },
    /// The program uses thread-local storage (`__thread`), which a robot
    /// does not have and kilobee cannot give each robot.
    #[error(
        "the program has a thread-local variable `{symbol}` (__thread): a Kilobot has no threads; make it a plain global"
    )]
    ThreadLocal {
        /// The variable's symbol name.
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
    /// against `src/program/layout.rs`).
    #[error(
        "the program's C runtime does not match kilobee: {item} is {c} there, {rust} in Rust (host.c and layout.rs disagree, or the C compiler lays structs out differently)"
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
    /// A robot was called on a thread other than the one it booted on: its
    /// memory image belongs to that thread's copy of the program.
    #[error(
        "robot {robot} was booted on another thread and cannot run on this one: a swarm of C robots runs on the thread that set it up"
    )]
    ForeignThread {
        /// The robot's id.
        robot: u32,
    },
}
