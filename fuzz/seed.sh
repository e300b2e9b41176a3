#!/usr/bin/env bash
# Seeds fuzz/corpus/<target>/ from the real files in ../shared/data and from files bomi
# itself writes (recordings, tables, BIDS-Motion, segment maps). The corpus is never
# committed (fuzz/.gitignore). Usage: fuzz/seed.sh [DATA_DIR]   (needs target/*/bomi
# built: cargo build -p bomi-cli).
set -euo pipefail
cd "$(dirname "$0")"
data=${1:-../../shared/data}
bomi=${BOMI:-}
for b in ../target/release/bomi ../target/debug/bomi; do
  [[ -z $bomi && -x $b ]] && bomi=$b
done
[[ -n $bomi ]] || { echo "build bomi first: cargo build -p bomi-cli" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

seed() { # target file...
  local t=$1; shift
  mkdir -p "corpus/$t"
  for f in "$@"; do
    cp "$f" "corpus/$t/$(basename "$f")"
    # A short head of each file too: libFuzzer mutates small inputs much faster.
    head -c 4096 "$f" > "corpus/$t/head-$(basename "$f")"
  done
}

seed motive "$data"/motive/*.csv
seed c3d "$data"/c3d/*.c3d
seed bvh "$data"/bvh/*.bvh

# Recordings: synthesised and imported ones, whole and cut as by a crash.
"$bomi" protocol --robot quadrotor --maneuver-s 1 --rest-s 0.5 --reps 1 --out "$work/p.json"
"$bomi" synth --robot quadrotor --rate 20 --maneuver-s 1 --rest-s 0.5 --reps 1 --out "$work/synth.mcap"
"$bomi" synth --robot quadrotor --rate 20 --maneuver-s 1 --rest-s 0.5 --reps 1 --out "$work/synth.tsv"
"$bomi" synth --robot quadrotor --rate 20 --maneuver-s 1 --rest-s 0.5 --reps 1 --out "$work/synth.csv"
"$bomi" import "$data/bvh/cmu_12_01_walk.bvh" --protocol "$work/p.json" --out "$work/imported.mcap"
size=$(stat -c %s "$work/synth.mcap")
head -c $((size * 2 / 3)) "$work/synth.mcap" > "$work/crashed.mcap"
mkdir -p corpus/recording
cp "$work/synth.mcap" "$work/imported.mcap" "$work/crashed.mcap" corpus/recording/

mkdir -p corpus/table
cp "$work/synth.tsv" corpus/table/synth.tsv.in
cp "$work/synth_poses.tsv" corpus/table/poses.tsv.in
{ printf '\001'; cat "$work/synth.csv"; } > corpus/table/synth.csv.in
# The first byte picks the delimiter (even: tab).
for f in corpus/table/synth.tsv.in corpus/table/poses.tsv.in; do
  { printf '\000'; cat "$f"; } > "$f.x" && mv "$f.x" "$f"
done

# BIDS-Motion: motion.tsv NUL channels.tsv NUL motion.json [NUL channels.json].
"$bomi" export "$work/synth.mcap" --bids --out "$work/bids"
mkdir -p corpus/bids
for m in $(find "$work/bids" -name '*_motion.tsv'); do
  b=${m%_motion.tsv}
  {
    cat "$m"; printf '\000'; cat "${b}_channels.tsv"; printf '\000'; cat "${b}_motion.json"
    [[ -f ${b}_channels.json ]] && { printf '\000'; cat "${b}_channels.json"; }
  } > "corpus/bids/$(basename "$b").in"
done

# Segment maps: the ones bomi suggests for each real file.
mkdir -p corpus/segments
for f in "$data"/motive/*.csv "$data"/c3d/*.c3d "$data"/bvh/*.bvh; do
  "$bomi" inspect "$f" --segments-out "corpus/segments/$(basename "$f").toml" > /dev/null
done

# OSC/VMC: a bone, a root, a time message and a bundle of them.
mkdir -p corpus/osc
python3 - corpus/osc <<'PY'
import struct, sys, os
def s(x):
    b = x.encode() + b"\0"
    return b + b"\0" * (-len(b) % 4)
def msg(addr, tags, *args):
    out = s(addr) + s("," + tags)
    for t, a in zip(tags, args):
        out += s(a) if t == "s" else struct.pack(">f", a) if t == "f" else struct.pack(">i", a)
    return out
def bundle(*els):
    out = s("#bundle") + struct.pack(">Q", 1)
    for e in els:
        out += struct.pack(">i", len(e)) + e
    return out
bone = msg("/VMC/Ext/Bone/Pos", "sfffffff", "LeftHand", 0.1, 1.2, 0.3, 0.0, 0.0, 0.0, 1.0)
root = msg("/VMC/Ext/Root/Pos", "sfffffff", "root", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
time = msg("/VMC/Ext/T", "f", 12.5)
other = msg("/VMC/Ext/OK", "i", 1)
d = sys.argv[1]
for name, b in [("bone", bone), ("root", root), ("time", time), ("other", other),
                ("bundle", bundle(time, root, bone, bundle(other)))]:
    open(os.path.join(d, name + ".osc"), "wb").write(b)
PY
for d in corpus/*/; do echo "$(basename "$d"): $(ls "$d" | wc -l) seeds"; done
