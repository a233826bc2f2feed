#!/usr/bin/env bash
# Runs one bench command with what a reader needs to judge its timings: the
# UTC date, the CPU model and the load average before and after, the command
# line itself, then its stdout and stderr together. The `bench` rows of
# scripts/docs/commands.tsv capture this output into benches/raw/.
#
#   bash benches/stamp.sh COMMAND [ARGS...]
set -uo pipefail
date -u '+measured %Y-%m-%d %H:%M UTC'
echo "cpu: $(awk -F': ' '/^model name/ {print $2; exit}' /proc/cpuinfo), $(nproc) cores"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "\$ $*"
"$@" 2>&1
rc=$?
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
exit $rc
