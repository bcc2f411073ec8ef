//! The consistent self-force is the exact gradient of the discrete inductance `L_h`: on a
//! perturbed half fold (near, blended and far segment pairs) it matches central finite
//! differences of `L_h` (the `hoop validate` row).

#[test]
fn gradient_matches_finite_differences_on_a_fold() {
    let rows = hoop::studies::validate::consistent(&[], &[]);
    assert_eq!(rows.len(), 1);
    assert!(rows[0].pass, "{:?}", rows[0]);
}
