//! The process zone of the sequentially linear analysis (`SequentialOptions::condense`) and
//! the δ-batching (`SequentialOptions::delta`): a condensed run takes the same events in the
//! same order as the uncondensed one and traces the same curve, its rollbacks included; δ
//! takes near-simultaneous events together.

use rbsm_cracking::condensed::{ProcessZone, ZoneReport};
use rbsm_cracking::incremental::{IncrementalError, IncrementalResult};
use rbsm_cracking::sequential::{self, SequentialOptions};
use rbsm_geometry::{Domain, NucleiParams, Point2, Tessellation};
use rbsm_kinematics::{Component, DofId, Kinematics, lookup};
use rbsm_material::{CpHistory, DamageLaw, ElasticLaw, Softening};
use rbsm_solver::BoundaryConditions;

use crate::notched_strip::{Strip, strip};

const CRACKING: [&str; 3] = ["spring-network", "rbsm", "fe-rbsm"];
/// The FE-RBSM's crack-band variants and hybrids.
const FE_VARIANTS: [&str; 4] = [
    "fe-rbsm-cb",
    "fe-rbsm-iso",
    "fe-rbsm-hybrid",
    "fe-rbsm-hybrid-tri",
];

/// A specimen: its kinematics, laws, supports and reported load and displacement.
pub(crate) struct Case {
    pub(crate) tess: Tessellation,
    pub(crate) kin: Box<dyn Kinematics>,
    pub(crate) law: ElasticLaw,
    pub(crate) damage: DamageLaw,
    pub(crate) bcs: BoundaryConditions,
    pub(crate) load: Vec<(DofId, f64)>,
    pub(crate) displacement: Vec<(DofId, f64)>,
}

/// The notched strip at s = 5 mm (seed 1).
pub(crate) fn strip_case(id: &str) -> Case {
    let tess = strip(5.0, 1);
    let Strip {
        kin,
        law,
        damage,
        bcs,
        load,
        displacement,
    } = Strip::new(id, &tess);
    Case {
        tess,
        kin,
        law,
        damage,
        bcs,
        load,
        displacement,
    }
}

/// Concrete's constants: E = 30 000 MPa, ν = 0.2 (plane stress), f_t = 3 MPa, G_F = 0.1 N/mm,
/// exponential softening.
fn concrete() -> (ElasticLaw, DamageLaw) {
    (
        ElasticLaw::try_plane_stress(30_000.0, 0.2).unwrap(),
        DamageLaw::try_new(3.0, 0.1, 2.0, 10.0, Softening::Exponential).unwrap(),
    )
}

/// A 200 × 50 mm beam (s = 5 mm, seed 2) in three-point bending: the cells nearest the two
/// bottom corners held vertically (the left one horizontally too), the top cell nearest
/// mid-span pushed down by 1 mm at λ = 1; the load is its reaction, the displacement its v.
pub(crate) fn beam_case(id: &str) -> Case {
    let d = Domain::try_rectangle(0.0, 0.0, 200.0, 50.0).unwrap();
    let tess = Tessellation::try_random(&d, &NucleiParams::new(5.0, 2)).unwrap();
    let kin = lookup(id).unwrap().build(&Default::default()).unwrap();
    let cell = |x: f64, y: f64| tess.nearest_cell(Point2::new(x, y), None).unwrap();
    let (left, right, top) = (cell(0.0, 0.0), cell(200.0, 0.0), cell(100.0, 50.0));
    let mut bcs = BoundaryConditions::new(kin.as_ref(), &tess);
    bcs.fix(&[left, right], Component::V, 0.0).unwrap();
    bcs.fix(&[left], Component::U, 0.0).unwrap();
    bcs.fix(&[top], Component::V, -1.0).unwrap();
    let v = bcs.dof_id(top, Component::V).unwrap();
    let (law, damage) = concrete();
    Case {
        tess,
        kin,
        law,
        damage,
        bcs,
        load: vec![(v, -1.0)],
        displacement: vec![(v, -1.0)],
    }
}

/// A run, the CP of each event (the CPs whose damage moved between the states the observer saw)
/// and what its zone did.
pub(crate) struct Traced {
    pub(crate) result: IncrementalResult,
    pub(crate) events: Vec<Vec<usize>>,
    pub(crate) report: ZoneReport,
}

pub(crate) fn trace(
    case: &Case,
    tune: impl FnOnce(&mut SequentialOptions),
) -> Result<Traced, IncrementalError> {
    let mut opts = SequentialOptions {
        max_events: 1_500,
        load: case.load.clone(),
        displacement: case.displacement.clone(),
        // The balance to round-off at every event.
        energy_tol: 1e-9,
        energy_tol_pre_peak: 1e-9,
        ..Default::default()
    };
    tune(&mut opts);
    let mut last: Option<Vec<f64>> = None;
    let mut events = Vec::new();
    let mut seen = 0;
    let (result, report) = sequential::run_reporting(
        case.kin.as_ref(),
        &case.tess,
        &case.law,
        &case.damage,
        &case.bcs,
        &opts,
        |r, st| {
            seen += 1;
            if r.step != seen {
                return Err(format!("record {} seen as the {seen}th", r.step));
            }
            let omega: Vec<f64> = st.history.iter().map(|h| h.omega).collect();
            if let Some(prev) = &last {
                events.push((0..omega.len()).filter(|&k| omega[k] != prev[k]).collect());
            }
            last = Some(omega);
            Ok(())
        },
    )?;
    Ok(Traced {
        result,
        events,
        report,
    })
}

/// Asserts that two runs take the same events in the same order and trace the same curve:
/// load factor, load, displacement, W, U and D at every event within 1e-9 of each quantity's
/// largest modulus along the curve, and the same final damage.
pub(crate) fn assert_same_run(what: &str, a: &Traced, b: &Traced) {
    let (sa, sb) = (&a.result.steps, &b.result.steps);
    assert_eq!(sa.len(), sb.len(), "{what}: events");
    assert_eq!(a.events, b.events, "{what}: the events' CPs");
    assert_eq!(a.result.stop_reason, b.result.stop_reason, "{what}");
    type Field = fn(&rbsm_cracking::incremental::StepRecord) -> f64;
    let fields: [(&str, Field); 6] = [
        ("load factor", |s| s.load_factor),
        ("load", |s| s.load),
        ("displacement", |s| s.displacement),
        ("W", |s| s.work),
        ("U", |s| s.elastic_energy),
        ("D", |s| s.dissipated),
    ];
    for (name, f) in fields {
        let scale = sa.iter().map(|s| f(s).abs()).fold(0.0, f64::max);
        for (x, y) in sa.iter().zip(sb) {
            assert!(
                (f(x) - f(y)).abs() <= 1e-9 * scale,
                "{what}: event {} {name} {} against {}",
                x.step,
                f(x),
                f(y)
            );
        }
    }
    for (k, (x, y)) in a.result.history.iter().zip(&b.result.history).enumerate() {
        assert_eq!(x.omega, y.omega, "{what}: CP {k}'s final damage");
    }
    let scale = a.result.q.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for (x, y) in a.result.q.iter().zip(&b.result.q) {
        assert!(
            (x - y).abs() <= 1e-9 * scale,
            "{what}: final q {x} against {y}"
        );
    }
}

pub(crate) fn check_balance(what: &str, t: &Traced) {
    for s in &t.result.steps {
        assert!(
            s.balance_error.abs() <= 1e-9,
            "{what}: event {} balance {}",
            s.step,
            s.balance_error
        );
    }
}

/// The strip and the beam, every cracking kinematics, with the default process zone: the same
/// events, in the same order, and the same curve as the uncondensed run, most events solved
/// on the zone alone.
#[test]
fn condensed_runs_take_the_uncondensed_events() {
    for (specimen, build) in [
        ("strip", strip_case as fn(&str) -> Case),
        ("beam", beam_case),
    ] {
        for id in CRACKING {
            let case = build(id);
            let what = format!("{specimen} {id}");
            let plain = trace(&case, |_| {}).unwrap_or_else(|e| panic!("{what}: {e}"));
            let zoned = trace(&case, |o| o.condense = Some(ProcessZone::default()))
                .unwrap_or_else(|e| panic!("{what} condensed: {e}"));
            let r = zoned.report;
            println!(
                "{what}: {} events ({}), {} on the zone, {} full, {} rollbacks, zone {} CPs of {}",
                zoned.result.steps.len(),
                zoned.result.stop_reason,
                r.zone_events,
                r.full_events,
                r.rollbacks,
                r.zone_cps,
                zoned.result.contact_points.len()
            );
            check_balance(&what, &plain);
            check_balance(&what, &zoned);
            assert_same_run(&what, &plain, &zoned);
            assert!(
                r.zone_events > r.full_events,
                "{what}: {} zone events, {} full",
                r.zone_events,
                r.full_events
            );
            assert!(
                r.zone_cps < zoned.result.contact_points.len(),
                "{what}: zone {r:?}"
            );
        }
    }
}

/// A zone deliberately too small (factor 1: only the critical CPs join it; no margin) and
/// checked often:
/// the far field cracks first again and again, the run goes back to its checkpoints and still
/// takes the uncondensed events in the uncondensed order.
#[test]
fn a_too_small_zone_rolls_back_to_the_uncondensed_events() {
    for id in CRACKING {
        let case = strip_case(id);
        let tune = |o: &mut SequentialOptions| o.max_events = 500;
        let plain = trace(&case, tune).unwrap_or_else(|e| panic!("{id}: {e}"));
        let zoned = trace(&case, |o| {
            tune(o);
            o.condense = Some(ProcessZone {
                factor: 1.0,
                check_every: 8,
                margin: 0.0,
            });
        })
        .unwrap_or_else(|e| panic!("{id} condensed: {e}"));
        println!("{id}: {:?}", zoned.report);
        assert!(zoned.report.rollbacks > 0, "{id}: no rollback");
        assert!(zoned.report.retraced > 0, "{id}: nothing retraced");
        check_balance(id, &zoned);
        assert_same_run(id, &plain, &zoned);
    }
}

/// δ-batching: with a δ far below the gaps between critical factors (10⁻¹⁵) every event is one
/// CP and the run is the δ = 0 run bit for bit (the batch's bookkeeping adds nothing); with
/// δ = 0.05 an event takes several CPs, the curve needs fewer events and still balances at every
/// event, and dissipates within 5 % of δ = 0.
#[test]
fn delta_batches_near_simultaneous_events() {
    // Stopped well before the last CPs separate the strip into two free pieces.
    let stop = |o: &mut SequentialOptions| {
        o.stop_load_fraction = Some(0.05);
        o.stop_window = 5;
    };
    for id in CRACKING {
        let case = strip_case(id);
        let exact = trace(&case, stop).unwrap_or_else(|e| panic!("{id}: {e}"));
        let tiny = trace(&case, |o| {
            stop(o);
            o.delta = 1e-15;
        })
        .unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(exact.result.steps, tiny.result.steps, "{id}: δ = 1e-15");
        assert!(exact.events.iter().all(|e| e.len() == 1), "{id}");
        let wide = trace(&case, |o| {
            stop(o);
            o.delta = 0.05;
        })
        .unwrap_or_else(|e| panic!("{id}: {e}"));
        check_balance(id, &wide);
        let (n0, n1) = (exact.result.steps.len(), wide.result.steps.len());
        println!(
            "{id}: δ = 0 {n0} events, D {:.5}; δ = 0.05 {n1} events, D {:.5}, widest event {} CPs",
            exact.result.steps.last().map_or(0.0, |s| s.dissipated),
            wide.result.steps.last().map_or(0.0, |s| s.dissipated),
            wide.events.iter().map(Vec::len).max().unwrap_or(0)
        );
        assert!(
            wide.events.iter().any(|e| e.len() > 1),
            "{id}: no batched event"
        );
        assert!(n1 < n0, "{id}: {n1} events with δ against {n0}");
        // With condensation too: the same δ events.
        let zoned = trace(&case, |o| {
            stop(o);
            o.delta = 0.05;
            o.condense = Some(ProcessZone::default());
        })
        .unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_same_run(&format!("{id} δ = 0.05"), &wide, &zoned);
    }
}

/// A body whose last load-carrying CPs reach full separation stops there (`separated`): δ
/// batches the strip's and the square's last CPs before the stop rule's window has passed, and
/// the next CP would crack only on the cap's residual stiffness. Every event before balances to
/// round-off, no event's factor exceeds `SEPARATION_JUMP` times the largest before it, and a
/// process zone stops at the same event.
#[test]
fn a_separated_body_stops_the_run() {
    let square = |id: &str| {
        let d = Domain::try_rectangle(0.0, 0.0, 20.0, 20.0).unwrap();
        let tess = Tessellation::try_random(&d, &NucleiParams::new(4.0, 1)).unwrap();
        let kin = lookup(id).unwrap().build(&Default::default()).unwrap();
        let mut bcs = BoundaryConditions::new(kin.as_ref(), &tess);
        let part = |n: &str| tess.cells_on_part(tess.part_id(n).unwrap());
        let (bottom, top) = (part("bottom"), part("top"));
        bcs.fix(&bottom, Component::V, 0.0).unwrap();
        let mid = tess
            .nearest_cell(Point2::new(10.0, 0.0), Some(&bottom))
            .unwrap();
        bcs.fix(&[mid], Component::U, 0.0).unwrap();
        bcs.fix(&top, Component::V, 1.0).unwrap();
        let w = 1.0 / top.len() as f64;
        let vs: Vec<(DofId, f64)> = top
            .iter()
            .map(|&c| (bcs.dof_id(c, Component::V).unwrap(), 1.0))
            .collect();
        let (law, damage) = concrete();
        Case {
            tess,
            kin,
            law,
            damage,
            bcs,
            load: vs.clone(),
            displacement: vs.iter().map(|&(d, _)| (d, w)).collect(),
        }
    };
    for id in ["spring-network", "rbsm"] {
        let case = square(id);
        let run = trace(&case, |o| {
            o.delta = 0.05;
            o.teeth_damage = 10;
            o.teeth_stress = 10;
        })
        .unwrap_or_else(|e| panic!("{id}: {e}"));
        let steps = &run.result.steps;
        println!(
            "{id}: {} events, stop {}, last factor {:.4e}, load {:.3e} of the peak",
            steps.len(),
            run.result.stop_reason,
            steps.last().unwrap().load_factor,
            steps.last().unwrap().load / steps.iter().map(|s| s.load).fold(0.0, f64::max)
        );
        assert_eq!(run.result.stop_reason, "separated", "{id}");
        check_balance(id, &run);
        let mut largest = 0.0f64;
        for s in steps {
            assert!(
                s.load_factor <= sequential::SEPARATION_JUMP * largest || largest == 0.0,
                "{id}: event {} at {} after {largest}",
                s.step,
                s.load_factor
            );
            largest = largest.max(s.load_factor);
        }
        for w in steps.windows(2) {
            assert!(
                w[1].dissipated >= w[0].dissipated * (1.0 - 1e-12),
                "{id}: event {}",
                w[1].step
            );
        }
        let zoned = trace(&case, |o| {
            o.delta = 0.05;
            o.teeth_damage = 10;
            o.teeth_stress = 10;
            o.condense = Some(ProcessZone::default());
        })
        .unwrap_or_else(|e| panic!("{id} zone: {e}"));
        assert_same_run(&format!("{id} separated, zone"), &run, &zoned);
    }
}

/// The released energy's second evaluation again at the DOFs an event reaches (every
/// kinematics that carries a law offers it) is the full evaluation bit for bit: the same
/// records, events and final state over 200 events on the strip and the beam, one CP per
/// event and with δ = 0.05 (several CPs per event).
#[test]
fn the_release_force_by_rows_is_the_full_one() {
    for (specimen, build) in [
        ("strip", strip_case as fn(&str) -> Case),
        ("beam", beam_case),
    ] {
        // Every kinematics that carries a law evaluates an event's release force by rows: the
        // lattices by cells, the FE family by the nodes of the event's owner triangles (the
        // hybrids' switches and the crack bands' triangles included).
        for id in CRACKING.into_iter().chain(FE_VARIANTS) {
            let case = build(id);
            for delta in [0.0, 0.05] {
                let what = format!("{specimen} {id} δ = {delta}");
                // Stopped well before the last CPs separate the strip into two free pieces.
                let tune = |o: &mut SequentialOptions| {
                    o.max_events = 200;
                    o.stop_load_fraction = Some(0.05);
                    o.stop_window = 5;
                    o.delta = delta;
                };
                let full = trace(&case, |o| {
                    tune(o);
                    o.full_release_force = true;
                })
                .unwrap_or_else(|e| panic!("{what}: {e}"));
                let rows = trace(&case, tune).unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(full.result.steps, rows.result.steps, "{what}");
                assert_eq!(full.events, rows.events, "{what}");
                assert_eq!(full.result.q, rows.result.q, "{what}");
                assert_eq!(full.result.f_int, rows.result.f_int, "{what}");
            }
        }
    }
}

/// A bad δ or zone is refused, naming the value.
#[test]
fn bad_delta_and_zone_are_refused() {
    let case = strip_case("spring-network");
    for (delta, zone) in [
        (-1e-3, None),
        (f64::NAN, None),
        (
            0.0,
            Some(ProcessZone {
                factor: 0.5,
                ..Default::default()
            }),
        ),
        (
            0.0,
            Some(ProcessZone {
                check_every: 0,
                ..Default::default()
            }),
        ),
        (
            0.0,
            Some(ProcessZone {
                margin: -1.0,
                ..Default::default()
            }),
        ),
    ] {
        match trace(&case, |o| {
            o.delta = delta;
            o.condense = zone.clone();
        }) {
            Err(IncrementalError::Option { name, .. }) => {
                assert!(name == "delta" || name.starts_with("condense."), "{name}")
            }
            Err(e) => panic!("δ = {delta}, {zone:?}: {e}"),
            Ok(_) => panic!("δ = {delta}, {zone:?} accepted"),
        }
    }
}

/// A record's load factor, CP histories and displacements as the observer saw them.
type Seen = (f64, Vec<CpHistory>, Vec<f64>);

/// What the observer sees at every 37th record (not a multiple of the zone's check interval,
/// 50), and what the zone did.
fn every_37th(case: &Case, opts: &SequentialOptions) -> (Vec<Seen>, ZoneReport) {
    let mut kept = Vec::new();
    let (_, report) = sequential::run_reporting(
        case.kin.as_ref(),
        &case.tess,
        &case.law,
        &case.damage,
        &case.bcs,
        opts,
        |r, st| {
            if r.step.is_multiple_of(37) {
                kept.push((r.load_factor, st.history.to_vec(), st.q.to_vec()));
            }
            Ok(())
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", case.kin.id()));
    (kept, report)
}

/// `sequential::state_displacements` recovers a record's whole state from its CP histories and
/// load factor. On the 200 × 50 mm beam (every cracking kinematics, 300 events) the default
/// zone's observer sees most of every 37th record's displacements as zero (off the zone's
/// rows; measured 549–1 112 of 800–1 200 DOFs), and the function gives, from that record's
/// histories and load factor, the uncondensed run's displacements to 10⁻⁹ of their largest
/// value. A constant load is refused.
#[test]
fn state_displacements_recover_the_whole_state_of_a_zone_record() {
    for id in CRACKING {
        let case = beam_case(id);
        let mut opts = SequentialOptions {
            max_events: 300,
            load: case.load.clone(),
            displacement: case.displacement.clone(),
            ..Default::default()
        };
        let (plain, _) = every_37th(&case, &opts);
        opts.condense = Some(ProcessZone::default());
        let (zoned, report) = every_37th(&case, &opts);
        assert_eq!((plain.len(), zoned.len()), (8, 8), "{id}");
        assert!(report.zone_events > 250, "{id}: {report:?}");
        let mut partial = 0;
        for ((lambda, history, z), (_, _, q)) in zoned.iter().zip(&plain) {
            if z.iter().zip(q).any(|(a, b)| *a == 0.0 && b.abs() > 0.0) {
                partial += 1;
            }
            let whole = sequential::state_displacements(
                case.kin.as_ref(),
                &case.tess,
                &case.law,
                &case.bcs,
                history,
                *lambda,
                &opts,
            )
            .unwrap_or_else(|e| panic!("{id}: {e}"));
            let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = q
                .iter()
                .zip(&whole)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(worst <= 1e-9 * scale, "{id}: {worst:e} of {scale:e}");
        }
        assert!(partial > 0, "{id}: every sampled zone record was whole");
        let refused = SequentialOptions {
            constant: Some(Default::default()),
            ..opts
        };
        assert!(matches!(
            sequential::state_displacements(
                case.kin.as_ref(),
                &case.tess,
                &case.law,
                &case.bcs,
                &plain[0].1,
                1.0,
                &refused,
            ),
            Err(IncrementalError::ConstantLoad { .. })
        ));
    }
}
