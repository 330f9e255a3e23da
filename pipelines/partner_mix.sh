#!/bin/bash
# The partner mix of issue 30's sixth and seventh probes (docs/teams.md): 20 LeRobot datasets,
# TEACHER acting, 0-10 kg. Five groups by the partner's share of the payload's weight (mix10:
# 0.5, ws020 ... ws080: 0.2 ... 0.8), each the scripted partner and the three emergent leaders
# at impedance x 1-32; every set has its own seed, as in the probes.
#
#   bash pipelines/partner_mix.sh TEACHER.onnx OUT [LOWPASS_S]
#
# LOWPASS_S (default 0): EnvConfig.wrench_lowpass_s of the acting teacher. The sets are
# OUT/<group>/<partner>; pass them all to train-student or train-estimator with --dataset.
set -euo pipefail
if [ $# -lt 2 ]; then echo "usage: bash pipelines/partner_mix.sh TEACHER.onnx OUT [LOWPASS_S]" >&2; exit 2; fi
teacher=$1; out=$2; lowpass=${3:-0}
P=${PAINT_DATA:-.venv/bin/paint-data}
mkdir -p "$out"
# group, weight share, first seed, scripted episodes, episodes per leader
for row in "mix10 0.5 21 48 32" "ws020 0.2 41 24 16" "ws035 0.35 51 24 16" \
           "ws065 0.65 61 24 16" "ws080 0.8 71 24 16"; do
  read -r group share seed scripted led <<< "$row"
  printf 'env:\n  wrench_lowpass_s: %s\n  partner: {weight_share: %s}\n' "$lowpass" "$share" \
    > "$out/$group.yaml"
  printf 'env:\n  wrench_lowpass_s: %s\n  partner: {weight_share: %s}\n  leader: {stiffness_scale_range: [1, 32]}\n' \
    "$lowpass" "$share" > "$out/${group}_led.yaml"
  $P collect --policy "teacher:$teacher" --mass-range 0,10 --episodes "$scripted" \
    --seed "$seed" --workers 1 --formats lerobot --config "$out/$group.yaml" \
    --out "$out/$group/scripted"
  k=1
  for leader in impedance-leader human-walker robot-leader; do
    $P collect --policy "teacher:$teacher" --mass-range 0,10 --episodes "$led" \
      --seed $((seed + k)) --workers 1 --formats lerobot --partner "$leader" \
      --config "$out/${group}_led.yaml" --out "$out/$group/$leader"
    k=$((k + 1))
  done
done
