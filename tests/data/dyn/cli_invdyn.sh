#!/bin/sh
# gait invdyn end to end: exit codes, text, JSON, CSV, --compare.
# $1 = the gait binary. Skips (77) without GAIT_DATA.
set -u
GAIT="$1"
fail() { echo "FAIL: $*" >&2; exit 1; }
"$GAIT" invdyn --help >/dev/null || fail "--help"
"$GAIT" invdyn --bogus >/dev/null 2>&1; [ $? -eq 2 ] || fail "unknown option must exit 2"
"$GAIT" invdyn >/dev/null 2>&1; [ $? -eq 2 ] || fail "no file must exit 2"
"$GAIT" invdyn /nonexistent/trial.c3d >/dev/null 2>&1; [ $? -eq 4 ] || fail "missing file must exit 4"
# --segment range-checked (a COM of -50 gave a knee moment of -33218 N m)
"$GAIT" invdyn x.c3d --segment l,shank,1,-50,0.05 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--segment COM -50 must exit 2"
if [ -z "${GAIT_DATA:-}" ] || [ ! -d "$GAIT_DATA" ]; then
    echo "SKIP: GAIT_DATA is not set"; exit 77
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
"$GAIT" invdyn "$GAIT_DATA/c3d/gait-pig.c3d" --body-mass 70 > "$tmp/out.txt" || fail "text run"
grep -q "J2" "$tmp/out.txt" || fail "no criteria in the text output"
"$GAIT" invdyn "$GAIT_DATA/c3d/gait-pig.c3d" --json --csv "$tmp/c.csv" > "$tmp/out.json" || fail "json run"
grep -q '"J4"' "$tmp/out.json" || fail "no J4 in the JSON"
head -1 "$tmp/c.csv" | grep -q "knee_r_moment_Nm" || fail "CSV header"
[ "$(wc -l < "$tmp/c.csv")" -gt 100 ] || fail "CSV rows"
"$GAIT" invdyn "$GAIT_DATA/opensim/subject01_walk.trc" --forces "$GAIT_DATA/opensim/subject01_walk_grf.mot" \
    --compare "$GAIT_DATA/opensim/subject01_walk.trc" > "$tmp/cmp.txt" 2>&1
rc=$?
# --forces applies to both sessions: a one-stride trial gives a comparison with n = 1
[ $rc -eq 0 ] || { cat "$tmp/cmp.txt" >&2; fail "compare run ($rc)"; }
grep -q "Welch" "$tmp/cmp.txt" || fail "no comparison table"
# a prosthetic shank within the ranges: applied, the knee moments of the
# ordinary size (below 200 N m)
"$GAIT" invdyn "$GAIT_DATA/opensim/subject01_walk.trc" --forces "$GAIT_DATA/opensim/subject01_walk_grf.mot" \
    --segment l,shank,1.2,0.3,0.012 --json > "$tmp/seg.json" || fail "--segment run"
python3 - "$tmp/seg.json" <<'PYEOF' || fail "--segment: knee moments"
import json, sys
d = json.load(open(sys.argv[1]))
k = [abs(s["joints"]["knee_l"][p]) for s in d["sessions"][0]["strides"] for p in ("peak_max", "peak_min")
     if "knee_l" in s["joints"]]
assert k and max(k) < 200, k
PYEOF
# the plates' events: a load on a plate at the first sample is no strike,
# so no stride starts at 0 s
"$GAIT" invdyn "$GAIT_DATA/opensim/subject01_walk.trc" --forces "$GAIT_DATA/opensim/subject01_walk_grf.mot" \
    --events force --json > "$tmp/ev.json" || fail "--events force run"
grep -q '"t0":' "$tmp/ev.json" || fail "--events force: no stride"
! grep -q '"t0":0.0000' "$tmp/ev.json" || fail "--events force: a stride from the first sample"
# gait-pig-nz.c3d: a load with no foot near it on the third plate, numbered
# from 1 as gait inspect numbers them
"$GAIT" invdyn "$GAIT_DATA/c3d/gait-pig-nz.c3d" > /dev/null 2> "$tmp/nz.err"
[ $? -eq 1 ] || fail "gait-pig-nz.c3d: a force without a contact must exit 1"
grep -q "plate 3: a load of" "$tmp/nz.err" || { cat "$tmp/nz.err" >&2; fail "gait-pig-nz.c3d: not plate 3"; }
"$GAIT" inspect "$GAIT_DATA/c3d/gait-pig-nz.c3d" --no-strides | grep -q "plate 3: .*peak vertical force 150.9 N" \
    || fail "gait inspect: plate 3 of gait-pig-nz.c3d not the 150.9 N one"
cat "$tmp/out.txt"
echo "ok"
