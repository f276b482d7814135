#!/usr/bin/env bash
# The flagship demo: set up, build, and run the thesis's fig. 6.22 (complete
# differential force controller) on the built-in thesis plant. Leaves
# out/fig6.22.csv and out/fig6.22.png and prints the metrics.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset host >/dev/null
cmake --build --preset host -j"$(nproc 2>/dev/null || echo 2)" >/dev/null
mkdir -p out
scenario=${1:-fig6.22}
./build/host/host_sim/sma_sim run --scenario "$scenario" --csv "out/$scenario.csv"
/usr/bin/python3 tools/plot/sma_plot.py "out/$scenario.csv" -o "out/$scenario.png" \
  --title "$scenario on the thesis plant (smadrive host_sim)"
echo "wrote out/$scenario.csv and out/$scenario.png"
