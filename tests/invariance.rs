//! Property tests: forces are invariant under rigid translation and rotation of the whole
//! system; the net self-force and self-torque of a closed coil vanish to discretisation error;
//! Newton's third law holds between two coils.
use hoop::geometry::Polyline;
use hoop::magnetics::mutual::mutual_force;
use hoop::magnetics::self_force::{self_force, SelfForceParams};
use hoop::Vec3;
use nalgebra::{Rotation3, Unit};
use proptest::prelude::*;

/// A smooth closed 3-D curve: a circle of radius 0.5 m with random Fourier perturbations.
fn wavy(n: usize, amp: &[f64; 6], center: Vec3) -> Polyline {
    let nodes = (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let r = 0.5 * (1.0 + amp[0] * (2.0 * t).cos() + amp[1] * (3.0 * t + amp[2]).sin());
            let z = 0.1 * (amp[3] * (2.0 * t).sin() + amp[4] * (3.0 * t).cos());
            center + Vec3::new(r * t.cos(), r * t.sin() * (1.0 + amp[5]), z)
        })
        .collect();
    Polyline::new(nodes).unwrap()
}

fn amp() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(-0.15f64..0.15)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn self_force_is_invariant_under_rigid_motion(
        a in amp(), axis in prop::array::uniform3(-1.0f64..1.0), angle in 0.0f64..6.0,
        shift in prop::array::uniform3(-5.0f64..5.0))
    {
        let c = wavy(96, &a, Vec3::zeros());
        let p = SelfForceParams::new(9000.0, 0.002);
        let f = self_force(&c, &p);
        let ax = Vec3::from(axis);
        prop_assume!(ax.norm() > 0.1);
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(ax), angle);
        let moved = c.rotated(&rot).translated(Vec3::from(shift));
        let g = self_force(&moved, &p);
        let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for (fi, gi) in f.iter().zip(&g) {
            prop_assert!((rot * fi - gi).norm() < 1e-9 * scale);
        }
    }

    #[test]
    fn net_self_force_and_torque_vanish(a in amp()) {
        let mut net = Vec::new();
        for n in [64usize, 256] {
            let c = wavy(n, &a, Vec3::zeros());
            let p = SelfForceParams::new(9000.0, 0.002);
            let f = self_force(&c, &p);
            let total: f64 = f.iter().map(|v| v.norm()).sum();
            let fnet: Vec3 = f.iter().sum();
            let cen = c.centroid();
            let tnet: Vec3 = c.nodes().iter().zip(&f).map(|(r, fi)| (r - cen).cross(fi)).sum();
            net.push((fnet.norm() / total, tnet.norm() / (0.5 * total)));
        }
        // measured ~1e-6 relative at N = 64 and 256 for these smooth curves: the floor is the
        // chord-vs-arc residual beyond the near window, O(1/W^2), not reduced by N
        prop_assert!(net[0].0 < 1e-4 && net[0].1 < 1e-4, "{net:?}");
        prop_assert!(net[1].0 < 2e-5 && net[1].1 < 2e-5, "{net:?}");
    }

    #[test]
    fn newtons_third_law_between_coils(a in amp(), b in amp(),
        d in prop::array::uniform3(-1.0f64..1.0))
    {
        let off = Vec3::new(d[0], d[1], 1.5 + d[2].abs());
        let c1 = wavy(128, &a, Vec3::zeros());
        let c2 = wavy(128, &b, off);
        let f12 = mutual_force(&c2, 9000.0, &c1, 9000.0, 3, Vec3::zeros());
        let f21 = mutual_force(&c1, 9000.0, &c2, 9000.0, 3, Vec3::zeros());
        let s = f12.force.norm();
        prop_assert!((f12.force + f21.force).norm() < 1e-6 * s, "{} vs {}", f12.force, f21.force);
        // and angular momentum: torques about a common point cancel
        prop_assert!((f12.torque + f21.torque).norm() < 1e-5 * (f12.torque.norm() + s));
    }
}
