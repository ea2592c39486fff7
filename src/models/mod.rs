//! Physical models: pure functions of the state, built once per mission.

pub mod atmosphere;
