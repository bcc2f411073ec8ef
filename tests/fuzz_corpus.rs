//! The fuzz corpus replayed (issue 17): every input kept in `fuzz/corpus/<target>` (the seeds
//! and what `fuzz/run` found), and 32 truncations of each, through the same entry points as
//! the libFuzzer targets (`hoop::fuzzing`): none may panic, and each returns within seconds.
use std::path::Path;
use std::time::{Duration, Instant};

fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

#[test]
fn every_corpus_input_and_its_truncations_return_without_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    for (name, target) in hoop::fuzzing::TARGETS {
        let inputs = files(&root.join(name));
        assert!(!inputs.is_empty(), "fuzz/corpus/{name} is empty");
        for p in inputs {
            let data = std::fs::read(&p).expect("read");
            let t0 = Instant::now();
            target(&data);
            for k in 1..32 {
                target(&data[..data.len() * k / 32]);
            }
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "{}: {:?}",
                p.display(),
                t0.elapsed()
            );
        }
    }
}

#[test]
fn hostile_inputs_return_without_panic() {
    let cases: [&[u8]; 9] = [
        b"",
        b"\0\0\0",
        b"\xff\xfe",
        b"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
        b"[[coil]]\nnodes = 99999999999999999999\n",
        b"[[coil]]\nnodes = 1000000000\nshape = \"half_fold\"\n",
        b"[[coil]]\nradius = 1e308\nwire_radius = 1e-308\nnodes = 3\n",
        b"1e308 1e308 1e308\n-1e308 0 0\nnan 0 0\n",
        b"coil[4294967295].current=1\ncoil[-1].nodes=3\n=\n",
    ];
    for (_, target) in hoop::fuzzing::TARGETS {
        for c in cases {
            target(c);
        }
    }
}
