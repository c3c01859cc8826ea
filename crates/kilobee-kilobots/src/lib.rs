#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod bee;
pub mod bodies;
pub mod channel;
pub mod checkpoint;
pub mod collision;
pub mod contacts;
pub mod controller;
pub mod emulator;
pub mod kinematics;
pub mod medium;
pub mod params;
pub mod record;
pub mod robot_model;
pub mod swarm;
pub mod walk;
pub mod world;

#[cfg(test)]
mod tests;
