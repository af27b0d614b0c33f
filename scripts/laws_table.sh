#!/usr/bin/env bash
# The current laws on the paper's reference run (10 s of [D&P] eq. 23 on
# the hydraulic davliakos2008 plant, OEJF, 1 kHz), as a Markdown table.
# Usage: scripts/laws_table.sh [extra simulate flags...]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p stewart-sim
bin=target/release/stewart
printf '| law | RMS / max position error after 1 s | RMS / max orientation error after 1 s | settling time | peak current | peak supply flow |\n'
printf '|---|---|---|---|---|---|\n'
for law in observer-force-loop compressible force-loop paper; do
  "$bin" simulate --law "$law" --no-mcap --json --no-progress "$@" | python3 -c '
import json, math, sys
d = json.load(sys.stdin)
law = sys.argv[1]
s = d["settling_time_s"]
print(f"| `{law}` | {d['"'"'rms_position_error_after_transient_m'"'"']*1e3:.3f} / {d['"'"'max_position_error_after_transient_m'"'"']*1e3:.3f} mm"
      f" | {math.degrees(d['"'"'rms_orientation_error_after_transient_rad'"'"']):.3f} / {math.degrees(d['"'"'max_orientation_error_after_transient_rad'"'"']):.3f}°"
      f" | {'"'"'never (5 % band)'"'"' if s is None else f'"'"'{s:.3f} s'"'"'}"
      f" | {d['"'"'peak_current_a'"'"']*1e3:.1f} mA | {d['"'"'peak_supply_flow_lpm'"'"']:.0f} L/min |")
' "$law"
done
