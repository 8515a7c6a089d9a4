//! The integration tests of softgrasp-cli, one binary (a module per former test file):
//! one link instead of one per file.

mod bad_inputs;
mod cli;
mod hostile_models;
mod hostile_outputs;
mod view;
