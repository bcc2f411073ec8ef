//! Cluster runs (issue 19): the job-array script of docs/trades.md is the file the Slurm test
//! submits (tests/cluster/slurm.sh, run by .ci/run); a sweep planned into specifications, run
//! one by one and collected gives the CLI's results.csv and grids byte for byte (the route of
//! hoop.sweep_plan / run_spec / sweep_collect); `hoop sweep status` across shard folders.

#[path = "../common/mod.rs"]
mod common;
use hoop::studies::sweep::{
    collect, run_spec, run_specs, run_sweep, status, SweepSpec, LIVE_MARKER,
};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// 12 quick Separate runs, 3 x 4.
const SWEEP: &str = "base = \"separate-baseline\"\nset = [\"solver.t_end=200\"]\n\
                     [[axis]]\nkey = \"b*\"\nvalues = [0.05, 0.1, 0.2]\n\
                     [[axis]]\nkey = \"tethers.stiffness\"\nlinspace = [0.05, 0.2, 4]\n";

#[test]
fn the_job_script_in_the_docs_is_the_file_the_slurm_test_submits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let script = std::fs::read_to_string(root.join("tests/cluster/sweep_array.sbatch")).unwrap();
    let doc = std::fs::read_to_string(root.join("docs/trades.md")).unwrap();
    let block = format!("```sh\n{script}```\n");
    assert!(
        doc.contains(&block),
        "docs/trades.md must show tests/cluster/sweep_array.sbatch verbatim in a ```sh block"
    );
    assert!(doc.contains("tests/cluster/sweep_array.sbatch"));
    // the submission the docs give is the one slurm.sh makes (with its own sweep and shards)
    let test = std::fs::read_to_string(root.join("tests/cluster/slurm.sh")).unwrap();
    assert!(test.contains("\"$here/sweep_array.sbatch\" sweep.toml shard 3"));
    assert!(doc.contains("sbatch --array=1-8 sweep_array.sbatch fig27.toml fig27 8"));
}

#[test]
fn specs_run_one_by_one_and_collected_give_the_cli_results_byte_for_byte() {
    let d = tempfile::tempdir().unwrap();
    let sw = write(d.path(), "s.toml", SWEEP);
    let (code, _, err) = common::hoop(
        &["sweep", "s.toml", "--out", "cli", "--jobs", "2"],
        d.path(),
    );
    assert_eq!(code, 0, "{err}");
    let spec = SweepSpec::read(&sw).unwrap();
    let (lay, specs) = run_specs(&spec).unwrap();
    assert_eq!(
        (lay.runs, specs.len(), lay.shape.clone()),
        (12, 12, vec![3, 4])
    );
    assert!(lay.product && !lay.expand);
    // any executor, any order, a retried task given twice
    let mut rows: Vec<(usize, String)> = specs
        .iter()
        .rev()
        .map(|s| {
            let r = run_spec(s).unwrap();
            assert_eq!(r.index, s.index);
            (r.index, r.line)
        })
        .collect();
    rows.push(rows[3].clone());
    let out = d.path().join("collected");
    let c = collect(&lay, rows.clone(), Some(&out)).unwrap();
    assert!(c.complete && c.rows == 12 && c.files.len() == 4, "{c:?}");
    let cli = std::fs::read_to_string(d.path().join("cli/results.csv")).unwrap();
    assert_eq!(c.text, cli);
    assert_eq!(
        std::fs::read_to_string(out.join("results.csv")).unwrap(),
        cli
    );
    for g in ["deployment_time_s", "separation_m", "hinge_angle_deg"] {
        let a = std::fs::read(d.path().join(format!("cli/{g}.npy"))).unwrap();
        let b = std::fs::read(out.join(format!("{g}.npy"))).unwrap();
        assert_eq!(a, b, "{g}");
    }
    // without a folder: the text alone; part of the runs: their rows, no grids
    let part = collect(&lay, rows[..5].to_vec(), None).unwrap();
    assert!(!part.complete && part.files.is_empty() && part.rows == 5);
    assert_eq!(part.text.lines().count(), 6);
    // rows that are not this sweep's
    let mut bad = rows.clone();
    bad[0].1 = bad[0].1.replace(",finished,", ",diverged,");
    bad.push(rows[0].clone());
    let e = collect(&lay, bad, None).unwrap_err().to_string();
    assert!(e.contains("given twice with different rows"), "{e}");
    let e = collect(&lay, [(12, rows[0].1.clone())], None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the sweep's 12 runs"), "{e}");
    let e = collect(&lay, [(5, rows[0].1.clone())], None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("the row is of run"), "{e}");
    let e = collect(&lay, [(0, "0,1,2".to_string())], None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("3 cells, expected"), "{e}");
}

/// The shards of SWEEP in `d`: shard 1 complete, shard 2 with two of its rows, no shard 3.
fn shards(d: &Path) -> (PathBuf, PathBuf) {
    let sw = write(d, "s.toml", SWEEP);
    let (a, b) = (d.join("shard_1"), d.join("shard_2"));
    run_sweep(&sw, &a, 2, Some((1, 3)), |_, _| {}).unwrap();
    run_sweep(&sw, &b, 2, Some((2, 3)), |_, _| {}).unwrap();
    // as if shard 2 had been cancelled after runs 1 and 4: drop runs 7 and 10
    let res = b.join("results.csv");
    let text = std::fs::read_to_string(&res).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("7,") && !l.starts_with("10,"))
        .collect();
    std::fs::write(&res, format!("{}\n", kept.join("\n"))).unwrap();
    (a, b)
}

#[test]
fn status_says_which_runs_are_done_failed_running_queued_or_missing() {
    let d = tempfile::tempdir().unwrap();
    let (a, b) = shards(d.path());
    // the sweep leaves no live marker behind
    assert!(!a.join(LIVE_MARKER).exists() && !a.join(".hoop.lock").exists());
    let st = status(&[a.clone(), b.clone()]).unwrap();
    assert_eq!(st.runs, 12);
    assert_eq!(st.done, vec![0, 1, 3, 4, 6, 9]);
    assert!(st.failed.is_empty() && st.running.is_empty() && st.queued.is_empty());
    assert_eq!(st.missing, vec![2, 5, 7, 8, 10, 11]);
    assert_eq!(st.shards, Some(3));
    assert_eq!(st.folders[1].shard, Some((2, 3)));
    assert_eq!((st.folders[1].done, st.folders[1].shard_runs), (2, 4));
    assert!(!st.complete());
    let (code, out, err) = common::hoop(&["sweep", "status", "shard_1", "shard_2"], d.path());
    assert_eq!(code, 1, "{err}");
    let want = "shard_1  shard 1/3   4 of 4 runs done, 0 failed\n\
                shard_2  shard 2/3   2 of 4 runs done, 0 failed\n\
                12 runs: 6 done (0 failed), 0 running, 0 queued, 6 missing\n\
                missing in shard 2/3: 7, 10 (rerun it with --shard 2/3)\n\
                missing in shard 3/3: 2, 5, 8, 11 (rerun it with --shard 3/3)\n";
    assert_eq!(out, want);
    // a row whose run diverged counts as done and failed (a rerun does not redo it)
    let res = a.join("results.csv");
    let text = std::fs::read_to_string(&res).unwrap();
    let text = text.replacen("\n3,0.05,0.2,finished,", "\n3,0.05,0.2,diverged,", 1);
    assert!(text.contains("3,0.05,0.2,diverged,"), "{text}");
    std::fs::write(&res, text).unwrap();
    let st = status(&[a.clone(), b.clone()]).unwrap();
    assert_eq!((st.failed.clone(), st.done.len()), (vec![3], 6));
    // a live sweep in shard 2's folder (this process, 1 job): its first missing run is
    // running, the other queued; runs of shard 3 are still missing
    let mine = format!(
        "{{\"pid\": {}, \"host\": \"{}\", \"jobs\": 1, \"shard\": \"2/3\"}}",
        std::process::id(),
        std::fs::read_to_string("/proc/sys/kernel/hostname")
            .unwrap()
            .trim()
    );
    std::fs::write(b.join(LIVE_MARKER), &mine).unwrap();
    let st = status(&[a.clone(), b.clone()]).unwrap();
    assert_eq!((st.running.clone(), st.queued.clone()), (vec![7], vec![10]));
    assert_eq!(st.missing, vec![2, 5, 8, 11]);
    assert_eq!(st.folders[1].live.as_ref().unwrap().alive, Some(true));
    let (code, out, _) = common::hoop(&["sweep", "status", "shard_1", "shard_2"], d.path());
    assert_eq!(code, 1);
    assert!(out.contains(&format!(
        "shard_2  shard 2/3   2 of 4 runs done, 0 failed; sweep running (process {}, 1 job)\n",
        std::process::id()
    )));
    assert!(out.contains("12 runs: 6 done (1 failed), 1 running, 1 queued, 4 missing\n"));
    assert!(out.contains("failed: 3\nrunning: 7\nqueued: 10\n"), "{out}");
    // a marker left by a sweep killed outright: its process is gone, its runs are missing
    std::fs::write(
        b.join(LIVE_MARKER),
        mine.replace(&std::process::id().to_string(), "4000000000"),
    )
    .unwrap();
    let st = status(&[a.clone(), b.clone()]).unwrap();
    assert!(st.running.is_empty() && st.missing.len() == 6);
    let (_, out, _) = common::hoop(&["sweep", "status", "shard_2"], d.path());
    assert!(
        out.contains("; its sweep (process 4000000000) is gone\n"),
        "{out}"
    );
    // on another host: taken as running, said to be unchecked
    std::fs::write(
        b.join(LIVE_MARKER),
        mine.replace("\"host\": \"", "\"host\": \"x"),
    )
    .unwrap();
    let st = status(std::slice::from_ref(&b)).unwrap();
    assert_eq!(st.folders[0].live.as_ref().unwrap().alive, None);
    assert_eq!(st.running, vec![7]);
    std::fs::remove_file(b.join(LIVE_MARKER)).unwrap();
    // the JSON form
    let (code, out, _) = common::hoop(
        &["sweep", "status", "shard_1", "shard_2", "--json"],
        d.path(),
    );
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["missing"], serde_json::json!([2, 5, 7, 8, 10, 11]));
    assert_eq!(v["failed"], serde_json::json!([3]));
}

#[test]
fn status_of_a_complete_sweep_exits_0_and_bad_folders_exit_2() {
    let d = tempfile::tempdir().unwrap();
    write(d.path(), "s.toml", SWEEP);
    let (code, _, err) = common::hoop(&["sweep", "s.toml", "--out", "full"], d.path());
    assert_eq!(code, 0, "{err}");
    let (code, out, _) = common::hoop(&["sweep", "status", "full"], d.path());
    assert_eq!(code, 0);
    assert_eq!(
        out,
        "full  all         12 of 12 runs done, 0 failed\n\
         12 runs: 12 done (0 failed), 0 running, 0 queued, 0 missing\n"
    );
    std::fs::create_dir(d.path().join("empty")).unwrap();
    let (code, _, err) = common::hoop(&["sweep", "status", "full", "empty"], d.path());
    assert_eq!(code, 2);
    assert!(
        err.contains("empty/sweep.json: missing: not the output folder of `hoop sweep`"),
        "{err}"
    );
    write(d.path(), "o.toml", &SWEEP.replace("0.2]\n[[", "0.3]\n[["));
    let (code, _, err) = common::hoop(&["sweep", "o.toml", "--out", "other"], d.path());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = common::hoop(&["sweep", "status", "full", "other"], d.path());
    assert_eq!(code, 2);
    assert!(err.contains("from another sweep"), "{err}");
    let (code, _, err) = common::hoop(&["sweep", "status"], d.path());
    assert_eq!(code, 2, "{err}");
}
