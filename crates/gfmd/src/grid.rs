//! The grid every field lives on: nx × ny nodes (row-major, row = y) of spacing dx, dy, and
//! whether it wraps around (periodic) or ends at open edges (a measured patch, a free
//! boundary). One value passed whole, so that a function cannot get the spacing of one grid
//! and the boundary of another.

use crate::field::Sidecar;
use std::f64::consts::PI;

/// A rectangular grid of nodes: its size, spacing and boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Nodes along x (columns of a row-major (ny, nx) field).
    pub nx: usize,
    /// Nodes along y (rows).
    pub ny: usize,
    /// Spacing along x: 1 in lattice units (a = 1), else the sidecar's `dx` (e.g. metres).
    pub dx: f64,
    /// Spacing along y, in the unit of `dx`.
    pub dy: f64,
    /// Periodic in both directions; false for open edges (free boundary, no wrap-around).
    pub periodic: bool,
}

impl Grid {
    /// A periodic grid of unit spacing (lattice units, a = 1).
    pub fn lattice(nx: usize, ny: usize) -> Self {
        Grid { nx, ny, dx: 1.0, dy: 1.0, periodic: true }
    }
    /// The grid of a field of (ny, nx) nodes with this sidecar.
    pub fn of(meta: &Sidecar, nx: usize, ny: usize) -> Self {
        Grid { nx, ny, dx: meta.dx, dy: meta.dy, periodic: meta.periodic }
    }
    /// The same grid with the boundary replaced: periodic, or open edges.
    pub fn with_periodic(self, periodic: bool) -> Self {
        Grid { periodic, ..self }
    }
    /// Number of nodes, nx · ny.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }
    /// Whether the grid has no nodes (nx or ny zero).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Area of one node, dx·dy.
    pub fn node_area(&self) -> f64 {
        self.dx * self.dy
    }
    /// |q| of a mode on a periodic grid of (ny_t, nx_t) nodes with this spacing.
    pub(crate) fn q_abs(&self, kx: usize, ky: i64, nx_t: usize, ny_t: usize) -> f64 {
        let qx = 2.0 * PI * kx as f64 / (nx_t as f64 * self.dx);
        let qy = 2.0 * PI * ky as f64 / (ny_t as f64 * self.dy);
        (qx * qx + qy * qy).sqrt()
    }
    /// Smallest non-zero |q| of the periodic grid.
    pub fn q_min(&self) -> f64 {
        2.0 * PI / (self.nx as f64 * self.dx).max(self.ny as f64 * self.dy)
    }
    /// Largest |q| of the periodic grid (the corner mode).
    pub fn q_max(&self) -> f64 {
        let qx = 2.0 * PI * (self.nx / 2) as f64 / (self.nx as f64 * self.dx);
        let qy = 2.0 * PI * (self.ny / 2) as f64 / (self.ny as f64 * self.dy);
        (qx * qx + qy * qy).sqrt()
    }
}
