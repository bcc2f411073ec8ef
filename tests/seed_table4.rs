//! Seed Table 4 (dipole vs Biot-Savart force between coils of 1 m and 0.98 m diameter)
//! reproduced within 0.3 percentage points at every distance.
use hoop::studies::validate::table4;

#[test]
fn table4_within_three_tenths_of_a_point() {
    for r in table4(720) {
        assert!(
            r.pass,
            "{}: ours {:.3}% vs seed {:.3}%",
            r.case, r.computed, r.reference
        );
    }
}
