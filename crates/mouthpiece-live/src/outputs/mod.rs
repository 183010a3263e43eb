//! The live outputs. Each one subscribes to the event channel on its own and can fall behind
//! or fail without affecting the engine or the others.

pub mod access;
pub mod json;
pub mod osc;
pub mod server;
pub mod terminal;
pub mod vts;
