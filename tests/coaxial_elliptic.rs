//! Biot-Savart force between coaxial loops (R = 0.5 m, 0.49 m, 2000 nodes each) equals Maxwell's
//! elliptic-integral force to 1e-5 relative from 0.05 m to 10 m.
use hoop::magnetics::exact::coaxial_force;
use hoop::studies::validate::coaxial_biot_savart;

#[test]
fn coaxial_force_matches_elliptic_integrals() {
    for d in [0.05, 0.07, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0] {
        let fbs = coaxial_biot_savart(0.5, 0.49, d, 2000, 9000.0, 9000.0);
        let fex = coaxial_force(0.5, 0.49, d, 9000.0, 9000.0);
        let rel = ((fbs - fex) / fex).abs();
        assert!(
            rel < 1e-5,
            "d = {d} m: BS {fbs:e} N vs exact {fex:e} N, rel {rel:e}"
        );
        // same-sense currents attract: the upper loop is pulled down
        assert!(fbs < 0.0);
    }
}

#[test]
fn coaxial_error_falls_as_one_over_n_squared() {
    // the inscribed polygon differs from the circle at O(1/N^2)
    let d = 0.3;
    let fex = coaxial_force(0.5, 0.49, d, 1.0, 1.0);
    let e1 = ((coaxial_biot_savart(0.5, 0.49, d, 100, 1.0, 1.0) - fex) / fex).abs();
    let e2 = ((coaxial_biot_savart(0.5, 0.49, d, 200, 1.0, 1.0) - fex) / fex).abs();
    let order = (e1 / e2).log2();
    assert!(
        (order - 2.0).abs() < 0.2,
        "observed order {order} ({e1:e}, {e2:e})"
    );
}
