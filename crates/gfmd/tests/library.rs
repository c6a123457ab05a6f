//! The library's integration tests as one test binary, so that they link once: each file
//! tests/NAME.rs is the module NAME here (its tests are `NAME::TEST`). One file's tests after an
//! edit: `cargo test --profile fast -p gfmd --test library NAME::`.

#[path = "adhesion.rs"]
mod adhesion;
#[path = "asperity.rs"]
mod asperity;
#[path = "clusters.rs"]
mod clusters;
#[path = "contact.rs"]
mod contact;
#[path = "eq4.rs"]
mod eq4;
#[path = "fft.rs"]
mod fft;
#[path = "field.rs"]
mod field;
#[path = "kernel.rs"]
mod kernel;
#[path = "plastic.rs"]
mod plastic;
#[path = "refinement.rs"]
mod refinement;
#[path = "stats.rs"]
mod stats;
#[path = "study.rs"]
mod study;
#[path = "surface.rs"]
mod surface;
#[path = "tip.rs"]
mod tip;
