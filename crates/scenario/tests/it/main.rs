//! The integration tests of softgrasp-scenario, one binary (a module per former test file):
//! one link instead of one per file.

mod beyond;
mod energy;
mod scenarios;
