#!/bin/sh
# gait fit end to end: exit codes, text and JSON on a Kinect walk, the
# 5-link model, a prosthesis held, the fine control rate of a walk that
# diverges at the usual one, the stance knee held in the reference, a
# walk's strides fitted together (--walk), a
# stride that cannot be fitted said so.
# $1 = the gait binary. Skips (77) without GAIT_DATA.
set -u
GAIT="$1"
fail() { echo "FAIL: $*" >&2; exit 1; }
"$GAIT" fit --help >/dev/null || fail "--help"
"$GAIT" fit --bogus >/dev/null 2>&1; [ $? -eq 2 ] || fail "unknown option must exit 2"
"$GAIT" fit >/dev/null 2>&1; [ $? -eq 2 ] || fail "no file must exit 2"
"$GAIT" fit /nonexistent/trial.c3d >/dev/null 2>&1; [ $? -eq 4 ] || fail "missing file must exit 4"
"$GAIT" fit x.csv --model 9 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--model 9 must exit 2"
"$GAIT" fit x.csv --fine-control 0 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--fine-control 0 must exit 2"
"$GAIT" fit x.csv --control-hz 600 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--control-hz 600 must exit 2"
"$GAIT" fit x.csv --keyframes 4 >/dev/null 2>&1; [ $? -eq 2 ] || fail "--keyframes 4 must exit 2"
"$GAIT" fit x.csv --stance-knee bent >/dev/null 2>&1; [ $? -eq 2 ] || fail "--stance-knee bent must exit 2"
"$GAIT" fit x.csv --segment r,shank,1.2,0.3,0.01 --segment l,foot,0.6,0.4,0.002 >/dev/null 2>&1
[ $? -eq 2 ] || fail "segments of both sides must exit 2"
"$GAIT" fit x.csv --segment r,shank,1.2,1.3,0.01 >/dev/null 2>&1; [ $? -eq 2 ] || fail "COM 1.3 must exit 2"
if [ -z "${GAIT_DATA:-}" ] || [ ! -d "$GAIT_DATA" ]; then
    echo "SKIP: GAIT_DATA is not set"; exit 77
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
k="$GAIT_DATA/kinect-ucalgary/sub1/Run1/subject1_Seq_1_Gen_F_GeometricPositions_N.csv"
"$GAIT" fit "$k" > "$tmp/out.txt" || fail "text run"
grep -q "strides fitted" "$tmp/out.txt" || fail "no summary in the text output"
"$GAIT" fit "$k" --json --body-mass 64 > "$tmp/out.json" || fail "json run"
for key in '"model":"7-link"' '"body_mass_kg":64' '"mass_source":"given"' '"n_fitted":' \
           '"thigh_mass_log":{"value":' '"rms_by_angle_deg"' '"step_time_obs_s"'; do
    grep -q "$key" "$tmp/out.json" || fail "no $key in the JSON"
done
"$GAIT" fit "$k" --json --model 5 --segment r,shank,1.2,0.3,0.012 --segment r,foot,0.6,0.4,0.002 \
    > "$tmp/p.json" || fail "5-link run with a prosthesis"
grep -q '"model":"5-link"' "$tmp/p.json" || fail "not the 5-link model"
grep -q '"prosthesis":true' "$tmp/p.json" || fail "the prosthesis not held"
grep -q '"foot_mass_log":{"value":null' "$tmp/p.json" || fail "a 5-link fit with a foot mass"
# newwalk.c3d: every stride diverges at 50 Hz, is simulated at 250 Hz, said
"$GAIT" fit "$GAIT_DATA/c3d/newwalk.c3d" --json > "$tmp/n.json" || fail "newwalk.c3d: no stride fitted"
grep -q '"control_hz":250,' "$tmp/n.json" || fail "newwalk.c3d: not at the fine control rate"
grep -q '"flags":\["fine_control"\]' "$tmp/n.json" || fail "newwalk.c3d: the fine_control flag not said"
"$GAIT" fit "$GAIT_DATA/c3d/newwalk.c3d" | grep -q "simulated at 250 Hz" || fail "newwalk.c3d: the rate not said"
# without the fine rate every stride fails, as it did: exit 1
"$GAIT" fit "$GAIT_DATA/c3d/newwalk.c3d" --fine-control 1 > "$tmp/n1.txt" 2>&1
[ $? -eq 1 ] || fail "newwalk.c3d --fine-control 1 must exit 1"
grep -q "simulation failed" "$tmp/n1.txt" || fail "newwalk.c3d --fine-control 1: the failure not said"
grep -q '"control_hz":50,' "$tmp/out.json" || fail "the Kinect walk not at 50 Hz"
# OpenSim's subject01, a treadmill walk: its paths in the belt's frame
"$GAIT" fit "$GAIT_DATA/opensim/subject01_walk.trc" --json > "$tmp/t.json" || fail "subject01: not fitted"
grep -q '"flags":\["treadmill"\]' "$tmp/t.json" || fail "subject01: the treadmill flag not said"
grep -q '"belt_speed_m_s":1\.' "$tmp/t.json" || fail "subject01: the belt speed not said"
grep -q '"belt_speed_m_s":0,' "$tmp/out.json" || fail "the Kinect walk not over ground"
# --walk: gait-pig.c3d's two strides fitted together, the shared body said
# in text and JSON, the mass scales' sigmas below both strides' own (not
# rho's: the joint solution sits elsewhere, its residual variance too)
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --walk > "$tmp/w.txt" || fail "--walk text run"
grep -q "walk: 2 strides fitted together (2 used)" "$tmp/w.txt" || fail "--walk: no walk summary"
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --walk --json > "$tmp/w.json" || fail "--walk json run"
grep -q '"walk":{"status":"converged","n_strides":2,"n_used":2,' "$tmp/w.json" || fail "--walk: no JSON walk"
python3 - "$tmp/w.json" <<'PYEOF' || fail "--walk: the joint sigmas"
import json, sys
d = json.load(open(sys.argv[1]))
w = d["walk"]
for p in ("thigh_mass_log", "shank_mass_log", "foot_mass_log"):
    own = [s["params"][p]["sigma"] for s in d["strides"]]
    assert w["params"][p]["sigma"] < min(own), (p, w["params"][p]["sigma"], own)
assert [s["stride"] for s in w["strides"]] == [1, 2]
PYEOF
grep -q '"walk"' "$tmp/out.json" && fail "a walk without --walk"
# --keyframes 3: sub5's strides, the slowest Kinect walker's, fit under 5 deg
"$GAIT" fit "$GAIT_DATA/kinect-ucalgary/sub5/Run1/subject5_Seq_1_Gen_F_GeometricPositions_N.csv" \
    --keyframes 3 --json > "$tmp/k3.json" || fail "--keyframes 3 run"
python3 - "$tmp/k3.json" <<'PYEOF' || fail "--keyframes 3: sub5 not under 5 deg"
import json, sys
d = json.load(open(sys.argv[1]))
r = [s["rms_angle_deg"] for s in d["strides"] if s.get("rms_angle_deg") is not None]
assert r and max(r) < 5.0, r
PYEOF
# --stance-knee held: sub5's strides under 5 deg at the default keyframes,
# none at the fine control rate, the choice in the JSON (the default's is
# "ballistic")
"$GAIT" fit "$GAIT_DATA/kinect-ucalgary/sub5/Run1/subject5_Seq_1_Gen_F_GeometricPositions_N.csv" \
    --stance-knee held --json > "$tmp/kh.json" || fail "--stance-knee held run"
python3 - "$tmp/kh.json" "$tmp/out.json" <<'PYEOF' || fail "--stance-knee held: sub5"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["stance_knee"] == "held", d["stance_knee"]
assert json.load(open(sys.argv[2]))["stance_knee"] == "ballistic"
s = [x for x in d["strides"] if x.get("rms_angle_deg") is not None]
assert len(s) == 3 and max(x["rms_angle_deg"] for x in s) < 5.0, [x["rms_angle_deg"] for x in s]
assert not any("fine_control" in x["flags"] for x in s), [x["flags"] for x in s]
PYEOF
# the body mass from a subject file (a Vicon .mp) when none is given, said
# where it came from; --body-mass wins over it; a missing one exits 4
printf '$Bodymass = 82\n$Height = 1800\n' > "$tmp/subj.mp"
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --subject-file "$tmp/subj.mp" --max-strides 1 --json \
    > "$tmp/m.json" || fail "--subject-file run"
for key in '"body_mass_kg":82,' '"mass_source":"subject file"' '"subject_file":{"file":'; do
    grep -q "$key" "$tmp/m.json" || fail "--subject-file: no $key in the JSON"
done
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --subject-file "$tmp/subj.mp" --max-strides 1 \
    | grep -q "body mass 82.0 kg (subject file)" || fail "--subject-file: the mass not said"
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --subject-file "$tmp/subj.mp" --body-mass 64 --max-strides 1 \
    --json | grep -q '"body_mass_kg":64,"mass_source":"given"' || fail "--body-mass must win over the subject file"
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --json --max-strides 1 | grep -q '"subject_file":null' \
    || fail "no subject file: subject_file not null"
"$GAIT" fit "$GAIT_DATA/c3d/gait-pig.c3d" --subject-file "$tmp/none.mp" >/dev/null 2>&1
[ $? -eq 4 ] || fail "a missing subject file must exit 4"
# a file without a known marker set: no stride to fit, exit 1, said
"$GAIT" fit "$GAIT_DATA/c3d/Eb015pi.c3d" > "$tmp/s.txt" 2> "$tmp/s.err"
rc=$?
[ $rc -eq 1 ] || { cat "$tmp/s.err" >&2; fail "a file without strides must exit 1 ($rc)"; }
grep -q "marker set" "$tmp/s.err" || fail "the reason not said"
cat "$tmp/out.txt"
echo "ok"
