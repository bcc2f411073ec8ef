//! Built-in scenarios: the seed's Table 5 baselines (`hoop run --preset NAME`).
//!
//! Masses (PHYSICS.md §4): Table 5's Separate coil is 10.2 kg (10 kg payload + 0.2 kg winding);
//! Table 8's `I_Hinge = 1.343e3 kg m²` is reproduced with a 0.1 kg coil,
//! `0.1 (0.5²/2 + 10²) + 10 · 20²/3 = 1343.35 kg m²`. In both the currents of the two coils
//! circulate in opposite senses, so the coils repel.

use super::Scenario;
use crate::error::{HoopError, Result};

/// Names accepted by `--preset`.
pub const PRESETS: [&str; 3] = ["separate-baseline", "unfold-baseline", "free-baseline"];

const SEPARATE: &str = r#"# Seed Table 5, Separate configuration: two coaxial coils 5 m apart, three tethers.
# motion = "axial" is the seed's model (each coil translates along the axis, attitude held).
# With motion = "free" (6 DoF) the repelling pair is unstable: a tilt mode that keeps the
# tether lengths grows at ~0.2 1/s from round-off (docs/rigid.md).
mode = "separate"
force_law = "biot-savart"

[[coil]]
name = "coil0"
shape = "circle"
radius = 0.5
nodes = 17
center = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
current = 100.0
turns = 90.0
mass = 10.2
motion = "axial"

[[coil]]
name = "coil1"
shape = "circle"
radius = 0.5
nodes = 17
center = [0.0, 0.0, 5.0]
normal = [0.0, 0.0, 1.0]
current = -100.0
turns = 90.0
mass = 10.2
motion = "axial"

[tethers]
count = 3
length = 6.0
stiffness = 0.1
damping = 0.6666666666666666
damping_model = "dashpot"

[solver]
t_end = 400.0
"#;

const UNFOLD: &str = r#"# Seed Table 5, Unfold configuration: two coils on hinged panels, 45 degrees apart.
mode = "unfold"
force_law = "biot-savart"

[[coil]]
name = "coil0"
shape = "circle"
radius = 0.5
nodes = 17
current = 100.0
turns = 90.0
mass = 0.1

[[coil]]
name = "coil1"
shape = "circle"
radius = 0.5
nodes = 17
current = -100.0
turns = 90.0
mass = 0.1

[hinge]
arm = 10.0
panel_mass = 10.0
panel_length = 20.0
stiffness = 1.0
natural_angle_deg = 45.0
initial_angle_deg = 45.0
damping = 60.0
damping_model = "separate"
start = "symmetric"

[solver]
t_end = 600.0
"#;

const FREE: &str = r#"# Two free coils (seed §3.1.2, §4.3.1), coaxial and 5 m apart, repelling.
mode = "free"
force_law = "biot-savart"

[[coil]]
name = "coil0"
shape = "circle"
radius = 0.5
nodes = 17
center = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
current = 100.0
turns = 90.0
mass = 10.2

[[coil]]
name = "coil1"
shape = "circle"
radius = 0.5
nodes = 17
center = [0.0, 0.0, 5.0]
normal = [0.0, 0.0, 1.0]
current = -100.0
turns = 90.0
mass = 10.2

[solver]
t_end = 400.0
"#;

/// The TOML text of a preset.
pub fn preset(name: &str) -> Result<&'static str> {
    match name {
        "separate-baseline" => Ok(SEPARATE),
        "unfold-baseline" => Ok(UNFOLD),
        "free-baseline" => Ok(FREE),
        other => Err(HoopError::param(
            "--preset",
            format!(
                "unknown preset `{other}`; expected one of {}",
                PRESETS.join(", ")
            ),
        )),
    }
}
/// The default scenario of `hoop run`: the half fold of a 1 m coil.
pub fn default_scenario() -> Scenario {
    let mut s = Scenario::default();
    s.coil[0].shape = Some(super::Shape::HalfFold);
    s.coil[0].nodes = 128;
    s.solver.t_end = Some(6.0);
    s.solver.output_every = Some(0.05);
    s
}
