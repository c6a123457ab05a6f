//! The solid's kernels against what they cannot fool: the lattice's surface Green's function
//! against a bond-by-bond real-space solve of a periodic slab, against plain elimination over
//! the layers of a deep finite slab, and in its small-q limit; the layer against a numerical
//! integration of the Navier equations across it and its two limits; and every solver on
//! every kernel.

use gfmd::contact::{evaluate, solve, Control, Interface, Options, Problem, Solver};
use gfmd::elastic::lattice::{self, blocks, bonds, inverse, surface_compliance, Mat3};
use gfmd::elastic::layer::{stiffness_ratio, thin_limit};
use gfmd::elastic::{green, stiffness, Grid, Kernel, Solid, LATTICE_MODULUS};
use std::f64::consts::PI;

/// G · E'|q|/2 of the lattice in lattice units (E' = 8/3, a = 1).
fn lattice_ratio(theta: f64, angle: f64) -> f64 {
    4.0 / 3.0 * theta * surface_compliance(theta * angle.cos(), theta * angle.sin())
}

/// The least-squares slope of log y against log x.
fn log_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// G·E'|q|/2 → 1 as q → 0, the deviation first order in q (measured: −θ/12 along an axis,
/// −0.104 θ along the diagonal), in every direction.
#[test]
fn lattice_reaches_the_continuum_at_small_q_at_first_order() {
    for angle in [0.0, 0.3, PI / 4.0] {
        let points: Vec<(f64, f64)> = [1e-4, 2e-4, 4e-4, 8e-4, 1.6e-3]
            .iter()
            .map(|&t| (t, (lattice_ratio(t, angle) - 1.0).abs()))
            .collect();
        let slope = log_slope(&points);
        assert!((slope - 1.0).abs() < 0.01, "angle {angle}: order {slope}");
        assert!(points[0].1 < 2e-5, "angle {angle}: {:e} at θ = 1e-4", points[0].1);
        let c = (lattice_ratio(1e-4, 0.0) - 1.0) / 1e-4;
        assert!((c + 1.0 / 12.0).abs() < 1e-3, "slope along x: {c}");
    }
    // Not the continuum: at the zone corner the lattice is twice as compliant (measured 2π/3).
    let corner = 4.0 / 3.0 * PI * 2f64.sqrt() * surface_compliance(PI, PI);
    assert!((corner - 2.0 * PI / 3.0).abs() < 1e-9, "corner {corner}");
}

/// The lattice's bulk is isotropic with λ = μ = 1: C11 = 3, C12 = C44 = 1 from the bonds, as
/// the energy density of a uniform strain ε, ½ Σ over bonds of (r·ε·r)²/|r|², per unit cell.
#[test]
fn lattice_bonds_give_unit_lame_constants() {
    let energy = |eps: [[f64; 3]; 3]| -> f64 {
        bonds()
            .iter()
            .map(|r| {
                let mut s = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        s += r[i] * eps[i][j] * r[j];
                    }
                }
                let r2: f64 = r.iter().map(|v| v * v).sum();
                0.25 * s * s / r2
            })
            .sum()
    };
    let e = 1e-3;
    let c11 = 2.0 * energy([[e, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]) / (e * e);
    // ε_xx = ε_yy = e: w = C11 e² + C12 e².
    let c12 = energy([[e, 0.0, 0.0], [0.0, e, 0.0], [0.0, 0.0, 0.0]]) / (e * e) - c11;
    // Shear ε_xy = ε_yx = e: w = 2 C44 e².
    let c44 = energy([[0.0, e, 0.0], [e, 0.0, 0.0], [0.0, 0.0, 0.0]]) / (2.0 * e * e);
    for (name, got, want) in [("C11", c11, 3.0), ("C12", c12, 1.0), ("C44", c44, 1.0)] {
        assert!((got - want).abs() < 1e-12, "{name} = {got}");
    }
}

/// A periodic slab of the lattice, `n` × `n` atoms a layer, `depth` free layers on a fixed
/// one, every bond of [`bonds`] a unit spring: its stiffness assembled bond by bond (each atom
/// its list of neighbours and 3×3 blocks), solved by conjugate gradients.
struct Slab {
    n: usize,
    depth: usize,
    /// Per atom: (neighbour, −n nᵀ) and the diagonal block.
    couplings: Vec<Vec<(usize, Mat3)>>,
    diagonal: Vec<Mat3>,
}

impl Slab {
    fn new(n: usize, depth: usize) -> Slab {
        let atoms = n * n * depth;
        let index = |x: i64, y: i64, z: usize| {
            (z * n + y.rem_euclid(n as i64) as usize) * n + x.rem_euclid(n as i64) as usize
        };
        let mut couplings = vec![Vec::new(); atoms];
        let mut diagonal = vec![[[0.0; 3]; 3]; atoms];
        for z in 0..depth {
            for y in 0..n as i64 {
                for x in 0..n as i64 {
                    let i = index(x, y, z);
                    for r in bonds() {
                        // Layer z + 1 is below z; above the surface there are no atoms, and
                        // the layer below the last free one is fixed.
                        let below = z as i64 - r[2] as i64;
                        if below < 0 {
                            continue;
                        }
                        let r2: f64 = r.iter().map(|v| v * v).sum();
                        let mut m = [[0.0; 3]; 3];
                        for a in 0..3 {
                            for b in 0..3 {
                                m[a][b] = r[a] * r[b] / r2;
                                diagonal[i][a][b] += m[a][b];
                            }
                        }
                        if (below as usize) < depth {
                            let j = index(x + r[0] as i64, y + r[1] as i64, below as usize);
                            let minus = m.map(|row| row.map(|v| -v));
                            couplings[i].push((j, minus));
                        }
                    }
                }
            }
        }
        Slab { n, depth, couplings, diagonal }
    }

    fn apply(&self, u: &[[f64; 3]], out: &mut [[f64; 3]]) {
        for (i, o) in out.iter_mut().enumerate() {
            let mut f = [0.0; 3];
            let mut add = |m: &Mat3, v: &[f64; 3]| {
                for a in 0..3 {
                    f[a] += m[a][0] * v[0] + m[a][1] * v[1] + m[a][2] * v[2];
                }
            };
            add(&self.diagonal[i], &u[i]);
            for (j, m) in &self.couplings[i] {
                add(m, &u[*j]);
            }
            *o = f;
        }
    }

    /// K u = f by conjugate gradients to a relative residual of `tol`.
    fn solve(&self, f: &[[f64; 3]], tol: f64) -> Vec<[f64; 3]> {
        let dot = |a: &[[f64; 3]], b: &[[f64; 3]]| -> f64 {
            a.iter().zip(b).map(|(x, y)| x[0] * y[0] + x[1] * y[1] + x[2] * y[2]).sum()
        };
        let atoms = self.n * self.n * self.depth;
        let mut u = vec![[0.0; 3]; atoms];
        let mut r = f.to_vec();
        let mut p = r.clone();
        let mut kp = vec![[0.0; 3]; atoms];
        let (norm_f, mut rr) = (dot(f, f).sqrt(), dot(&r, &r));
        for _ in 0..100_000 {
            if rr.sqrt() <= tol * norm_f {
                return u;
            }
            self.apply(&p, &mut kp);
            let alpha = rr / dot(&p, &kp);
            for i in 0..atoms {
                for a in 0..3 {
                    u[i][a] += alpha * p[i][a];
                    r[i][a] -= alpha * kp[i][a];
                }
            }
            let rr_new = dot(&r, &r);
            let beta = rr_new / rr;
            rr = rr_new;
            for i in 0..atoms {
                for a in 0..3 {
                    p[i][a] = r[i][a] + beta * p[i][a];
                }
            }
        }
        panic!("conjugate gradients did not converge");
    }
}

/// A unit normal force on one surface atom of a 16² periodic slab, balanced by −1/256 on
/// every surface atom (no q = 0 part, which the kernels leave out): the surface's normal
/// displacement is the inverse transform of the lattice kernel times the force, through the
/// library's convolver. The slab has 48 free layers on a fixed one: the softest mode it holds,
/// θ = 2π/16, feels the base as e^{−2θ·48} ≈ 6e-17 of itself; the CG stops at 1e-12 of the
/// force, which bounds the difference at 1e-9 of the largest displacement.
#[test]
fn lattice_kernel_is_the_real_space_slab_under_a_point_force() {
    let (n, depth) = (16, 48);
    let slab = Slab::new(n, depth);
    let mut f = vec![[0.0; 3]; n * n * depth];
    for (i, v) in f.iter_mut().take(n * n).enumerate() {
        v[2] = if i == n * 5 + 3 { 1.0 } else { 0.0 } - 1.0 / (n * n) as f64;
    }
    let u = slab.solve(&f, 1e-12);
    let surface: Vec<f64> = u[..n * n].iter().map(|v| v[2]).collect();
    let mean = surface.iter().sum::<f64>() / (n * n) as f64;
    assert!(mean.abs() < 1e-9, "no net force, no mean shift: {mean}");
    let solid = Solid { modulus: LATTICE_MODULUS, kernel: Kernel::Lattice { spacing: 1.0 } };
    let load: Vec<f64> = f[..n * n].iter().map(|v| v[2]).collect();
    let mut expected = vec![0.0; n * n];
    green(Grid::lattice(n, n), solid).apply(&load, &mut expected);
    let scale = expected.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(scale > 0.1, "a displacement to compare: {scale}");
    for i in 0..n * n {
        assert!(
            (surface[i] - expected[i]).abs() < 1e-9 * scale,
            "node {i}: slab {} kernel {}",
            surface[i],
            expected[i]
        );
    }
    // And the continuum is not it: a test of the lattice, not of any kernel.
    let mut continuum = vec![0.0; n * n];
    green(Grid::lattice(n, n), Solid::half_space(LATTICE_MODULUS)).apply(&load, &mut continuum);
    let off = (0..n * n).map(|i| (continuum[i] - surface[i]).abs()).fold(0.0, f64::max);
    assert!(off > 1e-2 * scale, "continuum within {off:e} of the lattice");
}

/// The surface compliance of a finite slab at one mode, `depth` free layers on a fixed one,
/// by eliminating the layers one by one from the base up (the Schur complement of each).
fn finite_slab_compliance(tx: f64, ty: f64, depth: usize) -> f64 {
    let (surface, bulk, a) = blocks(tx, ty);
    let at = |m: &Mat3| -> Mat3 { std::array::from_fn(|i| std::array::from_fn(|j| m[j][i])) };
    let mul = |x: &Mat3, y: &Mat3| -> Mat3 {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| x[i][k] * y[k][j]).sum()))
    };
    let mut s = bulk;
    for layer in (0..depth - 1).rev() {
        let own = if layer == 0 { surface } else { bulk };
        let correction = mul(&mul(&a, &inverse(&s)), &at(&a));
        s = std::array::from_fn(|i| std::array::from_fn(|j| own[i][j] - correction[i][j]));
    }
    inverse(&s)[2][2]
}

/// A deep slab is the semi-infinite lattice once its depth D ≫ 1/q: at θ = 0.02 the finite
/// slab differs by more than 10 % at θD = 0.5, and by less than 1e-10 at θD = 40, each depth
/// closer than the one before.
#[test]
fn deep_finite_slab_converges_to_the_semi_infinite_lattice() {
    let (tx, ty) = (0.016f64, 0.012f64);
    let theta = (tx * tx + ty * ty).sqrt();
    let infinite = surface_compliance(tx, ty);
    let mut last = f64::INFINITY;
    for qd in [0.5f64, 2.0, 5.0, 10.0, 20.0, 40.0] {
        let depth = (qd / theta).round() as usize;
        let diff = (finite_slab_compliance(tx, ty, depth) / infinite - 1.0).abs();
        // Each depth closer, until the round-off of the 2000 eliminations (6.6e-13).
        assert!(diff < last || diff < 1e-11, "θD = {qd}: {diff:e} after {last:e}");
        if qd == 0.5 {
            assert!(diff > 0.1, "θD = 0.5: {diff:e}");
        }
        if qd == 40.0 {
            assert!(diff < 1e-10, "θD = 40: {diff:e}");
        }
        last = diff;
    }
}

/// A grid of spacing a under a solid of modulus E on the lattice kernel, and the cosine wave
/// of mode (3, 5) on it.
fn scaled_lattice() -> (Grid, Solid, Vec<f64>, f64) {
    let (n, a, e) = (32, 0.25, 7.0);
    let grid = Grid { nx: n, ny: n, dx: a, dy: a, periodic: true };
    let solid = Solid { modulus: e, kernel: Kernel::Lattice { spacing: a } };
    let (kx, ky) = (3usize, 5usize);
    let wave: Vec<f64> = (0..n * n)
        .map(|i| (2.0 * PI * ((i % n * kx + i / n * ky) as f64) / n as f64).cos())
        .collect();
    let g = surface_compliance(2.0 * PI * kx as f64 / n as f64, 2.0 * PI * ky as f64 / n as f64);
    (grid, solid, wave, 8.0 / 3.0 * a / e * g)
}

/// E' and a scale the lattice: G = (8/3)(a/E') g(q a), through the convolver on a grid of
/// spacing a.
#[test]
fn lattice_kernel_scales_as_spacing_over_modulus() {
    let (grid, solid, wave, want) = scaled_lattice();
    let mut u = vec![0.0; wave.len()];
    green(grid, solid).apply(&wave, &mut u);
    for i in 0..wave.len() {
        assert!((u[i] - want * wave[i]).abs() < 1e-12 * want, "node {i}");
    }
}

/// The lattice's stiffness is its compliance's inverse, mode by mode.
#[test]
fn lattice_stiffness_inverts_its_compliance() {
    let (grid, solid, wave, want) = scaled_lattice();
    let u: Vec<f64> = wave.iter().map(|w| want * w).collect();
    let mut p = vec![0.0; wave.len()];
    stiffness(grid, solid).apply(&u, &mut p);
    for i in 0..wave.len() {
        assert!((p[i] - wave[i]).abs() < 1e-11, "node {i}: {} vs {}", p[i], wave[i]);
    }
}

/// The table is built once per grid and shared.
#[test]
fn lattice_table_is_built_once_per_grid() {
    let t1 = lattice::table(24, 24, 1.0, 1.0);
    let t2 = lattice::table(24, 24, 1.0, 1.0);
    assert!(std::sync::Arc::ptr_eq(&t1, &t2));
}

/// The table is the surface compliance with the lattice's x ↔ y symmetry, on a square grid
/// (filled by mirroring) as on a rectangular one (computed mode by mode).
#[test]
fn lattice_table_is_the_surface_compliance_on_any_grid_shape() {
    let square = lattice::Table::build(24, 24, 1.0, 1.0);
    let wide = lattice::Table::build(48, 24, 2.0, 1.0);
    for k in 0..=12i64 {
        for l in 0..=12i64 {
            let direct = surface_compliance(2.0 * PI * k as f64 / 24.0, 2.0 * PI * l as f64 / 24.0);
            let want = if k == 0 && l == 0 { 0.0 } else { direct };
            assert!((square.at(k, l) - want).abs() <= 1e-12 * want, "({k}, {l})");
            assert!((square.at(k, l) - square.at(l, k)).abs() <= 1e-12 * want, "({k}, {l})");
            assert!((wide.at(k, l) - want).abs() <= 1e-12 * want, "({k}, {l}) on 48×24");
        }
    }
}

/// The Navier equations of plane strain across a layer, for the mode q: y = (U, U', W, W') with
/// u_x = i U e^{iqx}, u_z = W e^{iqx}, integrated by RK4 from the base (U = W = 0) for two
/// starts and combined so that the top has no shear and a unit pressure. Returns K/(E'q/2).
fn navier_layer(q: f64, thickness: f64, poisson: f64) -> f64 {
    let e = 1.0;
    let mu = e / (2.0 * (1.0 + poisson));
    let lam = e * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
    let rhs = |y: [f64; 4]| -> [f64; 4] {
        [
            y[1],
            ((lam + 2.0 * mu) * q * q * y[0] - (lam + mu) * q * y[3]) / mu,
            y[3],
            (mu * q * q * y[2] + (lam + mu) * q * y[1]) / (lam + 2.0 * mu),
        ]
    };
    let steps = 20_000;
    let h = thickness / steps as f64;
    let integrate = |mut y: [f64; 4]| {
        for _ in 0..steps {
            let k1 = rhs(y);
            let k2 = rhs(std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
            let k3 = rhs(std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
            let k4 = rhs(std::array::from_fn(|i| y[i] + h * k3[i]));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    };
    let (a, b) = (integrate([0.0, 1.0, 0.0, 0.0]), integrate([0.0, 0.0, 0.0, 1.0]));
    // Shear σ_xz ∝ U' + qW, normal σ_zz = −λqU + (λ + 2μ)W' at the top.
    let shear = |y: &[f64; 4]| y[1] + q * y[2];
    let normal = |y: &[f64; 4]| -lam * q * y[0] + (lam + 2.0 * mu) * y[3];
    let det = shear(&a) * normal(&b) - shear(&b) * normal(&a);
    // c_a a + c_b b with zero shear and normal stress −1 (a unit pressure).
    let (ca, cb) = (shear(&b) / det, -shear(&a) / det);
    let w_top = ca * a[2] + cb * b[2];
    let e_prime = e / (1.0 - poisson * poisson);
    (1.0 / -w_top) / (0.5 * e_prime * q)
}

#[test]
fn layer_is_the_navier_solution_across_it() {
    for poisson in [0.0, 0.25, 0.4, -0.3, 0.49] {
        for (q, t) in [(0.1, 1.0), (1.0, 1.0), (0.05, 3.0), (2.0, 1.5), (0.3, 2.0)] {
            let closed = stiffness_ratio(q * t, poisson);
            let numeric = navier_layer(q, t, poisson);
            assert!(
                (closed / numeric - 1.0).abs() < 1e-9,
                "ν {poisson}, q {q}, T {t}: {closed} vs {numeric}"
            );
        }
    }
}

/// qT → ∞ is the half-space; qT → 0 the oedometric stiffness E(1 − ν)/((1 + ν)(1 − 2ν))/T,
/// approached at second order in qT, at fourth where the second-order term vanishes (ν = 0
/// and 1/4, measured: 5.0e-10 and 3.0e-10 at qT = 0.01 in 40-digit arithmetic); the two
/// forms of R meet at qT = 1/2.
#[test]
fn layer_kernel_meets_its_asymptotes_at_both_thicknesses() {
    for (poisson, expected_order) in [(0.0, 4.0), (0.25, 4.0), (0.45, 2.0), (-0.3, 2.0)] {
        assert!((stiffness_ratio(40.0, poisson) - 1.0).abs() < 1e-15);
        assert_eq!(stiffness_ratio(1e6, poisson), 1.0);
        let oedometric = |s: f64| stiffness_ratio(s, poisson) * s / 2.0 / thin_limit(poisson);
        let (d1, d2) = ((oedometric(1e-1) - 1.0).abs(), (oedometric(1e-2) - 1.0).abs());
        assert!(d1 < 0.03 && d2 < 3e-4, "ν {poisson}: {d1:e}, {d2:e}");
        let order = (d1 / d2).log10();
        assert!((order - expected_order).abs() < 0.02, "ν {poisson}: order {order}");
        // E'(1 − ν)²/(1 − 2ν) is E(1 − ν)/((1 + ν)(1 − 2ν)) with E = E'(1 − ν²).
        let e = 1.0 - poisson * poisson;
        let direct = e * (1.0 - poisson) / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
        assert!((thin_limit(poisson) - direct).abs() < 1e-15);
        let (below, above) = (stiffness_ratio(0.5 - 1e-12, poisson), stiffness_ratio(0.5, poisson));
        assert!((below / above - 1.0).abs() < 1e-10, "ν {poisson}: {below} vs {above}");
    }
}

fn rough(n: usize, seed: u64) -> Vec<f64> {
    use gfmd::surface::{generate, Normalisation, SurfaceSpec};
    let spec = SurfaceSpec {
        nx: n,
        ny: n,
        hurst: 0.3,
        ql: 1.0,
        qs: n as f64 / 8.0,
        normalisation: Normalisation::RmsSlope(0.031),
        seed,
    };
    generate(&spec).unwrap().into_raw_vec_and_offset().0
}

/// The kernels beside the half-space.
const KERNELS: [Kernel; 2] =
    [Kernel::Lattice { spacing: 1.0 }, Kernel::Layer { thickness: 4.0, poisson: 0.3 }];

/// A 64² rough surface under p̄ = 0.004 on `kernel`.
fn loaded(h: &[f64], kernel: Kernel) -> Problem<'_> {
    Problem {
        heights: h,
        grid: Grid::lattice(64, 64),
        solid: Solid { modulus: LATTICE_MODULUS, kernel },
        control: Control::Pressure(0.004),
        interface: Interface::HardWall,
    }
}

/// Every solver solves every kernel to the pressure of a tight bccg solve.
#[test]
fn every_solver_takes_every_kernel() {
    let h = rough(64, 7);
    for kernel in KERNELS {
        let problem = loaded(&h, kernel);
        let reference = solve(&problem, &Options { tol: 1e-12, ..Default::default() }).unwrap();
        assert!(reference.converged);
        let norm = reference.pressure.iter().map(|p| p * p).sum::<f64>().sqrt();
        for solver in Solver::ALL {
            let sol =
                solve(&problem, &Options { solver, tol: 1e-9, ..Default::default() }).unwrap();
            assert!(sol.converged, "{kernel:?} {}", solver.name());
            let diff: f64 = sol
                .pressure
                .iter()
                .zip(&reference.pressure)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            assert!(diff < 1e-6 * norm, "{kernel:?} {}: {:e}", solver.name(), diff / norm);
        }
    }
}

/// Displacement control at the approach of the load-controlled solution gives its load back,
/// on every kernel.
#[test]
fn displacement_control_takes_every_kernel() {
    let h = rough(64, 7);
    for kernel in KERNELS {
        let problem = loaded(&h, kernel);
        let reference = solve(&problem, &Options { tol: 1e-12, ..Default::default() }).unwrap();
        let top = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let approach = top - evaluate(&problem, &reference.pressure).rigid_position;
        let by_approach = Problem { control: Control::Approach(approach), ..problem };
        for solver in [Solver::Bccg, Solver::Cg] {
            let sol =
                solve(&by_approach, &Options { solver, tol: 1e-10, ..Default::default() }).unwrap();
            assert!(
                (sol.mean_pressure / 0.004 - 1.0).abs() < 1e-6,
                "{kernel:?} {}: p̄ {}",
                solver.name(),
                sol.mean_pressure
            );
        }
    }
}

/// A kernel the grid cannot take is refused where the problem is checked.
#[test]
fn kernels_beside_the_half_space_are_refused_on_a_free_boundary() {
    let h = rough(16, 1);
    for kernel in
        [Kernel::Lattice { spacing: 1.0 }, Kernel::Layer { thickness: 2.0, poisson: 0.25 }]
    {
        let problem = Problem {
            heights: &h,
            grid: Grid::lattice(16, 16).with_periodic(false),
            solid: Solid { modulus: LATTICE_MODULUS, kernel },
            control: Control::Pressure(0.002),
            interface: Interface::HardWall,
        };
        let err = solve(&problem, &Options::default()).unwrap_err().to_string();
        assert!(err.contains("periodic"), "{err}");
    }
}

/// A layer far thicker than the grid is the half-space, also where (qT)² and 2qT overflow:
/// R is 1, never the NaN of inf · 0.
#[test]
fn layer_of_any_finite_thickness_has_a_finite_stiffness() {
    for poisson in [0.0, 0.25, 0.5, -0.9] {
        for s in [800.0, 1e154, 1e200, 1e300, f64::MAX] {
            assert_eq!(stiffness_ratio(s, poisson), 1.0, "ν {poisson}, qT {s:e}");
        }
    }
}
