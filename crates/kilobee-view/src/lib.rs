#![warn(missing_docs)]
//! A replay viewer for kilobee runs: [`replay::read`] takes the output
//! directory of a kilobots run recorded with `[record] trajectory_every`
//! (or a quenched run, whose agents stay put) and [`page::page`] turns it
//! into one self-contained HTML file: the data inline and quantised (0.01 cm,
//! 1/256 turn), no network, no server, opens from `file://`.
//!
//! The page shows the arena to scale with each robot as a disc with its
//! heading and LED colour; play, pause, speed, a time slider and the window;
//! trails; the contact network of the current window for a chosen r_int
//! (from `contacts.csv`) with its clusters coloured; a live plot of f_j over
//! windows; a clicked robot's id, LED history and detections; replicates.
//! Its pure functions (decoding, interpolation, clusters) are tested in the
//! page itself (`#test`), and it reports a self-check (`#selfcheck` element)
//! that headless tests read.
//!
//! # Example
//!
//! ```no_run
//! let replay = kilobee_view::replay::read("out/kilobots".as_ref())?;
//! std::fs::write("out/kilobots/view.html", kilobee_view::page::page(&replay))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod browser;
pub mod page;
pub mod replay;
