//! The surface Green's function of the semi-infinite simple-cubic lattice with nearest- and
//! next-nearest-neighbour central springs of equal stiffness k, the (001) face free and
//! frictionless.
//!
//! Springs k along the 6 bonds ⟨100⟩ (length a) and the 12 bonds ⟨110⟩ (length √2 a) give
//! C11 = 3k/a and C12 = C44 = k/a: isotropic (C11 − C12 = 2 C44), λ = μ = k/a, ν = 1/4 and
//! E' = 8k/(3a). The lattice is defined with k = 1 and a = 1 (lattice units); a solid of
//! effective modulus E' and spacing a is the same lattice with k = 3E'a/8, so its compliance
//! per unit pressure is (8/3)(a/E') g(q a), g the one computed here.
//!
//! At in-plane wavevector θ = q a and zero frequency the layers parallel to the surface couple
//! only to their neighbours: the stiffness matrix is block tridiagonal with 3×3 blocks, D_s (the
//! surface layer), D (a bulk layer) on the diagonal and A, Aᵀ beside it, all built here from the
//! bond vectors. Multiplying the z components by i makes every block real (the imaginary parts
//! of A sit in its xz and yz entries only, and the diagonal blocks have none), and leaves the
//! zz element of the inverse as it is. The surface block of the inverse is found by decimation
//! (Guinea et al. 1983; Lopez Sancho et al. 1985): each step eliminates every other layer,
//! doubling the depth the couplings reach, so that it converges in about log₂(1/θ) + 6 steps.
//! With zero tangential force on the surface, its normal compliance is the zz element of that
//! block: g(θ) = [G_s(θ)]_zz.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// A real 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// The bond vectors of one atom (lattice units): the 6 nearest neighbours ⟨100⟩ and the 12
/// next-nearest ⟨110⟩, every spring of stiffness 1.
pub fn bonds() -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(18);
    for i in -1i32..=1 {
        for j in -1i32..=1 {
            for l in -1i32..=1 {
                let r2 = i * i + j * j + l * l;
                if r2 == 1 || r2 == 2 {
                    out.push([i as f64, j as f64, l as f64]);
                }
            }
        }
    }
    out
}

/// n nᵀ of a bond vector r, n = r/|r|: the stiffness of a central spring of unit stiffness.
fn projector(r: &[f64; 3]) -> Mat3 {
    let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let mut m = [[0.0; 3]; 3];
    for (a, row) in m.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = r[a] * r[b] / r2;
        }
    }
    m
}

/// The blocks of the layered stiffness at in-plane wavevector (θx, θy), z components taken
/// times i: (D_s, D, A), with layer n + 1 below layer n, K_{n,n+1} = A and K_{n+1,n} = Aᵀ.
pub fn blocks(theta_x: f64, theta_y: f64) -> (Mat3, Mat3, Mat3) {
    let (mut surface, mut bulk, mut a) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [[0.0; 3]; 3]);
    for r in bonds() {
        let m = projector(&r);
        let phase = theta_x * r[0] + theta_y * r[1];
        for i in 0..3 {
            for j in 0..3 {
                if r[2] == 0.0 {
                    // In the layer: the atom and its image at r∥, summed over ±r∥.
                    let v = m[i][j] * (1.0 - phase.cos());
                    surface[i][j] += v;
                    bulk[i][j] += v;
                    continue;
                }
                bulk[i][j] += m[i][j];
                if r[2] < 0.0 {
                    surface[i][j] += m[i][j];
                    // −n nᵀ e^{iθ·r∥}: the cosine in the in-plane and zz entries, i·sine in
                    // the xz and yz ones, which the factor i on z makes −sine (row in-plane,
                    // column z) and +sine (row z, column in-plane).
                    let z_i = i == 2;
                    let z_j = j == 2;
                    a[i][j] -= match (z_i, z_j) {
                        (false, true) => -m[i][j] * phase.sin(),
                        (true, false) => m[i][j] * phase.sin(),
                        _ => m[i][j] * phase.cos(),
                    };
                }
            }
        }
    }
    (surface, bulk, a)
}

fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// The inverse of a 3×3 matrix by its adjugate.
pub fn inverse(m: &Mat3) -> Mat3 {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    let mut inv = [[0.0; 3]; 3];
    for (i, row) in inv.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = c(j, i) / det;
        }
    }
    inv
}

fn max_abs(m: &Mat3) -> f64 {
    m.iter().flatten().fold(0.0, |a, v| a.max(v.abs()))
}

/// The most decimation steps made: 2⁶⁰ layers, far beyond 1/θ on any grid a machine holds.
const MAX_STEPS: usize = 60;

/// g(θ) = \[G_s\]_zz: the normal displacement of the surface under a unit normal force per
/// atom with in-plane wavevector θ = (θx, θy) (k = 1, a = 1), the tangential forces zero.
/// Infinite at θ = 0 (the rigid translation).
pub fn surface_compliance(theta_x: f64, theta_y: f64) -> f64 {
    let (mut es, mut e, a) = blocks(theta_x, theta_y);
    let mut b = transpose(&a);
    let mut a = a;
    for _ in 0..MAX_STEPS {
        let g = inverse(&e);
        let (ag, bg) = (mul(&a, &g), mul(&b, &g));
        let (agb, bga) = (mul(&ag, &b), mul(&bg, &a));
        let (a_next, b_next) = (mul(&ag, &a), mul(&bg, &b));
        for i in 0..3 {
            for j in 0..3 {
                es[i][j] -= agb[i][j];
                e[i][j] -= agb[i][j] + bga[i][j];
                a[i][j] = -a_next[i][j];
                b[i][j] = -b_next[i][j];
            }
        }
        // The next correction of D_s is of order |A|²/|D|: below round-off once |A| is.
        if max_abs(&a).max(max_abs(&b)) <= 1e-14 * max_abs(&e) {
            break;
        }
    }
    inverse(&es)[2][2]
}

fn transpose(m: &Mat3) -> Mat3 {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = m[j][i];
        }
    }
    t
}

/// g at every mode (|kx|, |ky|) ≤ (nx/2, ny/2) of a periodic grid, θ = 2π k · (a/dx) / n in
/// each direction: row |ky|, column |kx|, (nx/2 + 1) wide; 0 at k = 0.
pub struct Table {
    width: usize,
    values: Vec<f64>,
}

impl Table {
    /// g at mode (kx, ky) (signed, |k| at most half the grid).
    pub fn at(&self, kx: i64, ky: i64) -> f64 {
        self.values[ky.unsigned_abs() as usize * self.width + kx.unsigned_abs() as usize]
    }
}

type TableCache = Mutex<HashMap<(usize, usize, u64, u64), Arc<Table>>>;

/// The table of an nx × ny grid whose nodes are `per_x` and `per_y` lattice spacings apart
/// along x and y (`a/dx`, `a/dy`), built once (over rows with rayon) and then shared.
pub fn table(nx: usize, ny: usize, per_x: f64, per_y: f64) -> Arc<Table> {
    static CACHE: OnceLock<TableCache> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    let key = (nx, ny, per_x.to_bits(), per_y.to_bits());
    if let Some(t) = cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return Arc::clone(t);
    }
    let built = Arc::new(Table::build(nx, ny, per_x, per_y));
    cache.lock().unwrap_or_else(|e| e.into_inner()).insert(key, Arc::clone(&built));
    built
}

impl Table {
    /// The table, built afresh (what [`table`] caches): one decimation a mode, over rows with
    /// rayon, half of them on a square grid of square pixels.
    pub fn build(nx: usize, ny: usize, per_x: f64, per_y: f64) -> Table {
        use rayon::prelude::*;
        use std::f64::consts::PI;
        let (width, rows) = (nx / 2 + 1, ny / 2 + 1);
        let theta = |k: usize, n: usize, per: f64| 2.0 * PI * k as f64 / n as f64 * per;
        // The lattice is symmetric under x ↔ y: on a square grid of square pixels, the modes
        // below the diagonal are those above it.
        let mirrored = nx == ny && per_x == per_y;
        let mut values = vec![0.0; width * rows];
        values.par_chunks_mut(width).enumerate().for_each(|(ky, row)| {
            let ty = theta(ky, ny, per_y);
            let end = if mirrored { ky + 1 } else { width };
            for (kx, v) in row.iter_mut().enumerate().take(end) {
                *v = match (kx, ky) {
                    (0, 0) => 0.0,
                    _ => surface_compliance(theta(kx, nx, per_x), ty),
                };
            }
        });
        if mirrored {
            for ky in 0..rows {
                for kx in ky + 1..width {
                    values[ky * width + kx] = values[kx * width + ky];
                }
            }
        }
        Table { width, values }
    }
}
