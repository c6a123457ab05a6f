//! gfmd: the physics and numerics of gfmd-tools.
//!
//! Surfaces ([`surface`]), their statistics ([`stats`]), the grid they live on ([`grid`]), the elastic contact solvers
//! ([`contact`]), contact clusters ([`clusters`]), the asperity models beside them ([`asperity`]),
//! and the file formats ([`field`], [`import`]).
//! Nothing here parses command lines; the binaries in `gfmd-cli` are thin wrappers.

pub mod error;
pub mod fft;
pub mod field;
pub mod grid;
pub mod memory;
pub mod output;
pub mod stats;
pub mod surface;

pub use error::{Error, Result};
pub mod asperity;
pub mod clusters;
pub mod contact;
pub mod elastic;
pub mod hertz;
pub mod import;
pub mod study;
