#!/usr/bin/env bash
# Conformance: the official Python MCAP readers must agree with gdamp's reader on a log.
#
#   tests/conformance/run.sh [LOG]
#
# Without LOG it writes the synthetic fixture (crates/record/examples/write_demo.rs --small).
# Our reader's view comes from $GDAMP_INFO (default: `gdamp info`, through cargo run).
# Installs mcap and mcap-protobuf-support (PyPI) into a venv when they are missing.
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${TMPDIR:-/tmp}/gdamp-conformance"
mkdir -p "$out"
py="${PYTHON:-python3}"
if ! "$py" -c "import mcap, mcap_protobuf" 2>/dev/null; then
    if [ ! -x "$out/venv/bin/python" ]; then
        "$py" -m venv "$out/venv"
    fi
    py="$out/venv/bin/python"
    "$py" -c "import mcap, mcap_protobuf" 2>/dev/null ||
        "$py" -m pip install --quiet mcap mcap-protobuf-support
fi
log="${1:-$out/fixture.mcap}"
if [ $# -lt 1 ]; then
    cargo run --quiet -p gdamp-record --example write_demo -- "$log" --small
fi
info="${GDAMP_INFO:-cargo run --quiet -- info}"
$info "$log" --json >"$out/info.json"
"$py" tests/conformance/check_log.py "$log" "$out/info.json"
