import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def hoop_cli():
    """The `hoop` CLI binary: $HOOP_BIN, else the repository's target/release/hoop (built by
    `cargo build --release`, as .ci/run does before the Python tests)."""
    cand = [os.environ.get("HOOP_BIN"), str(REPO / "target" / "release" / "hoop"), shutil.which("hoop")]
    for c in cand:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    pytest.skip("the hoop CLI is not built (cargo build --release, or set HOOP_BIN)")
