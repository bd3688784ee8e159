"""Shared fixtures: the repository, the bundled sample, and the CLI and C library that
`cargo build --release` / `cargo test --release` leave in target/release (CI runs those
first; locally, build them or set MORTONMESH_CLI / MORTONMESH_LIB)."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "docs" / "examples" / "aioc_k1_fcu_100um.geojson"


def _artifact(env, name):
    release = ROOT / "target" / "release"
    # `cargo test` leaves the library's artifacts in deps/ only; `cargo build` copies them up.
    found = [q for q in (release / name, release / "deps" / name) if q.exists()]
    p = pathlib.Path(os.environ.get(env) or (found[0] if found else release / name))
    if not p.exists():
        if os.environ.get("CI"):
            pytest.fail(f"{p} is missing: run cargo build --release first")
        pytest.skip(f"{p} is missing (cargo build --release)")
    return p


@pytest.fixture(scope="session")
def cli():
    return _artifact("MORTONMESH_CLI", "mortonmesh")


@pytest.fixture(scope="session")
def libmm():
    return _artifact("MORTONMESH_LIB", "libmortonmesh.so")


@pytest.fixture(scope="session")
def sample():
    return SAMPLE


@pytest.fixture()
def tmp(tmp_path):
    yield tmp_path
    shutil.rmtree(tmp_path, ignore_errors=True)
