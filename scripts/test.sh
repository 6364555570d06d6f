#!/usr/bin/env bash
# The whole test suite, as CI runs it: set-up, formatting, lints, unit/integration/property
# tests (MuJoCo headless), a valgrind memcheck of the FFI layer, and a benchmark build.
set -euo pipefail
# The tests expect the documented durations: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."

scripts/setup.sh

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy -D warnings"
cargo clippy --release --all-targets -- -D warnings
# The optional features too (arrow: the binary trajectory log).
cargo clippy --release --all-targets --all-features -- -D warnings

echo "== the library without the CLI crates (default-features = false)"
cargo check --release --no-default-features --lib

echo "== cargo doc -D warnings"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps --all-features --quiet

echo "== cargo test"
PROPTEST_CASES="${PROPTEST_CASES:-512}" cargo test --release --all-targets --all-features
# --all-targets leaves out the doctests: the runnable examples in the docs run here.
cargo test --release --doc --all-features

echo "== valgrind memcheck (run, check, bad model)"
bin=target/release/smfel
vg=(valgrind --quiet --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite
    --show-leak-kinds=definite)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"${vg[@]}" "$bin" run models/two_link.xml --duration 0.3 --out "$tmp/run" >/dev/null
"${vg[@]}" "$bin" check models/two_link.xml --states 50 >/dev/null
printf '<mujoco><worldbody><body' > "$tmp/broken.xml"
set +e
"${vg[@]}" "$bin" run "$tmp/broken.xml" --out "$tmp/bad" 2>/dev/null
code=$?
set -e
if [ "$code" -ne 2 ]; then
  echo "error: valgrind run on a broken model exited $code (99 = memcheck error, 2 expected)" >&2
  exit 1
fi
echo "valgrind: no invalid access and no definitely lost block"

# ---- Python (issue 23): the package's lints and its tests against the extension that
# scripts/setup.sh built into .venv/.
echo "== python: cargo clippy -p smfel-python -D warnings"
cargo clippy --release -p smfel-python --all-targets -- -D warnings
echo "== python: pytest"
.venv/bin/python -m pytest -q python/tests
