#!/usr/bin/env bash
# A day at the rig, command to command: every step reads the previous step's file as written.
#
#   examples/day-at-the-rig/day.sh OUT_DIR
#
# runs `rotorstate` (from PATH, or $ROTORSTATE) on this directory's rig file `rotor.toml` — a
# 4-bladed hingeless model rotor, R = 1.0 m, blades fixed at 0.1 m, 1200 rpm, with its channel
# map — and writes everything into OUT_DIR. The test `crates/rotorstate-cli/tests/day.rs` runs
# it and checks the numbers at the end against the truth the simulation recorded.
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
out="${1:?usage: day.sh OUT_DIR}"
rs="${ROTORSTATE:-rotorstate}"
rig="$here/rotor.toml"
mkdir -p "$out"
cd "$out"

# 1. The blade: modes, Southwell coefficients, Lock number; the Campbell diagram (a warning
#    names any crossing within 10 % of the operating speed).
"$rs" blade --config "$rig" > blade.txt
"$rs" campbell --config "$rig" --svg campbell.svg --json > campbell.json

# 2. Where to put two accelerometers for two modes, one kept near the root at 0.15 R, the search
#    open to the tip; the result names the inverse filter's own errors at those stations.
"$rs" place --config "$rig" --count 2 --fixed 0.15 --bounds 0.12,1.0 --json > place.json

# 3. The inverse-model filter at the placed stations, inspected before it is used.
"$rs" design-filter --config "$rig" --modes 2 --sensors place.json --harmonics 4 --json > design.json

# 4. Simulate the identification run: the rig file's multisine at 1..4/rev on the collective,
#    accelerometers at the placed stations, 6 s at 2 kHz.
"$rs" simulate --config "$rig" --sensors place.json --duration 6s --rate 2000 --out run.parquet > simulate.txt

# 5. Estimate the two modes with exactly the filter designed in step 3.
"$rs" estimate --method inverse --input run.parquet --design design.json --out estimate.parquet --json > estimate.json

# 6. Down to 400 Hz (20 samples a revolution) through a zero-phase anti-alias filter.
"$rs" resample --input estimate.parquet --rate 400 --out estimate_400.parquet > resample.txt

# 7. Models from blade 1's pitch to its estimated flap: ARX and Box–Jenkins.
"$rs" identify arx --input estimate_400.parquet --y b1_q1_est --u b1_pitch_rad --orders 6,6,1 --detrend --json > arx.json
"$rs" identify bj --input estimate_400.parquet --y b1_q1_est --u b1_pitch_rad --orders 5,2,2,5,1 --detrend --json > bj.json

# 8. The same run as the lab records it — the buffer card's tagged words and a PCM bit stream,
#    through the rig's channel map — read back by `daq` and estimated with the same design.
"$rs" daq synthesise run.parquet --as tagged --map "$rig" --out run.tag --json > synthesise_tagged.json
"$rs" daq synthesise run.parquet --as pcm --map "$rig" --out run.pcm --json > synthesise_pcm.json
"$rs" daq channels run.tag --map "$rig" --rate 2000 --out tagged.parquet --json > channels_tagged.json
"$rs" daq decode run.pcm --map "$rig" --frame-rate 2000 --out pcm.parquet --json > decode_pcm.json
"$rs" estimate --method inverse --input tagged.parquet --config "$rig" --design design.json --out estimate_tagged.parquet --json > estimate_tagged.json
"$rs" estimate --method inverse --input pcm.parquet --config "$rig" --design design.json --out estimate_pcm.parquet --json > estimate_pcm.json

echo "day at the rig done: $out"
