#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The SLURM path on a real one-node cluster (label slurm): installs slurm-wlm
# and munge when missing, starts munged, slurmctld and slurmd on localhost
# (tests/slurm/local_cluster.sh), submits a small campaign with
# `dustgrow campaign submit`, preempts it twice mid-run (`scontrol requeue`,
# then `scancel --signal=USR1 --batch`), lets the requeued job resume and
# finish, and checks that the archive is complete and its per-task results
# are bit-identical to an uninterrupted local run. Stops every daemon it
# started, by PID. When the daemons cannot start it prints SKIPPED with the
# reason on its last line and exits 77 (CTest: skipped).
#   test_slurm.sh DUSTGROW RESULT_FILE
set -uo pipefail
dustgrow=$(readlink -f "$1")
result_file=${2:-/dev/null}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/dustgrow-slurm-XXXXXX)
chmod 755 "$work" # the munge user must reach its key below
log() { echo "[slurm test] $*"; }
finish() {
    echo "$1" | tee "$result_file"
    exit "$2"
}
skip() { finish "SKIPPED: $1" 77; }
fail() {
    log "--- job log ---"; cat "$work"/*.slurm-*.log 2>/dev/null | tail -40
    log "--- slurmctld ---"; tail -15 "$work/cluster/slurmctld.log" 2>/dev/null
    finish "FAILED: $1" 1
}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    if [ "$(id -u)" -ne 0 ]; then
        skip "slurm-wlm and munge are not installed and this is not root"
    fi
    log "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-get install -y --no-install-recommends slurm-wlm munge >"$work/apt.log" 2>&1; then
        apt-get update >>"$work/apt.log" 2>&1
        apt-get install -y --no-install-recommends slurm-wlm munge >>"$work/apt.log" 2>&1 ||
            skip "cannot install slurm-wlm and munge: $(tail -1 "$work/apt.log")"
    fi
fi
if [ "$(id -u)" -ne 0 ]; then
    skip "starting slurmctld and slurmd needs root here"
fi

# shellcheck source=local_cluster.sh
source "$here/local_cluster.sh"
trap 'cluster_stop "$work/cluster"' EXIT
if ! cluster_start "$work/cluster"; then
    skip "the SLURM daemons did not start: $cluster_error"
fi
log "cluster up: $(sinfo -h -o '%N %c CPUs %t')"

cat >"$work/campaign.toml" <<'TOML'
[campaign]
name = "slurmtest"
seed = 11
[physics]
settle_time_s = 3.0e-5
relax_time_s = 1.0e-4
[grid]
method = ["collision"]
distribution = ["constant", "lognormal"]
temperature_K = [3, 1000]
n_monomers = [5]
replicas = 4
[metrics]
points_fee = 512
TOML

log "the uninterrupted reference, locally"
"$dustgrow" campaign run "$work/campaign.toml" --archive "$work/reference.h5" \
    >"$work/reference.log" 2>&1 || fail "the reference run failed: $(tail -3 "$work/reference.log")"

archive="$work/slurm.h5"
cd "$work" || exit 1
out=$("$dustgrow" campaign submit "$work/campaign.toml" --archive "$archive" --nodes 1 \
    --ntasks-per-node 4 --cpus-per-task 1 --time 00:20:00 2>&1) || fail "submit failed: $out"
log "$out"
job=$(echo "$out" | sed -n 's/.* as job \([0-9]*\).*/\1/p')
[ -n "$job" ] || fail "no job id in: $out"

done_tasks() {
    "$dustgrow" campaign status --json "$archive" 2>/dev/null |
        sed -n 's/.*"tasks_done": *\([0-9]*\).*/\1/p'
}
job_state() { scontrol show job "$job" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'; }
wait_for() { # wait_for SECONDS DESCRIPTION COMMAND...
    local seconds=$1 what=$2
    shift 2
    local i
    for i in $(seq 1 $((seconds * 4))); do
        if "$@"; then return 0; fi
        sleep 0.25
    done
    fail "timed out after $seconds s waiting for $what (job state $(job_state))"
}
running_with_progress() { # running, and more than $1 tasks done
    [ "$(job_state)" = RUNNING ] && [ "$(done_tasks)" -gt "$1" ] 2>/dev/null
}
held_for_requeue() { [ "$(job_state)" = PENDING ]; }
release() {
    # SLURM holds a requeued job (BeginTime) so that the node can finish the
    # old run first; releasing it at once races with that cleanup ("job
    # credential revoked"). Give the node a few seconds, then release it.
    sleep 5
    scontrol update JobId="$job" StartTime=now
}
total=16

wait_for 120 "the job to run and finish a task" running_with_progress 0
before=$(done_tasks)
log "preemption 1: scontrol requeue $job with $before of $total tasks done"
scontrol requeue "$job" || fail "scontrol requeue failed"
wait_for 60 "the requeued job to be pending" held_for_requeue
before=$(done_tasks)
release
wait_for 120 "the requeued job to resume and make progress" running_with_progress "$before"
before=$(done_tasks)
[ "$before" -lt "$total" ] || fail "the campaign finished before the second preemption"
log "preemption 2: scancel --signal=USR1 --batch $job with $before of $total tasks done"
scancel --signal=USR1 --batch "$job" || fail "scancel --signal failed"
wait_for 60 "the job to stop and requeue itself" held_for_requeue
release
finished() {
    case "$(job_state)" in
    FAILED | CANCELLED | NODE_FAIL | OUT_OF_MEMORY | TIMEOUT)
        fail "the job ended $(job_state) with $(done_tasks) of $total tasks done" ;;
    esac
    [ "$(done_tasks)" = "$total" ] && [ "$(job_state)" != RUNNING ]
}
wait_for 240 "the campaign to finish" finished

restarts=$(scontrol show job "$job" | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p')
log "job $job ended $(job_state) after $restarts restarts"
[ "${restarts:-0}" -ge 2 ] || fail "expected 2 restarts, SLURM counts ${restarts:-none}"
grep -q "restart 2" "$work"/slurm.h5.slurm-"$job".log || fail "the job log shows no second restart"
grep -q "campaign exit status 3" "$work"/slurm.h5.slurm-"$job".log ||
    fail "no run of the job stopped with exit status 3"
"$dustgrow" campaign status "$archive" | grep -q "SLURM jobs:" || fail "status shows no SLURM jobs"
if ! diff_out=$("$dustgrow" campaign diff "$work/reference.h5" "$archive" 2>&1); then
    fail "per-task results differ from the uninterrupted run: $diff_out"
fi
log "$diff_out"
finish "PASSED: two preemptions (requeue, USR1) resumed to $total identical tasks" 0
