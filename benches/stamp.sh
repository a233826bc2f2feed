#!/usr/bin/env bash
# Runs one bench command with what a reader needs to judge its timings: the
# UTC date, the CPU model and the load average before and after, the command
# line itself, then its stdout and stderr together. The `bench` rows of
# scripts/docs/commands.tsv capture this output into benches/raw/.
#
# A pass is quotable only on a quiet machine (issue 25): before it starts,
# the script waits (up to STAMP_WAIT_S seconds, default 300) for the 1-minute
# load to fall to 0.5 per core; if the load is still above that after the
# pass, it runs the pass once more. The last line says whether the pass
# that stands was started and ended at or below that load.
#
#   bash benches/stamp.sh COMMAND [ARGS...]
set -uo pipefail
cores=$(nproc)
limit=$(awk -v c="$cores" 'BEGIN{print 0.5 * c}')
load1() { cut -d' ' -f1 /proc/loadavg; }
above() { awk -v l="$(load1)" -v m="$limit" 'BEGIN{exit !(l > m)}'; }
quiet_wait() {
  local waited=0
  while above && [ "$waited" -lt "${STAMP_WAIT_S:-300}" ]; do sleep 5; waited=$((waited + 5)); done
  echo "waited ${waited} s for a load of at most $limit (0.5 per core)"
}
pass() {
  quiet_wait
  echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
  local started_quiet=1
  above && started_quiet=0
  echo "\$ $*"
  "$@" 2>&1
  rc=$?
  echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
  quiet=$started_quiet
  above && quiet=0
}
date -u '+measured %Y-%m-%d %H:%M UTC'
echo "cpu: $(awk -F': ' '/^model name/ {print $2; exit}' /proc/cpuinfo), $cores cores"
pass "$@"
if [ "$quiet" -eq 0 ] && [ "$rc" -eq 0 ]; then
  echo "the load was above $limit: running the pass once more"
  pass "$@"
fi
if [ "$quiet" -eq 1 ]; then
  echo "quiet pass: the load was at most $limit (0.5 per core) before and after"
else
  echo "LOADED pass: the load was above $limit (0.5 per core); its timings are not quotable"
fi
exit $rc
