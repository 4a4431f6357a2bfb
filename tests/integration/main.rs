//! The integration tests: one binary, a module per behaviour.

mod analysis;
mod bad_input;
mod boards;
mod cli;
mod debug;
mod demo;
mod document;
mod engine;
mod engines;
mod hazards;
mod jitter;
mod place;
mod placement;
mod reports;
mod stereo;
mod support;
mod sweep;
