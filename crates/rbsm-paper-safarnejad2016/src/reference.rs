//! The elastic reference of each load case, evaluated at a CP's own position and normalised by
//! its own $\sigma_0$.

use rbsm_analytic::{BrazilianPointLoad, Hondros, Kirsch, Stress, StressField};
use rbsm_geometry::Point2;

/// The closed-form solution a load case is compared with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// A homogeneous stress, already normalised (sample 1).
    Uniform(Stress),
    /// Kirsch's infinite plate with a hole, with unit remote stress (sample 2). CPs that fall
    /// inside the hole's circle (next to the chords of the inscribed polygon) are moved radially
    /// onto it ([`Kirsch::stress_clamped`]).
    Kirsch(Kirsch),
    /// The disc under diametral point loads (sample 3), normalised by its $\sigma_0 = 2P/(\pi D t)$.
    PointLoad(BrazilianPointLoad),
    /// Hondros' disc under pressure on two arcs (sample 3), normalised by its $\sigma_0$.
    Hondros(Hondros),
}

impl Reference {
    /// The normalised reference stress $(\sigma_{xx}, \sigma_{yy}, \sigma_{xy})/\sigma_0$ at `p`.
    pub fn at(&self, p: Point2) -> [f64; 3] {
        let s = match self {
            Reference::Uniform(s) => *s,
            Reference::Kirsch(k) => k.stress_clamped(p.x, p.y).scaled(1.0 / k.remote()),
            Reference::PointLoad(b) => b.stress(p.x, p.y).scaled(1.0 / b.sigma0()),
            Reference::Hondros(h) => h.stress(p.x, p.y).scaled(1.0 / h.sigma0()),
        };
        [s.xx, s.yy, s.xy]
    }

    /// A short name for CSV files: `uniform`, `kirsch`, `point-load`, `hondros`.
    pub fn name(&self) -> &'static str {
        match self {
            Reference::Uniform(_) => "uniform",
            Reference::Kirsch(_) => "kirsch",
            Reference::PointLoad(_) => "point-load",
            Reference::Hondros(_) => "hondros",
        }
    }
}
