#!/usr/bin/env bash
# The project's test command (README, CI): the workspace suite, then the Python package (built
# and installed by pip into its own virtual environment .venv-test, then its pytest suite), then
# the fuzz entry points on their seeded corpus (stable toolchain), then a short real fuzz run of
# every cargo-fuzz target when a nightly toolchain and cargo-fuzz are installed.
#
#   ./run-tests.sh                       everything
#   FUZZ_SECONDS=60 ./run-tests.sh       longer fuzz runs (default 20 s per target)
#   ROTORSTATE_SKIP_FUZZ_RUN=1 ...       skip the short fuzz run (the seeded corpus still runs)
#   ROTORSTATE_SKIP_BROWSER=1 ...        skip the headless-Chromium tests (report, monitor page; printed loudly)
#   PYTHON=python3.12 ./run-tests.sh     the interpreter of the Python stage (default python3, ≥ 3.11)
set -euo pipefail
cd "$(dirname "$0")"

fuzz_seconds="${FUZZ_SECONDS:-20}"
fuzz_targets=(frame_sync tagged_words uff58)

banner() { printf '\n==== %s\n' "$*"; }

if [[ "${ROTORSTATE_SKIP_BROWSER:-}" == "1" ]]; then
    printf '\n**********************************************************************\n'
    printf '* WARNING: ROTORSTATE_SKIP_BROWSER=1: the report and the live monitor *\n'
    printf '* page are NOT rendered in Chromium; those two tests check nothing.  *\n'
    printf '**********************************************************************\n\n'
fi

banner "workspace tests (cargo test --workspace)"
cargo test --workspace

banner "Python package (pip install . into .venv-test, then pytest python/tests)"
# Its own virtual environment, so the machine's Python is left alone; the package is built from
# this checkout by maturin (pyproject.toml, profile python-release, in target/) and reinstalled
# every run. The suite compares against scipy, numpy, pandas, polars and pyarrow, and against the
# messages of the `rotorstate` binary the workspace tests just built (target/debug).
python="${PYTHON:-python3}"
venv="$PWD/.venv-test"
if ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
    echo "error: the Python stage needs Python >= 3.11; $python is $("$python" --version 2>&1)" >&2
    exit 1
fi
if [[ ! -x "$venv/bin/python" ]]; then
    "$python" -m venv "$venv"
fi
vpy="$venv/bin/python"
"$vpy" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$vpy" -m pip install --quiet --disable-pip-version-check \
    maturin pytest numpy scipy pandas polars pyarrow duckdb "dask[distributed]"
started=$SECONDS
# --no-build-isolation: the venv's maturin builds it (its PEP 517 hook runs `maturin` from PATH).
PATH="$venv/bin:$PATH" "$vpy" -m pip install --disable-pip-version-check \
    --no-deps --force-reinstall --no-build-isolation .
echo "pip install . took $((SECONDS - started)) s"
"$vpy" -m pytest python/tests -q -p no:cacheprovider

banner "fuzz entry points on the seeded corpus (cargo test --manifest-path fuzz/Cargo.toml)"
# In the workspace's target directory and test profile, so the dependencies built for the
# workspace suite are reused (a separate release build of them takes many minutes on 2 cores).
CARGO_TARGET_DIR="$PWD/target" cargo test --manifest-path fuzz/Cargo.toml

banner "short fuzz run (${fuzz_seconds} s per target)"
if [[ "${ROTORSTATE_SKIP_FUZZ_RUN:-}" == "1" ]]; then
    echo "skipped: ROTORSTATE_SKIP_FUZZ_RUN=1"
elif ! rustup toolchain list 2>/dev/null | grep -q '^nightly'; then
    echo "skipped: no nightly toolchain (rustup toolchain install nightly), so no cargo-fuzz run"
elif ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    echo "skipped: cargo-fuzz is not installed (cargo install cargo-fuzz --locked)"
else
    (
        cd fuzz
        # A toolchain that cannot build the sanitized targets (a nightly too old or too new for a
        # dependency) is reported loudly and skips the run; a crash found by fuzzing fails.
        if ! cargo +nightly fuzz build; then
            echo "WARNING: cargo +nightly fuzz build failed: the short fuzz run is SKIPPED"
            exit 0
        fi
        log="$(mktemp)"
        scratch="$(mktemp -d)"
        trap 'rm -rf "$log" "$scratch"' EXIT
        for t in "${fuzz_targets[@]}"; do
            # Start from the committed seeds (if any) and the past findings
            # (corpus/<target>_regressions, also replayed by the seeded-corpus test) in a scratch
            # directory: what the run adds to the corpus is not kept. An input that takes over
            # 10 s is a hang and fails the run, as a crash does.
            rm -rf "${scratch:?}"/*
            for seeds in "corpus/$t" "corpus/${t}_regressions"; do
                if [[ -d "$seeds" ]]; then cp -a "$seeds/." "$scratch/"; fi
            done
            echo "fuzz $t for ${fuzz_seconds} s"
            if ! cargo +nightly fuzz run "$t" "$scratch" -- \
                -max_total_time="$fuzz_seconds" -max_len=8192 -timeout=10 -print_final_stats=1 >"$log" 2>&1; then
                tail -n 40 "$log"
                echo "fuzz target $t FAILED; the crashing input is under fuzz/artifacts/$t/"
                exit 1
            fi
            grep -E '^(Done|stat::number_of_executed_units|stat::peak_rss_mb)' "$log" || true
        done
    )
fi

if [[ "${ROTORSTATE_SKIP_BROWSER:-}" == "1" ]]; then
    printf '\nWARNING: the headless-Chromium tests (report, monitor page) were SKIPPED (ROTORSTATE_SKIP_BROWSER=1).\n'
fi
echo "all tests passed"
