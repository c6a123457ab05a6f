//! The tools' integration tests as one test binary, so that the tools' tests link once: each
//! file tests/NAME.rs is the module NAME here (its tests are `NAME::TEST`), and keeps its own
//! `mod common;` (tests/common/mod.rs). One file's tests after an edit:
//! `cargo test --profile fast -p gfmd-cli --test tools NAME::`. The MPI tests (tests/mpi.rs) are
//! a binary of their own, built only with `--features mpi`.

// Each file declares the shared helpers itself, as it does when it is a test binary of its own.
#![allow(clippy::duplicate_mod)]

#[path = "adhesion.rs"]
mod adhesion;
#[path = "adhesion_validation.rs"]
mod adhesion_validation;
#[path = "align.rs"]
mod align;
#[path = "cluster_tools.rs"]
mod cluster_tools;
#[path = "docs.rs"]
mod docs;
#[path = "eq4.rs"]
mod eq4;
#[path = "every_tool.rs"]
mod every_tool;
#[path = "figures.rs"]
mod figures;
#[path = "gen_surface.rs"]
mod gen_surface;
#[path = "gfmd_relax.rs"]
mod gfmd_relax;
#[path = "hostile.rs"]
mod hostile;
#[path = "kernel.rs"]
mod kernel;
#[path = "pipeline.rs"]
mod pipeline;
#[path = "plastic.rs"]
mod plastic;
#[path = "tables.rs"]
mod tables;
#[path = "tip.rs"]
mod tip;
