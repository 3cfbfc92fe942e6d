#!/usr/bin/env bash
# The paper's Table 1, row by row (docs/results.md, "The paper's Table 1, every row"): each row's
# kind of data at the row's image size, on a 2-degree orbit, with the encoder's defaults and with
# the best fixed settings of issue 9 (--near 1 --references 2), P-frames summarized by
# bench/stream_summary.py (median bits/pixel and PSNR against R_M's full render).
#   IBRAC_DATA=/work/data nice -n 10 bench/paper_table1/run.sh [IBRAC] [FRAMES]
# The paper names only row (a)'s data (brainsmall.den); the others are the nearest real data sets
# of scripts/get-data by size: (b) Colin27 ch2.nii.gz (181x217x181) for 256x256x128, (c) the Utah
# teapot (992 triangles) for 897, (d) the dragon at res3 (47,794) for 33,264, (e) brainsmall.den
# halved (64x64x42, bench/paper_table1/halve_den.py) for 64x64x64.
set -euo pipefail
ibrac="$(realpath "${1:-build/bin/ibrac}")"
frames="${2:-60}"
here="$(dirname "$(realpath "$0")")"
data="${IBRAC_DATA:-$here/../../data}"
out="${OUT:-$(mktemp -d)}"
mkdir -p "$out"
small="$out/brainsmall_half.raw"
dims="$(python3 "$here/halve_den.py" "$data/brainsmall.den" "$small")"

# Settings: the defaults, issue 9's best fixed settings, and one more per kind: for volumes
# references at most 4 degrees apart, for meshes 4 samples a pixel (their error is aliasing:
# docs/results.md, "Zoom paths with one and two references").
base="near1_refs2 --near 1 --references 2"
volume_settings=(defaults "$base" "near1_refs2_angle4 --near 1 --references 2 --max-angle 4")
mesh_settings=(defaults "$base" "near1_refs2_spp4 --near 1 --references 2 --spp 4")

row() {  # row NAME SIZE volume|mesh SCENE-OPTIONS...
  local name="$1" size="$2" kind="$3"
  shift 3
  local -n settings_of="${kind}_settings"
  local settings
  for settings in "${settings_of[@]}"; do
    local tag="${settings%% *}" options=""
    [ "$tag" = defaults ] || options="${settings#* }"
    # shellcheck disable=SC2086  # the options are words
    "$ibrac" encode "$@" --size "$size" --path orbit --step 2 --frames "$frames" --psnr \
      --stats "$out/${name}_$tag.jsonl" -o "$out/${name}_$tag.ibrac" $options > /dev/null
    echo "$name $tag $(python3 "$here/../stream_summary.py" "$out/${name}_$tag.jsonl" \
      "${size%x*}" "${size#*x}")"
  done
}

row a_brainsmall 512x512 volume --scene "$data/brainsmall.den"
row b_ch2 256x256 volume --scene "$data/ch2.nii.gz"
row c_teapot 512x512 mesh --scene "$data/teapot.obj"
row d_dragon_res3 400x400 mesh --scene "$data/dragon_res3.ply.gz"
row e_brainsmall_half 256x256 volume --scene "$small" --dims "$dims"
