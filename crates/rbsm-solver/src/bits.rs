//! Pins the default pipeline's bits: the nested-dissection permutation, the assembled values and
//! right-hand side, and the factor values, hashed on a few meshes for the FE-RBSM (assembled
//! form, Cholesky) and the RBSM (augmented form, LDLᵀ). The committed results depend on these
//! through round-off (and on the event sequences of cracking), so a speed-up of the ordering,
//! the pattern or the assembly must leave every hash unchanged. The pinned values are those of
//! a plain colour-by-colour scatter and a dissection by sorted windows, which the committed
//! results were computed with.

use rbsm_geometry::{Domain, Hole, NucleiParams, Outline, Point2, Tessellation};
use rbsm_kinematics::Component;
use rbsm_material::ElasticLaw;

use crate::augmented::AugmentedSolver;
use crate::{BoundaryConditions, FillOrdering, LinearSolver, Numeric};

/// FNV-1a over 64-bit words.
fn fnv(words: impl IntoIterator<Item = u64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        for b in w.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn f64_hash(v: &[f64]) -> u64 {
    fnv(v.iter().map(|x| x.to_bits()))
}

fn u32_hash(v: &[u32]) -> u64 {
    fnv(v.iter().map(|&x| u64::from(x)))
}

/// The meshes: a square large enough for the parallel branch of the dissection (more than 4096
/// cells), a smaller one, and a plate with a hole.
fn meshes() -> Vec<(&'static str, Tessellation)> {
    let square = |side: f64, seed| {
        let h = 0.5 * side;
        let d = Domain::try_rectangle(-h, -h, h, h).unwrap();
        Tessellation::try_random(&d, &NucleiParams::new(1.0, seed)).unwrap()
    };
    let holed = {
        let d = Domain::try_new(
            Outline::Rectangle {
                min: Point2::new(-30.0, -20.0),
                max: Point2::new(30.0, 20.0),
            },
            vec![Hole::Circle {
                centre: Point2::new(5.0, 2.0),
                radius: 6.0,
            }],
        )
        .unwrap();
        Tessellation::try_random(&d, &NucleiParams::new(1.0, 3)).unwrap()
    };
    vec![
        ("square 72", square(72.0, 1)),
        ("square 30", square(30.0, 2)),
        ("holed", holed),
    ]
}

/// Uniaxial tension along y (as `phases`): v prescribed on the bottom and top, u at one cell.
fn bcs(kin: &dyn rbsm_kinematics::Kinematics, t: &Tessellation) -> BoundaryConditions {
    let part = |name: &str| t.cells_on_part(t.part_id(name).unwrap());
    let mut bcs = BoundaryConditions::new(kin, t);
    let g = [[0.0, 0.0], [0.0, 1e-4]];
    let bottom = part("bottom");
    bcs.fix_affine(t, &bottom, Component::V, [0.0; 2], g)
        .unwrap();
    bcs.fix_affine(t, &part("top"), Component::V, [0.0; 2], g)
        .unwrap();
    bcs.fix(&[bottom[0]], Component::U, 0.0).unwrap();
    bcs
}

/// `(permutation, values, right-hand side, factor)` hashes of one mesh and kinematics.
fn hashes(kin_id: &str, t: &Tessellation) -> [u64; 4] {
    let kin = rbsm_kinematics::lookup(kin_id)
        .unwrap()
        .build(&Default::default())
        .unwrap();
    let kin = kin.as_ref();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let bcs = bcs(kin, t);
    let ord = FillOrdering::default();
    if kin_id == "rbsm" {
        let s = AugmentedSolver::try_new(kin, t, &bcs, ord).unwrap();
        let sys = s.assemble(kin, t, &law, &bcs).unwrap();
        let f = s.factorize(&sys).unwrap();
        let perm = s.symbolic().perm().unwrap().arrays().0;
        [
            u32_hash(perm),
            f64_hash(&sys.values),
            f64_hash(&sys.rhs),
            f64_hash(f.l_values()),
        ]
    } else {
        let mut s = LinearSolver::try_new(kin, t, &bcs, ord).unwrap();
        let sys = s.assemble(kin, t, &law, &bcs).unwrap();
        // The cached positions of an incremental run scatter to the same bits.
        s.cache_positions();
        let again = s.assemble(kin, t, &law, &bcs).unwrap();
        assert_eq!(f64_hash(&again.values), f64_hash(&sys.values));
        assert_eq!(f64_hash(&again.rhs), f64_hash(&sys.rhs));
        let f = s.factorize(&sys).unwrap();
        let crate::SymbolicFactor::Cholesky(sym) = &s.symbolic else {
            panic!("a symmetric kinematics gives a Cholesky factor");
        };
        let Numeric::Cholesky(l) = &f.numeric else {
            panic!("a Cholesky factor");
        };
        [
            u32_hash(sym.perm().unwrap().arrays().0),
            f64_hash(&sys.values),
            f64_hash(&sys.rhs),
            f64_hash(l),
        ]
    }
}

#[test]
fn default_permutation_values_and_factor_keep_their_bits() {
    let mut got = Vec::new();
    for (name, t) in meshes() {
        for kin in ["fe-rbsm", "rbsm"] {
            let h = hashes(kin, &t);
            got.push((name, kin, h));
        }
    }
    // The rows of a colour-by-colour scatter and a sorted-window dissection (1 and 2 threads
    // give the same rows).
    let pinned: [(&str, &str, [u64; 4]); 6] = [
        (
            "square 72",
            "fe-rbsm",
            [
                0x249c6f0edf12588c,
                0x2bc54bfbc0610253,
                0xc65a4e301c94d6be,
                0x2707bf049dc74155,
            ],
        ),
        (
            "square 72",
            "rbsm",
            [
                0x8a31aef4c0353db5,
                0xb57c2c7c6f5d8b1b,
                0xe0286a945677f789,
                0xca48bee39d558a14,
            ],
        ),
        (
            "square 30",
            "fe-rbsm",
            [
                0xdb1747267582b1f3,
                0xa1bf58eb384e3c8c,
                0xbc0abf01d010ad4e,
                0x186efe82fe19f621,
            ],
        ),
        (
            "square 30",
            "rbsm",
            [
                0x18c47d60b071a066,
                0xa9ada43983cd5fa7,
                0x1f1021909a3bbc95,
                0xa4201a1e95731cf4,
            ],
        ),
        (
            "holed",
            "fe-rbsm",
            [
                0x98dbdc2c92941c81,
                0xd1a03776c6f55c7b,
                0x6acc640389012c7e,
                0x0a6a9738fff2c34a,
            ],
        ),
        (
            "holed",
            "rbsm",
            [
                0x146b4d579c9012bc,
                0x894de848a96fe21d,
                0xe2e15d5af9b393f8,
                0x853781c50da7c320,
            ],
        ),
    ];
    for (p, g) in pinned.iter().zip(&got) {
        assert_eq!(p.0, g.0);
        assert_eq!(p.1, g.1);
        for (k, what) in ["permutation", "values", "right-hand side", "factor"]
            .iter()
            .enumerate()
        {
            assert_eq!(p.2[k], g.2[k], "{} of {} on {}", what, g.1, g.0);
        }
    }
    assert_eq!(
        pinned.len(),
        got.len(),
        "one pinned row per mesh and kinematics"
    );
}

/// The minimum-vertex-cover separators order the same systems (the solves' residuals are
/// checked) with less fill than the one-sided ones, for both forms.
#[test]
fn cover_separators_solve_with_less_fill() {
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    for (name, t) in meshes().into_iter().take(1) {
        for kin_id in ["fe-rbsm", "rbsm"] {
            let kin = rbsm_kinematics::lookup(kin_id)
                .unwrap()
                .build(&Default::default())
                .unwrap();
            let kin = kin.as_ref();
            let bcs = bcs(kin, &t);
            let fill = |ord| {
                let s = crate::StaticSolver::try_new(kin, &t, &law, &bcs, ord).unwrap();
                let sol = s.solve(kin, &t, &law, &bcs).unwrap();
                (s.factor_len().unwrap(), sol)
            };
            let (nd, a) = fill(FillOrdering::NestedDissection);
            let (cover, b) = fill(FillOrdering::NestedDissectionCover);
            assert!(
                (cover as f64) < 0.97 * nd as f64,
                "{kin_id} on {name}: factor {cover} with covers against {nd}"
            );
            let scale = a.q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (x, y) in a.q.iter().zip(&b.q) {
                assert!(
                    (x - y).abs() <= 1e-9 * scale,
                    "{kin_id} on {name}: {x} against {y}"
                );
            }
        }
    }
}
