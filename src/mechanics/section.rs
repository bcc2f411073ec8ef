//! The winding pack's section from its tape (issue 18, item 1): `n` flat tapes of width `w`
//! and thickness `t` stacked through their thickness, one per turn, wound the easy way (the
//! tape's normal in the coil's plane).
//!
//! Two bounds, as for any laminate:
//! - **unbonded** (dry-wound, the tapes slide on each other): each tape bends and twists about
//!   its own mid-surface, `EI₁ = n E w t³/12`, `GJ = n G J(w, t)`;
//! - **bonded** (impregnated, no slip): the pack is one solid `w × nt` beam,
//!   `EI₁ = E w (nt)³/12`, `GJ = G J(w, nt)`.
//!
//! Bending the hard way (about the axis through the thickness) is the same in both,
//! `EI₂ = n E t w³/12`. `G = E/2(1 + ν)`; `J(a, b)` is Saint-Venant's torsion constant of the
//! solid rectangle ([`torsion_constant`]). The load-bearing section is `A = n w t`.

/// The winding pack's stiffnesses and area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Bending toward the tape's normal (in the coil's plane, the easy way), `EI₁` (N m²).
    pub ei_in: f64,
    /// Bending across the tape's width (out of the coil's plane), `EI₂` (N m²).
    pub ei_out: f64,
    /// Torsion `GJ` (N m²).
    pub gj: f64,
    /// Load-bearing cross-section `n w t` (m²).
    pub area: f64,
}

/// The tape and how the pack holds together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tape {
    /// Width `w` (m).
    pub width: f64,
    /// Thickness `t` (m).
    pub thickness: f64,
    /// Young's modulus `E` (Pa).
    pub modulus: f64,
    /// Poisson's ratio `ν`.
    pub poisson: f64,
    /// The pack bends and twists as one solid (impregnated) rather than as free tapes.
    pub bonded: bool,
}

impl Tape {
    /// The section of a pack of `n` tapes (`n` the coil's turns).
    pub fn section(&self, n: f64) -> Section {
        let (w, t, e) = (self.width, self.thickness, self.modulus);
        let g = e / (2.0 * (1.0 + self.poisson));
        let (ei_in, gj) = if self.bonded {
            let h = n * t;
            (e * w * h.powi(3) / 12.0, g * torsion_constant(w, h))
        } else {
            (n * e * w * t.powi(3) / 12.0, n * g * torsion_constant(w, t))
        };
        Section {
            ei_in,
            ei_out: n * e * t * w.powi(3) / 12.0,
            gj,
            area: n * w * t,
        }
    }
}

/// Saint-Venant's torsion constant of a solid `a × b` rectangle (m⁴), Timoshenko & Goodier,
/// *Theory of Elasticity* §109: with `a ≥ b`,
/// `J = (a b³/3) [1 − (192/π⁵)(b/a) Σ_{n odd} tanh(nπa/2b)/n⁵]`
/// (`a b³/3` for a thin strip; `0.1406 a⁴` for a square). The series is summed until its terms
/// fall below round-off (`n⁻⁵`: 1e-16 by n ≈ 1600).
pub fn torsion_constant(a: f64, b: f64) -> f64 {
    let (a, b) = if a >= b { (a, b) } else { (b, a) };
    let pi = std::f64::consts::PI;
    let mut sum = 0.0;
    let mut n = 1.0_f64;
    loop {
        let term = (n * pi * a / (2.0 * b)).tanh() / n.powi(5);
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
        n += 2.0;
    }
    a * b.powi(3) / 3.0 * (1.0 - 192.0 / pi.powi(5) * (b / a) * sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torsion_constant_matches_the_tabulated_rectangles() {
        // Timoshenko & Goodier, Table 6 (β in J = β a b³ for a/b = 1, 2, 4, 10; 3 figures)
        for (ratio, beta) in [(1.0, 0.141), (2.0, 0.229), (4.0, 0.281), (10.0, 0.312)] {
            let j = torsion_constant(ratio, 1.0);
            assert!(
                (j / ratio - beta).abs() < 6e-4,
                "a/b = {ratio}: β = {}",
                j / ratio
            );
        }
        // the thin strip: J → a b³ (1 − 0.630 b/a)/3
        let j = torsion_constant(1.0, 1e-3);
        let thin = 1e-9 / 3.0 * (1.0 - 0.630_25 * 1e-3);
        assert!((j / thin - 1.0).abs() < 1e-7, "{j} against {thin}");
        assert_eq!(torsion_constant(2.0, 1.0), torsion_constant(1.0, 2.0));
    }

    #[test]
    fn the_pack_of_free_tapes_and_the_bonded_pack() {
        // 90 tapes of 4 mm × 0.1 mm at 150 GPa: 5e-5 N m² each the easy way, 1600 times more
        // the hard way
        let tape = Tape {
            width: 4e-3,
            thickness: 1e-4,
            modulus: 1.5e11,
            poisson: 0.3,
            bonded: false,
        };
        let s = tape.section(90.0);
        assert!((s.ei_in / (90.0 * 5e-5) - 1.0).abs() < 1e-12);
        assert!((s.ei_out / s.ei_in - 1600.0).abs() < 1e-9);
        assert!((s.area - 90.0 * 4e-7).abs() < 1e-20);
        // thin strip: GJ/EI₁ = (G w t³/3)/(E w t³/12) = 4G/E = 2/(1 + ν), less the strip's
        // end correction 0.630 t/w
        let thin = 2.0 / 1.3 * (1.0 - 0.630_25 * 0.025);
        assert!(
            (s.gj / s.ei_in / thin - 1.0).abs() < 1e-4,
            "{}",
            s.gj / s.ei_in
        );
        // bonded: the stack 9 mm thick bends n² = 8100 times stiffer its thin way, the same the
        // other way, and twists as the 4 mm × 9 mm solid
        let b = Tape {
            bonded: true,
            ..tape
        }
        .section(90.0);
        assert!((b.ei_in / s.ei_in - 8100.0).abs() < 1e-8);
        assert_eq!(b.ei_out, s.ei_out);
        let g = 1.5e11 / 2.6;
        assert!((b.gj - g * torsion_constant(4e-3, 9e-3)).abs() < 1e-12 * b.gj);
    }
}
