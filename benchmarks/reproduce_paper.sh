#!/usr/bin/env bash
# The paper's experiment (Sec. 5, Fig. 3) at full scale: 4 maps x 5 strategies x the usual,
# Return (both readings), Wait and combined regimes, 20 agents, 500,000 ticks, 5 seeds; then
# the scaling table (5, 10, 20, 40 agents) and the report. Resumable: rerun after any
# interruption and only the missing trials run. Run from the repository root.
set -euo pipefail
DB=${DB:-benchmarks/results/paper.sqlite}
SEEDS=${SEEDS:-0-4}
WORKERS=${WORKERS:-2}
CCPP=${CCPP:-.venv/bin/ccpp}
"$CCPP" sweep --maps all --strategies r,pgs,rs,bnps,amtds-esc --regimes all \
    --return-modes both --seeds "$SEEDS" --ticks 500000 --workers "$WORKERS" --db "$DB"
"$CCPP" sweep --maps all --strategies amtds-esc --regimes usual,return,wait \
    --return-modes both --agents 5,10,20,40 --seeds "$SEEDS" --ticks 500000 \
    --workers "$WORKERS" --db "$DB"
# What the [recon]/[fix] options of docs/model.md change where a claim does not hold.
for OPTION in contribution_ticks=all requirement_sample=replacement el_time=tick \
    requirement_scale=per_node min_visited=20; do
    "$CCPP" sweep --maps all --strategies amtds-esc --regimes return,wait --return-modes both \
        --option "$OPTION" --seeds 0-2 --ticks 500000 --workers "$WORKERS" --db "$DB"
done
"$CCPP" report --db "$DB" --out benchmarks/results
