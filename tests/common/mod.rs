//! Shared by the command-line tests: run the `hoop` binary.
use std::path::Path;
use std::process::Command;

/// Run `hoop ARGS` in `dir`: (exit code, stdout, stderr).
pub fn hoop(args: &[&str], dir: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hoop");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
