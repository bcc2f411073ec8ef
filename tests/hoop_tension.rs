//! Ring hoop tension: cutoff exclusion gives mu0 I^2/4pi (ln(8R/a) - 3/4) within 0.5% for
//! R/a = 50, 500, 5000 at every N from 64 to 4096, converging in N; the legacy fixed-neighbour
//! exclusion drifts by more than 10% over the same range.
use hoop::magnetics::exact::ring_hoop_tension;
use hoop::magnetics::self_force::Exclusion;
use hoop::studies::validate::ring_tension;

const NODES: [usize; 7] = [64, 128, 256, 512, 1024, 2048, 4096];

#[test]
fn cutoff_exclusion_reproduces_hoop_tension_and_converges() {
    for ra in [50.0, 500.0, 5000.0] {
        let exact = ring_hoop_tension(0.5, 0.5 / ra, 1.0);
        let errs: Vec<f64> = NODES
            .iter()
            .map(|&n| ring_tension(ra, n, Exclusion::Cutoff) / exact - 1.0)
            .collect();
        for (n, e) in NODES.iter().zip(&errs) {
            assert!(e.abs() < 5e-3, "R/a = {ra}, N = {n}: error {e:e}");
        }
        // converging: the change between the last doublings is far below the tolerance
        let last = (errs[6] - errs[5]).abs().max((errs[5] - errs[4]).abs());
        assert!(last < 3e-4, "R/a = {ra}: not converged, errors {errs:?}");
    }
}

#[test]
fn neighbour_count_exclusion_drifts() {
    for ra in [50.0, 500.0, 5000.0] {
        let exact = ring_hoop_tension(0.5, 0.5 / ra, 1.0);
        let t: Vec<f64> = NODES
            .iter()
            .map(|&n| ring_tension(ra, n, Exclusion::Neighbours(1)))
            .collect();
        let spread = (t[6] - t[0]).abs() / exact;
        assert!(spread > 0.1, "R/a = {ra}: spread {spread}");
        // the log term grows by about ln 2 per doubling of N
        let per_doubling = (t[6] - t[5]) / (hoop::MU0 / (4.0 * std::f64::consts::PI));
        assert!(
            (per_doubling - std::f64::consts::LN_2).abs() < 0.05,
            "{per_doubling}"
        );
    }
}
