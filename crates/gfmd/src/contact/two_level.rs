//! The coarse half of bccg's preconditioner: blocks of B × B nodes, solved together.
//!
//! Why: on a fragmented free set (many small contact patches, as on surfaces rough down to a
//! few nodes) the stiffness restricted to the free set, K_FF, is much stiffer than the inverse
//! of the restricted compliance G_FF for pressure changes that are smooth over many patches.
//! The eigenvalues of K_FF G_FF lie in [1, λ_max], and λ_max grows with the grid: measured on
//! the free sets of converged solves (H = 0.3, q_s = N/2, 7 % contact, ARPACK on the operator)
//! λ_max = 8.9, 14, 24, 43 at 256², 512², 1024², 2048², so that with the stiffness alone the
//! iterations grow with the grid.
//!
//! What: with Z the free nodes of each block (one column a block), Π = Z (ZᵀZ)⁻¹ Zᵀ the block
//! means over F, and Ẽ ≈ Zᵀ G Z the compliance between blocks,
//!   z = (I − Π) χ_F K(χ_F g) + Z Ẽ⁻¹ Zᵀ g:
//! the stiffness keeps what varies inside a block, a coarse solve sets the block means. Ẽ
//! takes two blocks' mutual compliance as n_I n_J times the mean compliance between the two
//! blocks fully loaded (`elastic::block_green`, a convolution on the grid of blocks), and a
//! block's own compliance as that of its n free nodes with the mean pair compliance ḡ of a
//! full block: n g₀ + n(n − 1) ḡ, exact for n = 1 and n = B², so that Ẽ is exact where blocks
//! are in full contact and positive definite. It is solved by a conjugate gradient
//! preconditioned with the coarse stiffness, to a tenth of the start's residual (five to seven
//! iterations: tighter saves no outer iterations and costs applications, looser costs outer
//! iterations; the outer iteration takes Polak–Ribière's β, which tolerates a preconditioner
//! that changes a little between iterations). bccg uses it on free sets of islands once they
//! have nearly settled (`SETTLED` there), on free sets of patches over the blocks whose free
//! pattern held over the last step (`CHURNING` there): those it leaves out keep one level. The
//! coarse operator is made the first time a solve asks for it, so that solves on resolved
//! surfaces pay only one pass over the free set (one byte a node) an iteration for it.
//!
//! Measured on the same fixed free sets (a conjugate gradient on G_FF to 1e-8 from a random
//! right-hand side, numpy): 23 → 17 iterations at 256², 38 → 16 at 1024², 50 → 18 at 2048²,
//! and at 15 % contact, q_s = N/16, 36 → 19 at 2048². B = 4 gave 15 at 1024², B = 16 gave 21;
//! the exact block compliance instead of n g₀ + n(n − 1) ḡ changed 21 to 19 at most.

use crate::elastic;
use crate::fft::Convolver;
use crate::slab::Slab;
use rayon::prelude::*;
use std::sync::Arc;

/// Block side, in nodes.
pub(super) const B: usize = 8;
/// Coarse solve: to this fraction of its start's residual, in at most this many iterations.
const INNER_TOL: f64 = 0.1;
const INNER_MAX: usize = 20;
/// Where the coarse solve pays, by the mean number of free nodes in the blocks that have any
/// (of B² = 64): below `FRAGMENTED` on any grid, below `FRAGMENTED_LARGE` from `LARGE` blocks a
/// side (2048²). Measured in applications (fine + coarse start), one level against two, H = 0.3:
/// mean fills 4–5 (q_s = N/2, 5–7 % contact): 59.5 → 53 at 128², 72 → 61.5 at 256², 95 → 76
/// at 512², 161 → 103 at 2048², 280 → 152 at 4096²; fill 15.5 at 512² (q_s = 64): 67 → 78.5;
/// 24.7 at 1024²: 76 → 87; at 2048² 28 (q_s = 128, 15 %): 116 → 106, 35.8 (q_s = 64, 5 %):
/// 80 → 85; at 4096² 24.7–28.4 (q_s = 256): 122 → 119, 163 → 152, 36–46 (q_s = 64–128,
/// H = 0.3 and 0.8): 75–121 → 84–133.
/// These fills were measured with the coarse solve over every block (the islands' rule).
const FRAGMENTED: f64 = 12.0;
const FRAGMENTED_LARGE: f64 = 32.0;
const LARGE: usize = 256;

/// Which blocks with free nodes a coarse solve takes.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) enum Blocks {
    /// Every block with free nodes.
    Every,
    /// Only the blocks whose free pattern held over the last step.
    Held,
}

/// How the free set fills the blocks (`FRAGMENTED`), which decides how the coarse solve is used.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) enum Fragmentation {
    /// Few free nodes in each occupied block: islands of one or a few nodes.
    Islands,
    /// On large grids, blocks partly filled by patches of many nodes.
    Patches,
    /// Blocks mostly full: the coarse solve does not pay.
    Resolved,
}

pub(super) struct TwoLevel {
    grid: elastic::Grid,
    solid: elastic::Solid,
    nx: usize,
    cx: usize,
    /// The ranks the fine field is shared by, in bands of whole block rows, and the same ranks
    /// over the grid of blocks, each holding the block rows of its band: every block vector
    /// here and the coarse problem are shared as the fine field is (none if one process).
    slab: Option<Arc<Slab>>,
    blocks: Option<Arc<Slab>>,
    /// The coarse operator and preconditioner, made the first time they are needed.
    coarse: Option<Coarse>,
    /// Each block's free nodes as a bit pattern (bit 8·row + column), from the last `observe`,
    /// and whether it was the same in the observation before (this rank's blocks).
    pattern: Vec<u64>,
    unchanged: Vec<bool>,
    /// Free nodes of the blocks the coarse solve takes (n; zero for the others), Zᵀg, the
    /// coarse solution, and what is added to the preconditioned gradient on each block's free
    /// nodes (coarse solution − block mean): empty until the first `gather`.
    count: Vec<f64>,
    rhs: Vec<f64>,
    solution: Vec<f64>,
    shift: Vec<f64>,
    /// One coarse application in fine-grid applications.
    cost_ratio: f64,
    /// Coarse applications so far.
    applications: usize,
}

struct Coarse {
    green: Convolver,
    stiffness: Convolver,
    /// A block's own compliance less the coarse convolution's diagonal, by free-node count.
    own: Vec<f64>,
    work: [Vec<f64>; 4],
    scratch: Vec<f64>,
}

impl Coarse {
    /// The operators of the grid of blocks, over the ranks of `blocks` if given (`m`: this
    /// rank's blocks).
    fn new(
        grid: elastic::Grid,
        solid: elastic::Solid,
        blocks: Option<&Arc<Slab>>,
        m: usize,
    ) -> Coarse {
        let coarse = elastic::Grid {
            nx: grid.nx / B,
            ny: grid.ny / B,
            dx: grid.dx * B as f64,
            dy: grid.dy * B as f64,
            ..grid
        };
        let b2 = (B * B) as f64;
        // A block of n free nodes: n g₀ + n(n − 1) ḡ, less the n² S/B⁴ of the coarse
        // convolution's diagonal (S: the compliance of the full block, so that ḡ makes it
        // exact at n = B²): n (g₀ − ḡ)(1 − n/B²) ≥ 0.
        let g0 = elastic::block_compliance(grid, solid, 1);
        let pair = (elastic::block_compliance(grid, solid, B) - b2 * g0) / (b2 * b2 - b2);
        let own = (0..=B * B).map(|n| n as f64).map(|n| n * (g0 - pair) * (1.0 - n / b2)).collect();
        let (green, stiffness) = match blocks {
            Some(s) => (
                elastic::block_green_on_slab(grid, solid, B, Arc::clone(s)),
                elastic::stiffness_on_slab(coarse, solid, Arc::clone(s)),
            ),
            None => (elastic::block_green(grid, solid, B), elastic::stiffness(coarse, solid)),
        };
        Coarse {
            green,
            stiffness,
            own,
            work: std::array::from_fn(|_| vec![0.0; m]),
            scratch: vec![0.0; m],
        }
    }
}

impl TwoLevel {
    /// Whether a grid has a two-level correction: periodic, divided into blocks, at least 8
    /// blocks a side.
    pub(super) fn applies(grid: elastic::Grid) -> bool {
        grid.periodic
            && grid.nx % B == 0
            && grid.ny % B == 0
            && grid.nx / B >= 8
            && grid.ny / B >= 8
    }

    /// On the grids where it `applies`, over the ranks of `slab` if given (whose bands must be
    /// whole block rows). Cheap: the coarse operator is made when a solve first asks for it.
    pub(super) fn new(
        grid: elastic::Grid,
        solid: elastic::Solid,
        slab: Option<&Arc<Slab>>,
    ) -> Option<TwoLevel> {
        if !TwoLevel::applies(grid) {
            return None;
        }
        let (cx, cy) = (grid.nx / B, grid.ny / B);
        let blocks = match slab {
            Some(s) => {
                // Bands of whole block rows over the fine grid are the same bands over the
                // grid of blocks.
                let blocks = s.coarse(cy, cx, 1).ok()?;
                let aligned = s
                    .rows
                    .iter()
                    .zip(&blocks.rows)
                    .all(|(f, b)| (f.start, f.end) == (b.start * B, b.end * B));
                assert!(aligned, "the fine bands are whole block rows");
                Some(Arc::new(blocks))
            }
            None => None,
        };
        let m = blocks.as_ref().map_or(cy, |b| b.my_rows().len()) * cx;
        Some(TwoLevel {
            grid,
            solid,
            nx: grid.nx,
            cx,
            slab: slab.cloned(),
            blocks,
            coarse: None,
            pattern: vec![0; m],
            unchanged: vec![false; m],
            count: Vec::new(),
            rhs: Vec::new(),
            solution: Vec::new(),
            shift: Vec::new(),
            cost_ratio: 1.0 / (B * B) as f64,
            applications: 0,
        })
    }

    /// The coarse applications so far, in fine-grid applications.
    pub(super) fn cost(&self) -> f64 {
        self.applications as f64 * self.cost_ratio
    }

    /// Block sums of `value(field)` over the free nodes of the blocks the coarse solve takes
    /// (this rank's rows and blocks).
    fn block_sums(
        &self,
        field: &[f64],
        free: &[u8],
        value: impl Fn(f64) -> f64 + Sync,
        out: &mut [f64],
    ) {
        let (nx, cx) = (self.nx, self.cx);
        out.par_chunks_mut(cx).zip(self.count.par_chunks(cx)).enumerate().for_each(
            |(by, (sums, n))| {
                sums.fill(0.0);
                for y in by * B..(by + 1) * B {
                    let (f, v) = (&free[y * nx..][..nx], &field[y * nx..][..nx]);
                    for (bx, (f, v)) in f.chunks_exact(B).zip(v.chunks_exact(B)).enumerate() {
                        if n[bx] > 0.0 {
                            sums[bx] += f
                                .iter()
                                .zip(v)
                                .filter(|(f, _)| **f != 0)
                                .map(|(_, v)| value(*v))
                                .sum::<f64>();
                        }
                    }
                }
            },
        );
    }

    /// Σ over every block of `term(block)` (this rank's blocks), added by block rows in row
    /// order, over the ranks too: the same number on every rank and in one process.
    fn sum_over_blocks(&self, term: impl Fn(usize) -> f64 + Sync) -> f64 {
        let cx = self.cx;
        let rows: Vec<[f64; 1]> = (0..self.pattern.len() / cx)
            .into_par_iter()
            .map(|by| [(by * cx..(by + 1) * cx).map(&term).sum::<f64>()])
            .collect();
        crate::slab::sum_rows(self.blocks.as_ref(), &rows)[0]
    }

    /// Reads the free set's pattern in each block (one byte a node; this rank's rows) and says
    /// how fragmented it is, by the mean number of free nodes in the blocks that have any.
    pub(super) fn observe(&mut self, free: &[u8]) -> Fragmentation {
        let (nx, cx) = (self.nx, self.cx);
        self.pattern
            .par_chunks_mut(cx)
            .zip(self.unchanged.par_chunks_mut(cx))
            .enumerate()
            .for_each(|(by, (pattern, unchanged))| {
                let mut next = vec![0u64; cx];
                for r in 0..B {
                    let f = &free[(by * B + r) * nx..][..nx];
                    for (bits, f) in next.iter_mut().zip(f.chunks_exact(B)) {
                        for (c, f) in f.iter().enumerate() {
                            *bits |= ((*f != 0) as u64) << (B * r + c);
                        }
                    }
                }
                for ((p, u), q) in pattern.iter_mut().zip(unchanged.iter_mut()).zip(next) {
                    (*u, *p) = (*p == q, q);
                }
            });
        let (nodes, blocks) = self
            .pattern
            .iter()
            .fold((0u64, 0u64), |(s, k), p| (s + p.count_ones() as u64, k + (*p != 0) as u64));
        // Counts below 2^53: exact as float64, in any order.
        let [nodes, blocks] = match &self.blocks {
            Some(b) => b.sum([nodes as f64, blocks as f64]),
            None => [nodes as f64, blocks as f64],
        };
        let fill = if blocks > 0.0 { nodes / blocks } else { 0.0 };
        if fill < FRAGMENTED {
            Fragmentation::Islands
        } else if self.cx.min(self.grid.ny / B) >= LARGE && fill < FRAGMENTED_LARGE {
            Fragmentation::Patches
        } else {
            Fragmentation::Resolved
        }
    }

    /// From the rigid surface over the sheet (hu, the gap on F being c − hu) and the free set
    /// (this rank's rows of both): Zᵀg over the blocks the coarse solve takes, those whose
    /// pattern `observe` found unchanged (`Blocks::Held`) or all of them (`Blocks::Every`).
    /// False if there are none (on any rank).
    pub(super) fn gather(&mut self, hu: &[f64], c: f64, free: &[u8], blocks: Blocks) -> bool {
        // The block vectors are made here, so that solves that never ask keep none.
        let m = self.pattern.len();
        for v in [&mut self.count, &mut self.rhs, &mut self.solution, &mut self.shift] {
            v.resize(m, 0.0);
        }
        for ((n, p), u) in self.count.iter_mut().zip(&self.pattern).zip(&self.unchanged) {
            *n = if blocks == Blocks::Every || *u { p.count_ones() as f64 } else { 0.0 };
        }
        let none_here = self.count.iter().all(|n| *n == 0.0);
        let none = match &self.blocks {
            Some(b) => !b.any(!none_here),
            None => none_here,
        };
        if none {
            return false;
        }
        let mut rhs = std::mem::take(&mut self.rhs);
        self.block_sums(hu, free, |hu| c - hu, &mut rhs);
        self.rhs = rhs;
        true
    }

    /// The coarse solution for the gathered Zᵀg.
    pub(super) fn solve(&mut self) {
        if !self.coarse_cg() {
            // A coarse operator that is not positive on this free set: one level only.
            self.solution.fill(f64::NAN);
        }
    }

    /// Ẽ v = n ∘ C(n ∘ v) + own(n) ∘ v on blocks with free nodes (C: `block_green`).
    fn operator(c: &mut Coarse, count: &[f64], v: &[f64], out: &mut [f64]) {
        c.scratch.iter_mut().zip(v).zip(count).for_each(|((s, v), n)| *s = n * v);
        c.green.apply(&c.scratch, out);
        for ((o, v), n) in out.iter_mut().zip(v).zip(count) {
            *o = if *n > 0.0 { n * *o + c.own[*n as usize] * v } else { 0.0 };
        }
    }

    /// The coarse stiffness on the blocks with free nodes, scaled by their counts.
    fn preconditioner(c: &mut Coarse, count: &[f64], r: &[f64], out: &mut [f64]) {
        c.scratch
            .iter_mut()
            .zip(r)
            .zip(count)
            .for_each(|((s, r), n)| *s = if *n > 0.0 { r / n } else { 0.0 });
        c.stiffness.apply(&c.scratch, out);
        for (o, n) in out.iter_mut().zip(count) {
            *o = if *n > 0.0 { *o / n } else { 0.0 };
        }
    }

    /// Conjugate gradient on Ẽ x = Zᵀg from zero; false if Ẽ was not positive on a direction.
    fn coarse_cg(&mut self) -> bool {
        let (grid, solid, m) = (self.grid, self.solid, self.pattern.len());
        let mut c =
            self.coarse.take().unwrap_or_else(|| Coarse::new(grid, solid, self.blocks.as_ref(), m));
        let [mut r, mut z, mut t, mut et] = std::mem::take(&mut c.work);
        let mut x = std::mem::take(&mut self.solution);
        x.fill(0.0);
        r.copy_from_slice(&self.rhs);
        let count = std::mem::take(&mut self.count);
        let dot = |s: &Self, a: &[f64], b: &[f64]| s.sum_over_blocks(|i| a[i] * b[i]);
        let r0 = dot(self, &r, &r).sqrt();
        let mut ok = true;
        if r0 > 0.0 {
            Self::preconditioner(&mut c, &count, &r, &mut z);
            self.applications += 1;
            t.copy_from_slice(&z);
            let mut rz = dot(self, &r, &z);
            for _ in 0..INNER_MAX {
                Self::operator(&mut c, &count, &t, &mut et);
                self.applications += 1;
                let curvature = dot(self, &t, &et);
                if !(curvature > 0.0 && rz.is_finite()) {
                    ok = false;
                    break;
                }
                let alpha = rz / curvature;
                for i in 0..x.len() {
                    x[i] += alpha * t[i];
                    r[i] -= alpha * et[i];
                }
                if dot(self, &r, &r).sqrt() <= INNER_TOL * r0 {
                    break;
                }
                Self::preconditioner(&mut c, &count, &r, &mut z);
                self.applications += 1;
                let rz_next = dot(self, &r, &z);
                let beta = rz_next / rz;
                rz = rz_next;
                for i in 0..t.len() {
                    t[i] = z[i] + beta * t[i];
                }
            }
        }
        c.work = [r, z, t, et];
        self.coarse = Some(c);
        self.count = count;
        let finite_here = x.iter().all(|v| v.is_finite());
        self.solution = x;
        let finite = match &self.blocks {
            Some(b) => !b.any(!finite_here),
            None => finite_here,
        };
        ok && finite
    }

    /// After K(χ_F g) is on F in `kz` (this rank's rows): the shift of each block (coarse
    /// solution − block mean of kz), and what it adds to Σ_F z and to Σ_F g z.
    pub(super) fn shift(&mut self, kz: &[f64], free: &[u8]) -> (f64, f64) {
        let mut means = std::mem::take(&mut self.shift);
        self.block_sums(kz, free, |kz| kz, &mut means);
        // `solve` leaves NaN on every rank where the coarse problem failed on any.
        let usable = self.solution.iter().all(|v| v.is_finite());
        let blocks = self.count.iter().zip(&self.solution);
        for (m, (&n, &solution)) in means.iter_mut().zip(blocks) {
            *m = if n > 0.0 && usable { solution - *m / n } else { 0.0 };
        }
        self.shift = means;
        let (shift, count, rhs) = (&self.shift, &self.count, &self.rhs);
        let sum_z = self.sum_over_blocks(|i| count[i] * shift[i]);
        let sum_gz = self.sum_over_blocks(|i| rhs[i] * shift[i]);
        (sum_z, sum_gz)
    }

    /// The shifts of the blocks that fine row y (of the whole grid) crosses, one a block.
    pub(super) fn row_shifts(&self, y: usize) -> &[f64] {
        let first = self.slab.as_ref().map_or(0, |s| s.my_rows().start);
        &self.shift[((y - first) / B) * self.cx..][..self.cx]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_level(n: usize) -> TwoLevel {
        TwoLevel::new(
            elastic::Grid::lattice(n, n),
            elastic::Solid::half_space(elastic::LATTICE_MODULUS),
            None,
        )
        .expect("a periodic grid that 8 divides")
    }

    /// A free set with `per_block` nodes in the top rows of every occupied block, every other
    /// block occupied.
    fn free_set(n: usize, per_block: usize) -> Vec<u8> {
        let mut free = vec![0u8; n * n];
        for y in 0..n {
            for x in 0..n {
                let ((by, bx), (r, c)) = ((y / B, x / B), (y % B, x % B));
                free[y * n + x] = ((by + bx) % 2 == 0 && r * B + c < per_block) as u8;
            }
        }
        free
    }

    /// The verdict follows the mean fill of the occupied blocks (empty blocks do not count),
    /// and partly filled blocks count as patches only from `LARGE` blocks a side.
    #[test]
    fn fragmentation_is_the_mean_fill_of_occupied_blocks() {
        assert_eq!(two_level(64).observe(&free_set(64, 3)), Fragmentation::Islands);
        assert_eq!(two_level(64).observe(&free_set(64, 20)), Fragmentation::Resolved);
        assert_eq!(two_level(LARGE * B).observe(&free_set(LARGE * B, 20)), Fragmentation::Patches);
        assert_eq!(two_level(LARGE * B).observe(&free_set(LARGE * B, 40)), Fragmentation::Resolved);
    }

    /// With `Blocks::Held` the coarse solve takes only the blocks whose pattern did not change
    /// between the last two observations, and their Zᵀg.
    #[test]
    fn gather_takes_the_blocks_whose_pattern_held() {
        let n = 64;
        let mut coarse = two_level(n);
        let mut free = free_set(n, 20);
        // With the rigid position at 0, the gap c − hu of node i is i.
        let hu: Vec<f64> = (0..n * n).map(|i| -(i as f64)).collect();
        coarse.observe(&free);
        // First sight: nothing has held yet.
        assert!(!coarse.gather(&hu, 0.0, &free, Blocks::Held));
        // One node of block (0, 0) leaves; the other occupied blocks hold.
        free[0] = 0;
        coarse.observe(&free);
        assert!(coarse.gather(&hu, 0.0, &free, Blocks::Held));
        let occupied = coarse.pattern.iter().filter(|p| **p != 0).count();
        let taken = coarse.count.iter().filter(|c| **c > 0.0).count();
        assert_eq!((coarse.count[0], taken), (0.0, occupied - 1));
        // Block (0, 2): its free nodes are rows 0..2 (20 nodes) of columns 16..24.
        let expected: f64 = (0..20).map(|k| (k / B * n + 2 * B + k % B) as f64).sum();
        assert_eq!((coarse.count[2], coarse.rhs[2]), (20.0, expected));
        // All blocks with free nodes when asked.
        assert!(coarse.gather(&hu, 0.0, &free, Blocks::Every));
        assert_eq!(coarse.count[0], 19.0);
    }
}
