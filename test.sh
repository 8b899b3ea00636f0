#!/usr/bin/env bash
# The tests (the README's test command): the Rust workspace, then the Python package
# built from this checkout into a fresh virtual environment and its pytest suite.
# Needs a Rust toolchain and python3 (with venv); everything else is fetched here.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

echo "== cargo test --workspace"
cargo test --workspace

echo "== [${SECONDS} s] Python: pip install ./python into a fresh venv, then pytest python/tests"
venv="${UDQ_TEST_VENV:-target/python-test-venv}"
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet -r python/requirements-test.txt
# built as a user's pip builds it, without the clippy wrapper CI runs cargo test under
# (.ci/run): clippy-driver turns rustc's MIR optimisations off, which is not the package
# users get
env -u RUSTC_WORKSPACE_WRAPPER -u CLIPPY_ARGS "$venv/bin/python" -m pip install --quiet ./python
# run from the repository root: python/udq (the sources, without the compiled module)
# must not shadow the installed package
"$venv/bin/python" -m pytest -q python/tests
