#!/usr/bin/env bash
# The true floor's cost (issue 25): `vdbench run` of scenarios/straight.toml
# with its 60 s of forcing cut into 1, 10,000 and 100,000 equal segments,
# and the same straight line run for 25,000 s, each with and without the
# floor (`--no-floor`): wall time, CPU time (user + system: the floor runs
# on its own thread beside the run, so on a busy machine the wall time
# hides less of it) and peak memory (GNU time), the fastest of 3. Writes
# the scenarios into a temp dir.
#
#   bash benches/floor/scaling.sh [VDBENCH_BIN]
set -euo pipefail
V=${1:-target/release/vdbench}
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
python3 - "$D" <<'PY'
import sys
base = open("scenarios/straight.toml").read()
i = base.index("\n[[forcing]]\n") + 1
j = base.index("\n[initial]") + 1
for n in (1, 10000, 100000):
    seg = "".join(f"[[forcing]]\nt_start_s = {60.0 * k / n!r}\nt_end_s = {60.0 * (k + 1) / n!r}\nfx_n = 20.0\n"
                  for k in range(n))
    open(f"{sys.argv[1]}/segments_{n}.toml", "w").write(base[:i] + seg + "\n" + base[j:])
long = base.replace("duration_s = 60.0", "duration_s = 25000.0").replace("t_end_s = 60.0", "t_end_s = 25000.0")
open(f"{sys.argv[1]}/long_25000s.toml", "w").write(long)
PY
best() { # prints "wall_s max_rss_kib cpu_s" of the fastest of 3
  local b="" m="" c=""
  for _ in 1 2 3; do
    /usr/bin/time -f "%e %M %U %S" -o "$D/t" "$@" > /dev/null
    read -r w r u s < "$D/t"
    if [ -z "$b" ] || awk "BEGIN{exit !($w < $b)}"; then b=$w; m=$r; c=$(awk "BEGIN{printf \"%.2f\", $u + $s}"); fi
  done
  echo "$b $m $c"
}
declare -A WALL CPU
printf '%-22s %-10s %10s %10s %14s\n' scenario floor wall_s cpu_s max_rss_MiB
for s in segments_1 segments_10000 segments_100000 long_25000s; do
  for f in with without; do
    extra=(); [ "$f" = without ] && extra=(--no-floor)
    read -r w r c < <(best "$V" run "$D/$s.toml" "${extra[@]}" --out "$D/out")
    WALL[$s.$f]=$w
    CPU[$s.$f]=$c
    printf '%-22s %-10s %10s %10s %14.1f\n' "$s" "$f" "$w" "$c" "$(awk "BEGIN{print $r/1024}")"
  done
  read -r w r c < <(best "$V" check "$D/$s.toml")
  printf '%-22s %-10s %10s %10s %14.1f\n' "$s" "check" "$w" "$c" "$(awk "BEGIN{print $r/1024}")"
done
ratio() { awk "BEGIN{printf \"%.2f\", $1 / $2}"; }
echo "targets (issue 25):"
for n in 10000 100000; do
  echo "  $n segments with the floor / one segment with the floor: $(ratio "${WALL[segments_$n.with]}" "${WALL[segments_1.with]}")x (target <= 2x)"
  echo "  $n segments: the floor's own share, with / without: $(ratio "${WALL[segments_$n.with]}" "${WALL[segments_$n.without]}")x"
done
echo "  25,000 s with the floor / without: $(ratio "${WALL[long_25000s.with]}" "${WALL[long_25000s.without]}")x (target <= 1.3x)"
echo "  25,000 s with the floor / without, CPU time: $(ratio "${CPU[long_25000s.with]}" "${CPU[long_25000s.without]}")x"
