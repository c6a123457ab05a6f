//! The law at the interface between the sheet and the rigid surface: the hard wall, or a
//! perfectly plastic one that caps the pressure at a hardness. The residual, the solvers'
//! projections and the outputs read it through the methods here.

/// What the interface allows at a node: the hard wall (g ≥ 0, p ≥ 0, p g = 0), or perfect
/// plasticity at hardness H (0 ≤ p ≤ H; where p < H the hard wall holds, where p = H the rigid
/// surface is flattened, so the sheet may overlap it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interface {
    /// Frictionless, non-adhesive hard wall: any pressure p ≥ 0.
    HardWall,
    /// Perfectly plastic asperities: the pressure never exceeds `hardness` (in the unit of the
    /// pressure); a node at p = H is plastic and may overlap the undeformed surface.
    Plastic {
        /// The penetration hardness H > 0.
        hardness: f64,
    },
}

impl Interface {
    /// The largest pressure a node carries: H, or infinity for the hard wall.
    #[inline(always)]
    pub fn cap(self) -> f64 {
        match self {
            Interface::HardWall => f64::INFINITY,
            Interface::Plastic { hardness } => hardness,
        }
    }

    /// The pressure projected onto what the interface allows, [0, cap].
    #[inline(always)]
    pub fn project(self, p: f64) -> f64 {
        p.max(0.0).min(self.cap())
    }

    /// Whether a node with pressure `p` is plastic (p at the cap); never on the hard wall.
    #[inline(always)]
    pub fn is_plastic(self, p: f64) -> bool {
        p >= self.cap()
    }

    /// The residual at one node, with `inv_p` = 1/P and `inv_l` = 1/ℓ: the median of
    /// (p − H)/P, g/ℓ and p/P, which is |min(p/P, g/ℓ)| on the hard wall (H = ∞). It is zero
    /// exactly where the node satisfies the law: g = 0 with 0 < p < H, g ≥ 0 at p = 0, g ≤ 0
    /// at p = H.
    #[inline(always)]
    pub fn node_residual(self, p: f64, g: f64, inv_p: f64, inv_l: f64) -> f64 {
        ((p - self.cap()) * inv_p).max((p * inv_p).min(g * inv_l)).abs()
    }

    /// How far the rigid surface is flattened at a node with pressure `p` and gap `g`: the
    /// overlap −g at a plastic node (at least 0), 0 elsewhere.
    pub fn plastic_displacement(self, p: f64, g: f64) -> f64 {
        if self.is_plastic(p) {
            (-g).max(0.0)
        } else {
            0.0
        }
    }

    /// The hardness, if the interface has one.
    pub fn hardness(self) -> Option<f64> {
        match self {
            Interface::HardWall => None,
            Interface::Plastic { hardness } => Some(hardness),
        }
    }

    /// The name `summary.csv` and the sidecar record: `hard-wall` or `plastic`.
    pub fn name(self) -> &'static str {
        match self {
            Interface::HardWall => "hard-wall",
            Interface::Plastic { .. } => "plastic",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Interface;

    #[test]
    fn the_node_residual_is_the_hard_walls_without_a_cap() {
        for (p, g) in [(0.0, 1.0), (2.0, 0.0), (2.0, -0.5), (0.0, -3.0), (1.5, 0.25)] {
            let wall = Interface::HardWall.node_residual(p, g, 0.5, 2.0);
            assert_eq!(wall.to_bits(), (p * 0.5f64).min(g * 2.0).abs().to_bits());
        }
    }

    #[test]
    fn a_plastic_node_may_overlap_but_not_lift_off() {
        let i = Interface::Plastic { hardness: 2.0 };
        assert_eq!(i.node_residual(2.0, -1.0, 1.0, 1.0), 0.0);
        assert_eq!(i.node_residual(2.0, 0.5, 1.0, 1.0), 0.5);
        assert_eq!(i.node_residual(1.0, -0.25, 1.0, 1.0), 0.25);
        assert_eq!(i.node_residual(0.0, 3.0, 1.0, 1.0), 0.0);
        assert_eq!(i.project(2.5), 2.0);
        assert_eq!(i.plastic_displacement(2.0, -0.75), 0.75);
        assert_eq!(i.plastic_displacement(1.0, -0.75), 0.0);
    }
}
