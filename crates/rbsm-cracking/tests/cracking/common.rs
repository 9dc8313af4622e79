//! What the cracking tests share.

/// Asserts that two sequentially linear runs trace the same path: as many events, the loads
/// within 1e-9 of `a`'s peak, the dissipation within 1e-9 of the work and the same damaged
/// CPs at every event.
pub fn assert_same_sla_path(
    id: &str,
    a: &rbsm_cracking::incremental::IncrementalResult,
    b: &rbsm_cracking::incremental::IncrementalResult,
) {
    assert_eq!(a.steps.len(), b.steps.len(), "{id}");
    let scale = a.peak_load();
    for (a, b) in a.steps.iter().zip(&b.steps) {
        assert!(
            (a.load - b.load).abs() <= 1e-9 * scale,
            "{id}: event {} load {} vs {}",
            a.step,
            a.load,
            b.load
        );
        assert!(
            (a.dissipated - b.dissipated).abs() <= 1e-9 * a.work.abs().max(1e-300),
            "{id}: event {} dissipated {} vs {}",
            a.step,
            a.dissipated,
            b.dissipated
        );
        assert_eq!(a.n_damaged, b.n_damaged, "{id}: event {}", a.step);
    }
}
