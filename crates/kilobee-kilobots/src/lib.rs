#![warn(missing_docs)]
//! The Kilobot emulator of kilobee (SPEC section 4): robots that move, collide
//! and talk over short-range infrared, running kilolib-style programs.
//!
//! Parts, as in ARGoS, are separate and swappable, with a fixed step order
//! (see [`emulator`]):
//! - [`bodies`]: the robot bodies, data only (positions, headings, per-robot
//!   constants, slot <-> id maps), read through accessors;
//! - [`world`]: the physics pipeline over them: [`kinematics`] (straight
//!   motion and pivoting on a rear leg, a rigid circular wall) and
//!   [`collision`] (overlap resolution with cached neighbour lists), each with
//!   its own caches;
//! - [`medium`]: the infrared channel (period and phase, range, success
//!   probability, noisy distance);
//! - [`controller`]: what a program sees ([`controller::Kilo`]: id, loop counter,
//!   own random stream, motors, LED, messages) — never positions;
//! - [`walk`] and [`bee`]: the persistent random walk and the honeybee decision
//!   controller;
//! - [`params`]: every parameter with its default;
//! - [`record`]: a run window by window (states, detections, poses, contact
//!   networks) handed to an observer as it happens.
//!
//! # Example
//!
//! ```
//! use kilobee_kilobots::{controller::Controller, swarm};
//! use kilobee_kilobots::params::Params;
//! use kilobee_model::{Dance, Model, Site, Swarm};
//! use kilobee_space::Arena;
//!
//! let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed)?;
//! let swarm = Swarm::new(35, vec![5, 15, 15], 2)?;
//! let arena = Arena::new(20.0, 3.3)?;
//! let mut e = swarm::bees(&model, &swarm, &arena, None, &Params::default(), 7, 0)?;
//! for _ in 0..800 {
//!     e.step();
//! }
//! let dancing = e.controllers().iter().filter(|b| b.observed_state() != 0).count();
//! assert!(dancing <= 35);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bee;
pub mod bodies;
pub mod collision;
pub mod contacts;
pub mod controller;
pub mod emulator;
pub mod kinematics;
pub mod medium;
pub mod params;
pub mod record;
pub mod swarm;
pub mod walk;
pub mod world;

#[cfg(test)]
mod tests;
