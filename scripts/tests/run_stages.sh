#!/bin/sh
# Runs the extra test stages of scripts/test.sh: every DIR/*.sh in name order, with
# ARMENV_BUILD_DIR passed on, and prints test.sh's summary line.
#
#   run_stages.sh DIR
#
# A stage's exit code says what happened: 0 passed; 77 skipped (automake's convention: it could
# not run here, e.g. no network namespaces), with the reason written to $ARMENV_STAGE_SKIP_FILE
# (it prints it too); anything else failed, which stops the run (exit 1). Every stage must stop
# what it started: each runs with a token of its own in its environment (ARMENV_STAGE_TOKEN),
# which every process it starts inherits, and a process still carrying it after the stage ended
# (an orphaned server, also one in a network namespace that is gone) is killed and fails the run.
# The last line is "test.sh: all tests passed", or "test.sh: all tests passed (skipped: NAME:
# REASON; ...)" when stages skipped; under CI (ARMENV_CI=1), where every stage can run, a skip
# fails the run instead.
set -eu
DIR="$1"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
skipped=""

# (token) => the pids of the processes whose environment holds it, one a line
holders() {
  for env in /proc/[0-9]*/environ; do
    if grep -qaF "ARMENV_STAGE_TOKEN=$1" "$env" 2>/dev/null; then
      pid="${env#/proc/}"
      echo "${pid%/environ}"
    fi
  done
}

for stage in "$DIR"/*.sh; do
  [ -f "$stage" ] || continue
  name="$(basename "$stage" .sh)"
  echo "== $name.sh"
  token="$name-$$-$(od -An -N8 -tx8 /dev/urandom | tr -d ' ')"
  rm -f "$TMP/skip"
  rc=0
  ARMENV_STAGE_TOKEN="$token" ARMENV_STAGE_SKIP_FILE="$TMP/skip" sh "$stage" || rc=$?
  # what the stage left running: kill it (the processes are this run's own) and fail
  left="$(holders "$token")"
  if [ -n "$left" ]; then
    what=""
    for pid in $left; do
      cmd="$(tr '\0' ' ' < "/proc/$pid/cmdline" 2>/dev/null | cut -c1-200)" || cmd=""
      what="$what${what:+, }$pid ${cmd% }"
      kill -KILL "$pid" 2>/dev/null || true
    done
    echo "test.sh: $name left processes running ($what); killed them: a stage must stop what it started"
    exit 1
  fi
  if [ "$rc" = 77 ]; then
    reason="no reason given"
    [ -s "$TMP/skip" ] && reason="$(head -1 "$TMP/skip")"
    skipped="$skipped${skipped:+; }$name: $reason"
  elif [ "$rc" != 0 ]; then
    echo "test.sh: $name FAILED (exit $rc)"
    exit 1
  fi
done
if [ -z "$skipped" ]; then
  echo "test.sh: all tests passed"
elif [ "${ARMENV_CI:-0}" = 1 ]; then
  echo "test.sh: FAILED: stages skipped under CI, where every stage must run (skipped: $skipped)"
  exit 1
else
  echo "test.sh: all tests passed (skipped: $skipped)"
fi
