//! The law at the interface between the sheet and the rigid surface: the hard wall, a
//! perfectly plastic one that caps the pressure at a hardness, or the hard wall with an
//! adhesive traction at positive gaps. The residual, the solvers' projections and the outputs
//! read it through the methods here.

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
    /// The hard wall (g ≥ 0) with an attractive traction t(g) ≤ 0 at every node: the pressure
    /// is p = t(g) + p_r, with the repulsive part p_r ≥ 0 only where g = 0. Solved by the
    /// projected quasi-Newton method of `contact/adhesion.rs`, under a load by the root-find on
    /// the approach of `contact/adhesive_load.rs`.
    Adhesive(Adhesion),
}

/// Which gap-dependent traction acts beside the hard wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdhesionLaw {
    /// Interaction energy per area −W exp(−g/ρ): traction −(W/ρ) exp(−g/ρ) (the law of the
    /// contact-mechanics challenge, Müser et al., Tribol. Lett. 65, 118, 2017).
    Exponential,
    /// Maugis–Dugdale cohesive zone: traction −W/ρ for 0 ≤ g < ρ, zero beyond (energy
    /// −W (1 − g/ρ) for g < ρ).
    Dugdale,
}

impl AdhesionLaw {
    /// The name `--adhesion` takes and `summary.csv` records: `exp` or `dugdale`.
    pub fn name(self) -> &'static str {
        match self {
            AdhesionLaw::Exponential => "exp",
            AdhesionLaw::Dugdale => "dugdale",
        }
    }

    /// The law of a name [`AdhesionLaw::name`] gives.
    pub fn from_name(name: &str) -> Option<AdhesionLaw> {
        match name {
            "exp" => Some(AdhesionLaw::Exponential),
            "dugdale" => Some(AdhesionLaw::Dugdale),
            _ => None,
        }
    }
}

/// An adhesive law with its work of adhesion W (energy per area, W ≥ 0) and range ρ > 0 (a
/// length): the largest attractive traction is W/ρ, at contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adhesion {
    /// The traction's shape.
    pub law: AdhesionLaw,
    /// W, the work of adhesion: the energy per area it takes to separate the surfaces.
    pub work: f64,
    /// ρ, the range of the interaction.
    pub range: f64,
}

/// The share of the largest attractive traction W/ρ above which a node of the exponential law
/// counts as attractive: g < ρ ln 100.
pub const EXP_ATTRACTIVE_SHARE: f64 = 0.01;

impl Adhesion {
    /// The interaction energy per area at gap g ≥ 0 (≤ 0).
    #[inline(always)]
    pub fn energy(self, g: f64) -> f64 {
        match self.law {
            AdhesionLaw::Exponential => -self.work * (-g / self.range).exp(),
            AdhesionLaw::Dugdale if g < self.range => -self.work * (1.0 - g / self.range),
            AdhesionLaw::Dugdale => 0.0,
        }
    }

    /// φ(g + s) − φ(g), computed as a change (exp: through expm1), so that its round-off is
    /// that of the change rather than of φ.
    #[inline(always)]
    pub fn energy_change(self, g: f64, s: f64) -> f64 {
        match self.law {
            AdhesionLaw::Exponential => {
                -self.work * (-g / self.range).exp() * (-s / self.range).exp_m1()
            }
            AdhesionLaw::Dugdale if g < self.range && g + s < self.range => {
                self.work * s / self.range
            }
            AdhesionLaw::Dugdale => self.energy(g + s) - self.energy(g),
        }
    }

    /// The traction t(g) = −dφ/dg the surface exerts at gap g ≥ 0 (≤ 0: attractive).
    #[inline(always)]
    pub fn traction(self, g: f64) -> f64 {
        let peak = self.work / self.range;
        match self.law {
            AdhesionLaw::Exponential => -peak * (-g / self.range).exp(),
            AdhesionLaw::Dugdale if g < self.range => -peak,
            AdhesionLaw::Dugdale => 0.0,
        }
    }

    /// Whether a node off the repulsive contact (g > 0) is in the attractive zone: for
    /// `dugdale` g < ρ (the cohesive zone), for `exp` an attraction of at least
    /// [`EXP_ATTRACTIVE_SHARE`] of W/ρ, g < ρ ln 100. Never where W = 0.
    pub fn is_attractive(self, g: f64) -> bool {
        let edge = match self.law {
            AdhesionLaw::Exponential => self.range * (1.0 / EXP_ATTRACTIVE_SHARE).ln(),
            AdhesionLaw::Dugdale => self.range,
        };
        self.work > 0.0 && g > 0.0 && g < edge
    }
}

impl Interface {
    /// The interface of the tools' options: `hardness` (plastic at H) or `adhesion` (a law's
    /// name, `exp` or `dugdale`, with its `work` and `range`), else the hard wall. The adhesive
    /// options come all three or not at all, and not with a hardness; the values themselves are
    /// checked with the problem.
    pub fn from_options(
        hardness: Option<f64>,
        adhesion: Option<&str>,
        work: Option<f64>,
        range: Option<f64>,
    ) -> crate::Result<Interface> {
        use crate::Error;
        let adhesion = match (adhesion, work, range) {
            (None, None, None) => None,
            (Some(name), Some(work), Some(range)) => {
                let law = AdhesionLaw::from_name(name).ok_or_else(|| {
                    Error::input(format!("unknown --adhesion '{name}' (known: exp, dugdale)"))
                })?;
                Some(Adhesion { law, work, range })
            }
            (None, ..) => {
                return Err(Error::input(
                    "--work and --range are the parameters of --adhesion: give --adhesion exp or dugdale",
                ))
            }
            (Some(_), ..) => {
                return Err(Error::input("--adhesion needs both --work W and --range RHO"))
            }
        };
        match (hardness, adhesion) {
            (Some(_), Some(_)) => Err(Error::input(
                "--adhesion and --hardness together are not solved: give one of them",
            )),
            (Some(hardness), None) => Ok(Interface::Plastic { hardness }),
            (None, Some(law)) => Ok(Interface::Adhesive(law)),
            (None, None) => Ok(Interface::HardWall),
        }
    }

    /// The largest pressure a node carries: H, or infinity for the hard wall.
    #[inline(always)]
    pub fn cap(self) -> f64 {
        match self {
            Interface::HardWall | Interface::Adhesive(_) => f64::INFINITY,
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
    /// at p = H. With adhesion it is |min((p − t(g))/P, g/ℓ)|, the hard wall's on the
    /// repulsive part p − t(g) (t at max(g, 0)).
    #[inline(always)]
    pub fn node_residual(self, p: f64, g: f64, inv_p: f64, inv_l: f64) -> f64 {
        match self {
            Interface::Adhesive(a) => ((p - a.traction(g.max(0.0))) * inv_p).min(g * inv_l).abs(),
            _ => ((p - self.cap()) * inv_p).max((p * inv_p).min(g * inv_l)).abs(),
        }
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

    /// The repulsive part of the pressure `p` at a node with gap `g`: p itself on the hard wall
    /// and the plastic interface; with adhesion p − t(0) on the wall (g ≤ 0), 0 off it.
    pub fn repulsive_pressure(self, p: f64, g: f64) -> f64 {
        match self {
            Interface::Adhesive(a) if g <= 0.0 => p - a.traction(0.0),
            Interface::Adhesive(_) => 0.0,
            _ => p,
        }
    }

    /// The hardness, if the interface has one.
    pub fn hardness(self) -> Option<f64> {
        match self {
            Interface::HardWall | Interface::Adhesive(_) => None,
            Interface::Plastic { hardness } => Some(hardness),
        }
    }

    /// The adhesive law, if the interface has one.
    pub fn adhesion(self) -> Option<Adhesion> {
        match self {
            Interface::Adhesive(a) => Some(a),
            _ => None,
        }
    }

    /// The name `summary.csv` and the sidecar record: `hard-wall`, `plastic` or `adhesive`.
    pub fn name(self) -> &'static str {
        match self {
            Interface::HardWall => "hard-wall",
            Interface::Plastic { .. } => "plastic",
            Interface::Adhesive(_) => "adhesive",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Adhesion, AdhesionLaw, Interface};

    #[test]
    fn an_adhesive_node_is_on_the_wall_or_at_its_traction() {
        for law in [AdhesionLaw::Exponential, AdhesionLaw::Dugdale] {
            let a = Adhesion { law, work: 0.5, range: 2.0 };
            let i = Interface::Adhesive(a);
            assert_eq!(i.node_residual(a.traction(0.0) + 1.0, 0.0, 1.0, 1.0), 0.0);
            assert_eq!(i.node_residual(a.traction(1.0), 1.0, 1.0, 1.0), 0.0);
            assert_eq!(i.node_residual(a.traction(3.0), 3.0, 1.0, 1.0), 0.0);
            assert_eq!(i.node_residual(a.traction(0.0) - 0.25, 0.0, 1.0, 1.0), 0.25);
            assert!((i.node_residual(a.traction(1.0) + 0.1, 1.0, 1.0, 10.0) - 0.1).abs() < 1e-15);
            assert_eq!(i.repulsive_pressure(a.traction(0.0) + 1.0, 0.0), 1.0);
            assert_eq!(i.repulsive_pressure(a.traction(1.0), 1.0), 0.0);
            for (g, s) in [(0.5, 0.25), (1.9, 0.2), (2.5, -1.0), (0.0, 1e-9)] {
                let direct = a.energy(g + s) - a.energy(g);
                assert!((a.energy_change(g, s) - direct).abs() <= 1e-15, "{law:?} {g} {s}");
            }
        }
        let dugdale = Adhesion { law: AdhesionLaw::Dugdale, work: 0.5, range: 2.0 };
        assert!(
            dugdale.is_attractive(1.9)
                && !dugdale.is_attractive(2.0)
                && !dugdale.is_attractive(0.0)
        );
        let exp = Adhesion { law: AdhesionLaw::Exponential, work: 0.5, range: 2.0 };
        assert!(exp.is_attractive(9.0) && !exp.is_attractive(9.3));
    }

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
