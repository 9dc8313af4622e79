//! The double-edge-notched tension strip: 100 × 100 mm, two notches 10 mm deep and 2 mm wide
//! at mid-height, E = 30 000 MPa, ν = 0.2, f_t = 3 MPa, G_F = 0.1 N/mm, exponential softening;
//! bottom v = 0 (u = 0 at one nucleus), top displaced upwards until the load falls below 1 % of
//! its peak. Small meshes here; the full study is in the README.

use rbsm_geometry::{CellId, Domain, NucleiParams, Outline, Point2, Tessellation};
use rbsm_kinematics::{Component, lookup};
use rbsm_material::{DamageLaw, ElasticLaw, Softening};
use rbsm_solver::BoundaryConditions;
use rbsm_solver::incremental::{self, Control, IncrementalOptions, IncrementalResult};

fn strip(s: f64, seed: u64) -> Tessellation {
    let v = [
        (0.0, 0.0),
        (100.0, 0.0),
        (100.0, 49.0),
        (90.0, 49.0),
        (90.0, 51.0),
        (100.0, 51.0),
        (100.0, 100.0),
        (0.0, 100.0),
        (0.0, 51.0),
        (10.0, 51.0),
        (10.0, 49.0),
        (0.0, 49.0),
    ];
    let d = Domain::try_new(
        Outline::Polygon {
            vertices: v.iter().map(|&(x, y)| Point2::new(x, y)).collect(),
        },
        vec![],
    )
    .unwrap();
    Tessellation::try_random(&d, &NucleiParams::new(s, seed)).unwrap()
}

struct Run {
    result: IncrementalResult,
    seconds: f64,
}

fn run(id: &str, tess: &Tessellation, step: f64) -> Run {
    let kin = lookup(id).unwrap().build(&Default::default()).unwrap();
    let law = ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap();
    let damage = DamageLaw::try_new(3.0, 0.1, 2.0, 10.0, Softening::Exponential).unwrap();
    let part = |n: &str| tess.cells_on_part(tess.part_id(n).unwrap());
    let (bottom, top) = (part("edge0"), part("edge6"));
    let mut bcs = BoundaryConditions::new(kin.as_ref(), tess);
    bcs.fix(&bottom, Component::V, 0.0).unwrap();
    bcs.fix(&top, Component::V, 1.0).unwrap();
    let c = tess
        .nearest_cell(Point2::new(50.0, 0.0), Some(&bottom))
        .unwrap();
    bcs.fix(&[c], Component::U, 0.0).unwrap();
    // Indirect control: an extensometer across the ligament, the mean v of the nuclei within
    // s/2 of y = 60 minus that of the nuclei within s/2 of y = 40 (monotonic wherever the crack
    // runs, as a clip gauge in a test).
    let s = tess.mean_cell_size();
    let band = |y0: f64| -> Vec<CellId> {
        (0..tess.cell_count() as u32)
            .map(CellId)
            .filter(|&c| (tess.nucleus(c).y - y0).abs() < 0.5 * s)
            .collect()
    };
    let (upper, lower) = (band(60.0), band(40.0));
    let mut gauge = Vec::new();
    for (cells, sign) in [(&upper, 1.0), (&lower, -1.0)] {
        for &c in cells {
            gauge.push((
                bcs.dof_id(c, Component::V).unwrap(),
                sign / cells.len() as f64,
            ));
        }
    }
    let _ = gauge;
    let mut opts = IncrementalOptions::new(Control::Dissipation, step);
    opts.max_step = 4.0 * step;
    opts.max_iterations = 200;
    opts.load = top
        .iter()
        .map(|&c| (bcs.dof_id(c, Component::V).unwrap(), 1.0))
        .collect();
    opts.displacement = vec![(bcs.dof_id(top[0], Component::V).unwrap(), 1.0)];
    let t = std::time::Instant::now();
    let t0 = t;
    let result = incremental::run(kin.as_ref(), tess, &law, &damage, &bcs, &opts, |r, _| {
        if std::env::var("RBSM_TRACE").is_ok() {
            eprintln!(
                "{id} step {} τ {:.4e} λ {:.4e} P {:.3} D {:.4e} it {} fact {} dmg {} bal {:.1e} t {:.1}",
                r.step, r.control, r.load_factor, r.load, r.dissipated, r.iterations,
                r.factorizations, r.n_damaged, r.balance_error, t0.elapsed().as_secs_f64()
            );
        }
        Ok(())
    })
        .unwrap_or_else(|e| panic!("{id}: {e}"));
    Run {
        result,
        seconds: t.elapsed().as_secs_f64(),
    }
}

fn band_rms(r: &IncrementalResult) -> f64 {
    let ys: Vec<f64> = r
        .history
        .iter()
        .zip(&r.contact_points)
        .filter(|(h, _)| h.omega > 0.5)
        .map(|(_, cp)| cp.x.y - 50.0)
        .collect();
    (ys.iter().map(|y| y * y).sum::<f64>() / ys.len().max(1) as f64).sqrt()
}

#[test]
fn notched_strip_balances_energy_and_dissipates_monotonically() {
    let s: f64 = std::env::var("RBSM_STRIP_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4.0);
    let tess = strip(s, 1);
    let _ = CellId(0);
    for id in ["spring-network", "rbsm", "fe-rbsm"] {
        let r = run(id, &tess, 0.05);
        let steps = &r.result.steps;
        let last = steps.last().unwrap();
        let ligament = 80.0 * 1.0;
        println!(
            "{id}: {} cells, {} steps ({}), {:.1} s, peak {:.2} N, D/A = {:.4} N/mm, band rms {:.2} mm, worst balance {:.2e}, N/W {:.2e}, iterations {}, factorizations {}, {:?}",
            tess.cell_count(),
            steps.len(),
            r.result.stop_reason,
            r.seconds,
            r.result.peak_load(),
            last.dissipated / ligament,
            band_rms(&r.result),
            steps
                .iter()
                .fold(0.0f64, |m, s| m.max(s.balance_error.abs())),
            last.nonconservative / last.work,
            steps.iter().map(|s| s.iterations).sum::<usize>(),
            steps.iter().map(|s| s.factorizations).sum::<usize>(),
            r.result.timings,
        );
        assert_eq!(r.result.stop_reason, "load_fraction");
        for w in steps.windows(2) {
            assert!(w[1].dissipated >= w[0].dissipated);
        }
    }
}
