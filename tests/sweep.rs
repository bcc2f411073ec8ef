//! Sweeps and the seed's dimensionless groups (§4.2, Table 8; chapter 4 trades): baselines,
//! the group → `--set` mapping, sharding and merging, resuming, and the seed's equilibrium
//! trends (Figures 32–34 and 39).

mod common;
use hoop::scenario::params::{groups, params_table, to_sets, varied_key};
use hoop::scenario::presets::preset;
use hoop::scenario::Scenario;
use hoop::studies::sweep::{merge, plan, read_npy, run_sweep, SweepSpec};
use std::path::{Path, PathBuf};

fn scen(name: &str, sets: &[String]) -> Scenario {
    Scenario::from_toml_with(preset(name).unwrap(), Path::new("<test>"), sets).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Header and rows of a results.csv.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (head, rows)
}

fn col(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

fn num(cell: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|_| panic!("`{cell}` is not a number"))
}

#[test]
fn groups_reproduce_the_seed_table_8_baselines() {
    let p = Path::new("<test>");
    let s = groups(&scen("separate-baseline", &[]), p).unwrap();
    let get = |g: &hoop::scenario::params::Groups, k: &str| g.get(k).unwrap();
    // exact values from the presets: 9000 A, 10.2 kg, R = 0.5 m, k = 0.1, b = 2/3
    assert!(rel(get(&s, "gamma"), 1e-7 * 9000.0 * 9000.0 / (10.2 * 0.5)) < 1e-12);
    assert!(rel(get(&s, "k*"), 0.1 / 10.2) < 1e-12);
    assert!(rel(get(&s, "b*"), (2.0 / 3.0) / 10.2) < 1e-12);
    assert!(rel(get(&s, "d*_start"), 10.0) < 1e-12);
    assert!(rel(get(&s, "L*_t"), 12.0) < 1e-12);
    // the seed's rounded baselines
    for (k, seed, tol) in [
        ("gamma", 1.588, 1e-3),
        ("k*", 0.010, 0.025),
        ("b*", 0.065, 0.01),
    ] {
        let v = get(&s, k);
        assert!(rel(v, seed) < tol, "{k} = {v} vs seed {seed}");
    }
    assert!(rel(get(&s, "k*"), 0.0098) < 1e-3);
    let u = groups(&scen("unfold-baseline", &[]), p).unwrap();
    let ih = 0.1 * (0.25 / 2.0 + 100.0) + 10.0 * 400.0 / 3.0; // 1343.35 kg m²
    assert!(
        rel(get(&u, "kappa*"), 1.0 / ih) < 1e-9,
        "{}",
        get(&u, "kappa*")
    );
    assert!(rel(get(&u, "xi"), 1e-7 * 8.1e7 * 0.5 / ih) < 1e-9);
    for (k, seed, tol) in [
        ("xi", 0.003, 0.01),
        ("kappa*", 7.443e-4, 2e-4),
        ("beta*", 0.045, 0.01),
    ] {
        let v = get(&u, k);
        assert!(rel(v, seed) < tol, "{k} = {v} vs seed {seed}");
    }
    assert!(rel(get(&u, "theta_init"), std::f64::consts::FRAC_PI_4) < 1e-12);
    assert!(rel(get(&u, "theta_0"), std::f64::consts::FRAC_PI_4) < 1e-12);
    let f = groups(&scen("free-baseline", &[]), p).unwrap();
    assert_eq!(
        f.values.iter().map(|v| v.0).collect::<Vec<_>>(),
        ["gamma", "d*_start"]
    );
    assert!(rel(get(&f, "gamma"), get(&s, "gamma")) < 1e-12);
    // the table names the groups and their values
    let t = params_table(&scen("unfold-baseline", &[]), p).unwrap();
    assert!(
        t.contains("kappa*") && t.contains("7.444") && t.contains("hinge.stiffness"),
        "{t}"
    );
}

#[test]
fn to_sets_round_trips_every_group_and_changes_only_it() {
    let p = Path::new("<test>");
    // off-baseline dimensional values, so masses and radius matter
    let cases: [(&str, Vec<String>); 3] = [
        (
            "separate-baseline",
            vec![
                "coil[0].mass=3.0".into(),
                "coil[1].mass=7.5".into(),
                "coil.radius=0.7".into(),
                "coil[1].center=[0.1, 0.2, 6.0]".into(),
            ],
        ),
        (
            "unfold-baseline",
            vec!["coil.mass=0.4".into(), "hinge.panel_length=12.0".into()],
        ),
        ("free-baseline", vec!["coil.turns=50.0".into()]),
    ];
    for (name, base_sets) in cases {
        let s0 = scen(name, &base_sets);
        let g0 = groups(&s0, p).unwrap();
        for (k, v0) in g0.values.clone() {
            let target = if k.starts_with("theta") {
                v0 + 0.3
            } else {
                v0 * 1.7
            };
            let extra = to_sets(&s0, p, k, target).unwrap();
            let key = varied_key(k).unwrap();
            for e in &extra {
                let lhs = e.split('=').next().unwrap();
                let ok = if key == "coil.current" {
                    lhs.starts_with("coil[") && lhs.ends_with("].current")
                } else {
                    lhs == key
                };
                assert!(ok, "{name} {k}: `{e}` is not `{key}`");
            }
            let mut sets = base_sets.clone();
            sets.extend(extra);
            let g1 = groups(&scen(name, &sets), p).unwrap();
            for (k1, v1) in &g1.values {
                let want = if *k1 == k {
                    target
                } else {
                    g0.get(k1).unwrap()
                };
                assert!(
                    rel(*v1, want) < 1e-12,
                    "{name}: setting {k} = {target}: {k1} = {v1}, want {want}"
                );
            }
        }
        // currents keep their signs
        if let Some(g) = ["gamma", "xi"].into_iter().find(|g| g0.get(g).is_some()) {
            let sets = to_sets(&s0, p, g, 0.5).unwrap();
            assert!(sets[0].contains("current=") && !sets[0].contains("=-"));
            assert!(sets[1].contains("=-"), "{sets:?}");
        }
    }
    // a group of another mode is an error naming it
    let e = to_sets(&scen("unfold-baseline", &[]), p, "k*", 0.01).unwrap_err();
    assert!(e.to_string().contains("k*"), "{e}");
}

fn sweep_text(extra: &str) -> String {
    format!(
        "base = \"separate-baseline\"\nset = [\"solver.t_end=100\"]\n{extra}\n\
         [[axis]]\nkey = \"b*\"\nvalues = [0.05, 0.1]\n\
         [[axis]]\nkey = \"tethers.stiffness\"\nlinspace = [0.05, 0.2, 3]\n"
    )
}

#[test]
fn sharded_sweep_merged_equals_unsharded_row_for_row() {
    let d = tempfile::tempdir().unwrap();
    let sw = write(d.path(), "s.toml", &sweep_text(""));
    let full = d.path().join("full");
    let o = run_sweep(&sw, &full, 2, None, |_, _| {}).unwrap();
    assert_eq!((o.runs, o.ran, o.skipped, o.diverged), (6, 6, 0, 0));
    assert!(o.complete && o.grids.len() == 3);
    let mut dirs = Vec::new();
    for i in 1..=3 {
        let dir = d.path().join(format!("out_{i}"));
        let o = run_sweep(&sw, &dir, 1, Some((i, 3)), |_, _| {}).unwrap();
        assert_eq!((o.shard_runs, o.ran), (2, 2));
        assert!(!o.complete && o.grids.is_empty());
        let (_, rows) = csv(&dir.join("results.csv"));
        let idx: Vec<usize> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
        assert_eq!(idx, vec![i - 1, i + 2], "shard {i}/3");
        dirs.push(dir);
    }
    dirs.reverse();
    let merged = d.path().join("merged");
    let m = merge(&dirs, &merged).unwrap();
    assert_eq!((m.runs, m.rows, m.complete), (6, 6, true));
    let a = std::fs::read_to_string(full.join("results.csv")).unwrap();
    let b = std::fs::read_to_string(merged.join("results.csv")).unwrap();
    assert_eq!(a, b);
    let (head, rows) = csv(&full.join("results.csv"));
    assert_eq!(
        head[..3],
        [
            "run".to_string(),
            "b*".into(),
            "tethers.stiffness_n_m".into()
        ]
    );
    // row-major, first axis slowest
    let k = col(&head, "tethers.stiffness_n_m");
    let b_col = col(&head, "b*");
    let ks: Vec<f64> = rows.iter().map(|r| num(&r[k])).collect();
    assert_eq!(ks, vec![0.05, 0.125, 0.2, 0.05, 0.125, 0.2]);
    assert_eq!(num(&rows[2][b_col]), 0.05);
    assert_eq!(num(&rows[3][b_col]), 0.1);
    // the grids agree with the table; hinge angle is missing (NaN) in Separate
    for metric in ["deployment_time_s", "separation_m", "hinge_angle_deg"] {
        let ga = std::fs::read(full.join(format!("{metric}.npy"))).unwrap();
        let gb = std::fs::read(merged.join(format!("{metric}.npy"))).unwrap();
        assert_eq!(ga, gb, "{metric}");
        let (shape, data) = read_npy(&full.join(format!("{metric}.npy"))).unwrap();
        assert_eq!(shape, vec![2, 3]);
        let c = col(&head, metric);
        for (r, v) in rows.iter().zip(&data) {
            if r[c].is_empty() {
                assert!(v.is_nan());
            } else {
                assert_eq!(num(&r[c]), *v);
            }
        }
    }
    let (_, h) = read_npy(&full.join("hinge_angle_deg.npy")).unwrap();
    assert!(h.iter().all(|v| v.is_nan()));
    // a shard of another sweep is refused
    let other = write(
        d.path(),
        "o.toml",
        &sweep_text("combine = \"zip\"")
            .replace("linspace = [0.05, 0.2, 3]", "values = [0.05, 0.2]"),
    );
    let od = d.path().join("other");
    run_sweep(&other, &od, 1, None, |_, _| {}).unwrap();
    let e = merge(&[dirs[0].clone(), od], &d.path().join("bad")).unwrap_err();
    assert!(e.to_string().contains("another sweep"), "{e}");
}

#[test]
fn rerun_skips_finished_runs_and_drops_a_cut_row() {
    let d = tempfile::tempdir().unwrap();
    let sw = write(d.path(), "s.toml", &sweep_text(""));
    let out = d.path().join("o");
    run_sweep(&sw, &out, 1, None, |_, _| {}).unwrap();
    let res = out.join("results.csv");
    let good = std::fs::read_to_string(&res).unwrap();
    // drop run 1 and cut the last row mid-line, as an interruption would
    let mut lines: Vec<&str> = good.lines().collect();
    lines.remove(2);
    let last = lines.pop().unwrap();
    let cut = format!("{}\n{}", lines.join("\n"), &last[..last.len() / 2]);
    std::fs::write(&res, cut).unwrap();
    let calls = std::sync::Mutex::new(Vec::new());
    let o = run_sweep(&sw, &out, 1, None, |a, b| {
        calls.lock().unwrap().push((a, b))
    })
    .unwrap();
    assert_eq!((o.skipped, o.ran, o.complete), (4, 2, true));
    assert_eq!(calls.into_inner().unwrap(), vec![(4, 6), (5, 6), (6, 6)]);
    assert_eq!(std::fs::read_to_string(&res).unwrap(), good);
    // a changed sweep file into the same folder is refused
    let sw2 = write(d.path(), "s2.toml", &sweep_text("").replace("0.1]", "0.3]"));
    let e = run_sweep(&sw2, &out, 1, None, |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("another sweep"), "{e}");
}

/// L_eq* = final separation / R of every run, all steady.
fn l_eq(sweep: &str) -> (Vec<String>, Vec<Vec<String>>, Vec<f64>) {
    let d = tempfile::tempdir().unwrap();
    let sw = write(d.path(), "s.toml", sweep);
    let out = d.path().join("o");
    let o = run_sweep(&sw, &out, 2, None, |_, _| {}).unwrap();
    assert!(o.complete && o.diverged == 0);
    let (head, rows) = csv(&out.join("results.csv"));
    let (st, sep) = (col(&head, "steady"), col(&head, "separation_m"));
    for r in &rows {
        assert_eq!(r[st], "true", "not steady: {r:?}");
    }
    let l: Vec<f64> = rows.iter().map(|r| num(&r[sep]) / 0.5).collect();
    (head, rows, l)
}

#[test]
fn equilibrium_length_is_independent_of_damping_and_start() {
    // seed Figure 34: b* and d*_start change the deployment time, not L_eq*
    let b0 = (2.0 / 3.0) / 10.2;
    let (head, rows, l) = l_eq(&format!(
        "base = \"separate-baseline\"\n\
         set = [\"solver.t_end=2000\", \"solver.steady_eps=1e-9\"]\n\
         [[axis]]\nkey = \"b*\"\nvalues = [{:?}, {:?}, {:?}]\n\
         [[axis]]\nkey = \"d*_start\"\nvalues = [8.0, 10.0]\n",
        0.5 * b0,
        b0,
        2.0 * b0
    ));
    let t = col(&head, "deployment_time_s");
    let times: Vec<f64> = rows.iter().map(|r| num(&r[t])).collect();
    let spread = l.iter().map(|x| rel(*x, l[0])).fold(0.0, f64::max);
    assert!(spread < 1e-6, "L_eq* = {l:?} (spread {spread:.2e})");
    assert!(l[0] > 12.0, "tethers taut: L_eq* = {}", l[0]);
    // while the deployment times differ
    let tspread = times.iter().map(|x| rel(*x, times[0])).fold(0.0, f64::max);
    assert!(tspread > 0.1, "T = {times:?}");
}

#[test]
fn equilibrium_length_grows_with_gamma_and_falls_with_k() {
    // seed Figure 32 (gamma 0.8, 3.2, 12.8 slowest; k* 0.005, 0.01, 0.02)
    let (_, _, l) = l_eq(
        "base = \"separate-baseline\"\n\
         set = [\"solver.t_end=2000\"]\n\
         [[axis]]\nkey = \"gamma\"\nlogspace = [0.8, 12.8, 3]\n\
         [[axis]]\nkey = \"k*\"\nvalues = [0.005, 0.01, 0.02]\n",
    );
    // l[3 g + k]
    for g in 0..3 {
        for k in 0..2 {
            assert!(l[3 * g + k] > l[3 * g + k + 1], "k*: {l:?}");
        }
    }
    for k in 0..3 {
        for g in 0..2 {
            assert!(l[3 * (g + 1) + k] > l[3 * g + k], "gamma: {l:?}");
        }
    }
    // the static balance 3 k (L − L_t) = F(L), F ∝ gamma m: L_eq* depends on gamma / k* alone
    for (a, b) in [(0, 5), (3, 8)] {
        assert!(
            rel(l[a], l[b]) < 1e-6,
            "gamma/k* equal: {} vs {}",
            l[a],
            l[b]
        );
    }
}

#[test]
fn hinge_angle_grows_with_xi_toward_180_degrees() {
    // seed Figure 39: theta_eq rises with xi and falls with kappa*; a weak spring lets the
    // panels open toward flat (180°). The static balance kappa* (theta − theta_0) = xi G(theta)
    // makes theta_eq a function of xi / kappa* (and theta_0) alone.
    let xi0 = 1e-7 * 8.1e7 * 0.5 / 1343.35;
    let k0 = 1.0 / 1343.35;
    let xs = [1.0, 10.0, 100.0, 100.0, 100.0, 10.0];
    let ks = [1.0, 1.0, 1.0, 0.1, 0.01, 10.0];
    let list = |v: &[f64], s: f64| {
        v.iter()
            .map(|x| format!("{:?}", x * s))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let d = tempfile::tempdir().unwrap();
    let sw = write(
        d.path(),
        "u.toml",
        &format!(
            "base = \"unfold-baseline\"\n\
             set = [\"solver.t_end=6000\", \"solver.steady_eps=1e-9\"]\ncombine = \"zip\"\n\
             [[axis]]\nkey = \"xi\"\nvalues = [{}]\n\
             [[axis]]\nkey = \"kappa*\"\nvalues = [{}]\n",
            list(&xs, xi0),
            list(&ks, k0)
        ),
    );
    let out = d.path().join("o");
    let o = run_sweep(&sw, &out, 2, None, |_, _| {}).unwrap();
    assert!(
        o.complete && o.grids.is_empty(),
        "zip sweeps write no grids"
    );
    let (head, rows) = csv(&out.join("results.csv"));
    let (a, st) = (col(&head, "hinge_angle_deg"), col(&head, "steady"));
    let th: Vec<f64> = rows.iter().map(|r| num(&r[a])).collect();
    for r in &rows {
        assert_eq!(r[st], "true", "not steady: {r:?}");
    }
    // xi / kappa* rising along the first five runs
    assert!(th[0] > 45.0, "{th:?}");
    for i in 0..4 {
        assert!(th[i + 1] > th[i] + 5.0, "{th:?}");
    }
    assert!(th[4] > 150.0 && th[4] < 180.0, "{th:?}");
    // same xi / kappa*, same angle (at ten times the rates)
    assert!(rel(th[5], th[0]) < 1e-5, "{th:?}");
}

#[test]
fn bad_sweep_files_name_the_key() {
    let d = tempfile::tempdir().unwrap();
    let axis = "[[axis]]\nkey = \"tethers.damping\"\nvalues = [0.1]\n";
    let cases: Vec<(String, &str)> = vec![
        (format!("base = \"separate-baseline\"\nfoo = 1\n{axis}"), "foo"),
        (
            "base = \"separate-baseline\"\n[[axis]]\nkey = \"tethers.dampin\"\nvalues = [1.0]\n"
                .into(),
            "dampin",
        ),
        (
            "base = \"separate-baseline\"\n[[axis]]\nkey = \"b*\"\nvalue = [1.0]\n".into(),
            "value",
        ),
        (
            "base = \"separate-baseline\"\n[[axis]]\nkey = \"b*\"\nvalues = []\n".into(),
            "axis[0].values",
        ),
        (
            "base = \"separate-baseline\"\n[[axis]]\nkey = \"gamma\"\nlinspace = [1.0, 2.0, 0]\n"
                .into(),
            "axis[0].linspace",
        ),
        (
            "base = \"separate-baseline\"\n[[axis]]\nkey = \"gamma\"\nlogspace = [0.0, 2.0, 4]\n"
                .into(),
            "axis[0].logspace",
        ),
        (
            format!(
                "base = \"separate-baseline\"\ncombine = \"zip\"\n{axis}\
                 [[axis]]\nkey = \"k*\"\nvalues = [0.1, 0.2]\n"
            ),
            "k*",
        ),
        (
            format!("base = \"separate-baseline\"\nscenario = \"x.toml\"\n{axis}"),
            "scenario",
        ),
        (format!("base = \"separate-basline\"\n{axis}"), "base"),
        (axis.to_string(), "base"),
        (
            "base = \"unfold-baseline\"\n[[axis]]\nkey = \"k*\"\nvalues = [0.1]\n".into(),
            "k*",
        ),
        (
            "base = \"separate-baseline\"\nset = [\"solver.t_ned=5\"]\n[[axis]]\nkey = \"b*\"\nvalues = [0.1]\n"
                .into(),
            "t_ned",
        ),
        (
            "base = \"separate-baseline\"\n[[axis]]\nkey = \"tethers.damping\"\nvalues = [0.1, -1.0]\n"
                .into(),
            "tethers.damping",
        ),
        (format!("base = \"separate-baseline\"\ncombine = \"outer\"\n{axis}"), "combine"),
        (
            // the dimensionless groups are for the rigid modes; Expand sweeps take scenario keys
            "scenario = \"e.toml\"\n[[axis]]\nkey = \"gamma\"\nvalues = [1.0]\n".into(),
            "separate/unfold/free",
        ),
    ];
    write(
        d.path(),
        "e.toml",
        "mode = \"expand\"\n[[coil]]\nradius = 0.5\n",
    );
    for (k, (text, want)) in cases.iter().enumerate() {
        let p = write(d.path(), &format!("bad{k}.toml"), text);
        let e = match SweepSpec::read(&p).and_then(|s| plan(&s)) {
            Ok(_) => panic!("case {k} accepted:\n{text}"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains(&format!("bad{k}.toml")) && e.contains(want),
            "case {k}: `{e}` should name the file and `{want}`"
        );
    }
    // and a bad shard
    let p = write(
        d.path(),
        "ok.toml",
        &format!("base = \"separate-baseline\"\n{axis}"),
    );
    let e = run_sweep(&p, &d.path().join("o"), 1, Some((4, 3)), |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("--shard"), "{e}");
}

#[test]
fn equilibrium_angle_is_independent_of_damping_and_start() {
    // the Unfold counterpart of seed Figure 34: beta* and theta_init change the deployment
    // time, not theta_eq
    let beta0 = 60.0 / 1343.35;
    let d = tempfile::tempdir().unwrap();
    let sw = write(
        d.path(),
        "a.toml",
        &format!(
            "base = \"unfold-baseline\"\n\
             set = [\"solver.t_end=8000\", \"solver.steady_eps=1e-9\"]\n\
             [[axis]]\nkey = \"beta*\"\nvalues = [{:?}, {:?}, {:?}]\n\
             [[axis]]\nkey = \"theta_init\"\nvalues = [0.5, 0.7853981633974483]\n",
            0.5 * beta0,
            beta0,
            2.0 * beta0
        ),
    );
    let out = d.path().join("o");
    run_sweep(&sw, &out, 2, None, |_, _| {}).unwrap();
    let (head, rows) = csv(&out.join("results.csv"));
    let (a, st, t) = (
        col(&head, "hinge_angle_deg"),
        col(&head, "steady"),
        col(&head, "deployment_time_s"),
    );
    let th: Vec<f64> = rows.iter().map(|r| num(&r[a])).collect();
    for r in &rows {
        assert_eq!(r[st], "true", "not steady: {r:?}");
    }
    let spread = th.iter().map(|x| rel(*x, th[0])).fold(0.0, f64::max);
    assert!(spread < 1e-6, "theta_eq = {th:?} (spread {spread:.2e})");
    let times: Vec<f64> = rows.iter().map(|r| num(&r[t])).collect();
    let tspread = times.iter().map(|x| rel(*x, times[0])).fold(0.0, f64::max);
    assert!(tspread > 0.1, "T = {times:?}");
}

#[test]
fn an_expand_sweep_over_the_current_deploys_every_design_to_the_same_circle() {
    // the final shape is the circle of the wire's length whatever the current (docs/trades.md);
    // the deployment time and the peak tension (∝ I²) are what change
    let d = tempfile::tempdir().unwrap();
    write(
        d.path(),
        "base.toml",
        "mode = \"expand\"\n[[coil]]\nshape = \"peanut\"\nnodes = 48\n[solver]\nt_end = 8.0\noutput_every = 0.05\n",
    );
    let sw = write(
        d.path(),
        "sweep.toml",
        "scenario = \"base.toml\"\n[[axis]]\nkey = \"coil.current\"\nvalues = [60.0, 120.0]\n",
    );
    let out = d.path().join("out");
    let o = run_sweep(&sw, &out, 2, None, |_, _| {}).unwrap();
    assert_eq!(o.runs, 2);
    let (head, rows) = csv(&out.join("results.csv"));
    let (r, t, dep) = (
        col(&head, "radius_m"),
        col(&head, "tension_max_n"),
        col(&head, "deployment_time_s"),
    );
    let l_over_2pi = 0.5;
    for row in &rows {
        assert_eq!(row[col(&head, "steady")], "true", "{row:?}");
        assert!(num(&row[dep]) > 0.0);
        assert!(rel(num(&row[r]), l_over_2pi) < 5e-3, "{row:?}");
        // the regular 48-gon's circularity is (π/N) cot(π/N) = 0.998573
        let gon = (std::f64::consts::PI / 48.0) / (std::f64::consts::PI / 48.0).tan();
        assert!(num(&row[col(&head, "circularity")]) > gon - 1e-4, "{row:?}");
    }
    // tension ∝ I² (μ0 I²/4π (ln(8R/a) − 3/4) on the settled ring): ratio 4 within 2%
    assert!(
        rel(num(&rows[1][t]) / num(&rows[0][t]), 4.0) < 0.02,
        "{rows:?}"
    );
    // scratch folders of finished runs are removed
    assert!(!out.join("run_00000").exists());
    // the grids are Expand's: the deployment time and the final ring, all filled
    for metric in hoop::studies::sweep::EXPAND_GRID_METRICS {
        let (shape, grid) = read_npy(&out.join(format!("{metric}.npy"))).unwrap();
        assert_eq!(shape, vec![2], "{metric}");
        assert!(grid.iter().all(|v| v.is_finite()), "{metric}: {grid:?}");
    }
    let (_, radius) = read_npy(&out.join("radius_m.npy")).unwrap();
    assert!(
        radius.iter().all(|r| rel(*r, l_over_2pi) < 5e-3),
        "{radius:?}"
    );
    // not the rigid modes' separation and hinge angle, which an Expand run does not have
    assert!(!out.join("separation_m.npy").exists());
    assert!(!out.join("hinge_angle_deg.npy").exists());
}

#[test]
fn command_line_overrides_reach_every_run_of_a_sweep() {
    // `hoop sweep --set tethers.length=7.0`: every design's tethers are 1 m longer, so the
    // equilibrium separation moves out by about 1 m; the override is part of the sweep's
    // identity, so a rerun without it is refused
    let d = tempfile::tempdir().unwrap();
    let text = "base = \"separate-baseline\"\nset = [\"solver.t_end=400\"]\n\
                [[axis]]\nkey = \"tethers.stiffness\"\nvalues = [0.1, 0.2]\n";
    write(d.path(), "s.toml", text);
    let sep = |dir: &str, sets: &[&str]| -> Vec<f64> {
        let mut args = vec!["sweep", "s.toml", "--out", dir];
        for s in sets {
            args.extend(["--set", s]);
        }
        let (code, _, err) = common::hoop(&args, d.path());
        assert_eq!(code, 0, "{err}");
        let (head, rows) = csv(&d.path().join(dir).join("results.csv"));
        let c = col(&head, "separation_m");
        rows.iter().map(|r| num(&r[c])).collect()
    };
    let base = sep("a", &[]);
    let longer = sep("b", &["tethers.length=7.0"]);
    for (a, b) in base.iter().zip(&longer) {
        assert!((b - a - 1.0).abs() < 0.05, "{a} m -> {b} m");
    }
    let (code, _, err) = common::hoop(&["sweep", "s.toml", "--out", "b"], d.path());
    assert_eq!(code, 2, "a rerun without the override: {err}");
}
