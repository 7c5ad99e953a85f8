#!/usr/bin/env bash
# End-to-end test of the Slurm scale-out (issue 7, "Scale-out on Slurm") on a
# one-node cluster started on this machine:
#
#   1. installs Debian's slurm-wlm and munge if missing (quiet apt-get);
#   2. starts munged, slurmctld and slurmd with a private configuration, sockets,
#      state, spool and logs in a temporary directory, and waits for the node;
#   3. checks the cluster with a plain job array plus a dependent job;
#   4. has `sensor-search slurm` write a 4-shard ranking of a small network,
#      submits it with the generated submit.sh (array + afterok merge), waits;
#   5. runs the same ranking locally in one process and compares the merged
#      result.json with the local one byte for byte, the "timing" field aside
#      (and result.csv, unless it carries timing);
#   6. prints PASS or FAIL and, whatever happens, stops the daemons it started
#      (by pid), removes the munge key if it created it, and deletes the
#      temporary directory (SMOKE_KEEP=1 keeps it).
#
# Needs root. The binary is $SENSOR_SEARCH, else target/release/sensor-search
# (built with `cargo build --release -p netobs-cli` when missing or older than
# the sources; about 3.5 minutes from scratch on 2 cores).
# Run: bash tests/slurm/smoke.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD

T0=$(date +%s)
TIMEOUT=${SMOKE_TIMEOUT:-240} # seconds to wait for each batch of jobs
SHARDS=4
RANK_ARGS=(--graph chain6 --k 2 --runs 4 --particles 100 --horizon 20)

log() { echo "[smoke +$(($(date +%s) - T0))s] $*"; }

TMP=""
PIDS=()      # daemons we started, in start order
PIDNAMES=()
CREATED_KEY=""
POLICY_RC=""
FAILED=1

show_logs() {
  [ -n "$TMP" ] && [ -d "$TMP/log" ] || return 0
  local d f
  for d in slurmctld slurmd munged; do
    f=$TMP/log/$d.log
    [ "$d" = munged ] && f=$TMP/munge/munged.log
    [ -s "$f" ] || f=$TMP/log/$d.out # stderr, where a daemon that died early wrote
    [ -s "$f" ] || continue
    echo "---- last lines of ${f#"$TMP"/} ----"
    tail -n 15 "$f"
  done
}

fail() {
  echo "FAIL: $*"
  show_logs
  exit 1
}

cleanup() {
  local rc=$? i pid
  set +e
  trap - EXIT
  # Finish the cleanup even if our output has gone (reader closed, terminal hung up).
  trap '' PIPE HUP INT TERM
  if [ -n "$POLICY_RC" ]; then rm -f "$POLICY_RC"; fi
  # Cancel whatever is still queued or running, while slurmctld is alive.
  if [ ${#PIDS[@]} -gt 0 ] && command -v scancel >/dev/null && [ -n "${SLURM_CONF:-}" ]; then
    local ids
    ids=$(timeout 10 squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ')
    if [ -n "${ids// /}" ]; then
      log "cancelling jobs still in the queue: $ids"
      # shellcheck disable=SC2086
      timeout 10 scancel $ids 2>/dev/null
      for _ in $(seq 1 20); do
        [ -z "$(timeout 5 squeue -h 2>/dev/null)" ] && break
        sleep 0.5
      done
    fi
  fi
  # Stop the daemons in reverse start order: slurmd, slurmctld, munged.
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
    pid=${PIDS[i]}
    kill -0 "$pid" 2>/dev/null || continue
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 1 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.2
    done
    if kill -0 "$pid" 2>/dev/null; then
      echo "${PIDNAMES[i]} (pid $pid) ignored SIGTERM; sending SIGKILL"
      kill -KILL "$pid" 2>/dev/null
    fi
    wait "$pid" 2>/dev/null
    log "stopped ${PIDNAMES[i]} (pid $pid)"
  done
  if [ -n "$CREATED_KEY" ]; then rm -f "$CREATED_KEY"; fi
  if [ -n "$TMP" ] && [ -d "$TMP" ]; then
    if [ "${SMOKE_KEEP:-0}" = 1 ]; then
      log "kept $TMP"
    else
      rm -rf "$TMP"
    fi
  fi
  if [ "$rc" -eq 0 ] && [ "$FAILED" -eq 0 ]; then
    echo "PASS: slurm smoke test ($(($(date +%s) - T0)) s)"
  else
    [ "$rc" -eq 0 ] && rc=1
    echo "FAIL: slurm smoke test (exit $rc, $(($(date +%s) - T0)) s)"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 129' HUP
trap 'exit 130' INT
trap 'exit 141' PIPE
trap 'exit 143' TERM

[ "$(id -u)" -eq 0 ] || fail "must run as root (installs packages, starts munged/slurmctld/slurmd)"
# Everything below (cargo's rustc probes, the daemons) reads /dev/null; a
# regular file there (left by a rename onto it) feeds them stale bytes.
[ -c /dev/null ] || fail "/dev/null is not a character device (restore: mknod -m 666 /dev/null.new c 1 3 && mv -f /dev/null.new /dev/null)"

# ---------------------------------------------------------------- packages
need=()
command -v munged >/dev/null || need+=(munge)
for c in slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$c" >/dev/null || { need+=(slurm-wlm); break; }
done
command -v python3 >/dev/null || need+=(python3)
if [ ${#need[@]} -gt 0 ]; then
  log "installing ${need[*]} (apt-get)"
  # Packages must not start their services; we start our own daemons below.
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    POLICY_RC=/usr/sbin/policy-rc.d
    printf '#!/bin/sh\nexit 101\n' >"$POLICY_RC"
    chmod 755 "$POLICY_RC"
  fi
  aptlog=$(mktemp /tmp/smoke-apt.XXXXXX)
  if ! { DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"; } >"$aptlog" 2>&1; then
    tail -n 30 "$aptlog"
    rm -f "$aptlog"
    fail "apt-get install ${need[*]} failed"
  fi
  rm -f "$aptlog"
  if [ -n "$POLICY_RC" ]; then rm -f "$POLICY_RC"; POLICY_RC=""; fi
fi
log "$(slurmctld -V), $(munged -V 2>&1 | awk '{print $1; exit}')"

# ------------------------------------------------------------------ binary
if [ -n "${SENSOR_SEARCH:-}" ]; then
  BIN=$SENSOR_SEARCH
  [ -x "$BIN" ] || fail "SENSOR_SEARCH=$BIN is not an executable"
else
  BIN=$ROOT/target/release/sensor-search
  if [ ! -x "$BIN" ] ||
    [ -n "$(find crates Cargo.toml Cargo.lock -newer "$BIN" \( -name '*.rs' -o -name 'Cargo.*' \) -print -quit)" ]; then
    log "building $BIN (missing or older than the sources): cargo build --release -p netobs-cli"
    cargo build --release -p netobs-cli --quiet || fail "cargo build failed"
  fi
fi
BIN=$(cd "$(dirname "$BIN")" && pwd)/$(basename "$BIN")
"$BIN" slurm --help >/dev/null 2>&1 || fail "$BIN has no 'slurm' subcommand"
"$BIN" merge --help >/dev/null 2>&1 || fail "$BIN has no 'merge' subcommand"
"$BIN" rank --help 2>/dev/null | grep -q -- '--shard' || fail "$BIN rank has no --shard option"
log "binary: $BIN"

# ------------------------------------------------------------------- setup
TMP=$(mktemp -d /tmp/slurm-smoke.XXXXXX)
chmod 755 "$TMP"
mkdir -p "$TMP"/{etc,state,spool,run,log,munge}
HOST=$(hostname -s)

# munge: the system key (created if missing), a private socket.
KEY=/etc/munge/munge.key
if [ ! -s "$KEY" ]; then
  log "creating munge key $KEY"
  mkdir -p /etc/munge
  if command -v mungekey >/dev/null; then
    mungekey --create --keyfile="$KEY" >/dev/null
  else
    dd if=/dev/urandom of="$KEY" bs=1 count=1024 status=none
  fi
  CREATED_KEY=$KEY
fi
chown munge:munge "$KEY"
chmod 400 "$KEY"
chown munge:munge "$TMP/munge"
chmod 755 "$TMP/munge"
SOCK=$TMP/munge/munge.socket.2
setpriv --reuid=munge --regid=munge --clear-groups \
  munged --foreground --socket="$SOCK" --key-file="$KEY" \
  --pid-file="$TMP/munge/munged.pid" --seed-file="$TMP/munge/munged.seed" \
  --log-file="$TMP/munge/munged.log" >"$TMP/log/munged.out" 2>&1 &
PIDS+=($!)
PIDNAMES+=(munged)
for _ in $(seq 1 50); do [ -S "$SOCK" ] && break; sleep 0.1; done
[ -S "$SOCK" ] || fail "munged did not create $SOCK"
log "munged running (pid ${PIDS[0]})"

# Slurm: one node with the machine's 2 CPUs, one default partition, no accounting.
export SLURM_CONF=$TMP/etc/slurm.conf
if getent hosts "$HOST" >/dev/null; then CTLD=$HOST NODEADDR=""; else CTLD="$HOST(127.0.0.1)" NODEADDR=" NodeAddr=127.0.0.1"; fi
cat >"$SLURM_CONF" <<EOF
ClusterName=netobs-smoke
SlurmctldHost=$CTLD
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/run/slurmctld.pid
SlurmdPidFile=$TMP/run/slurmd.pid
SlurmctldLogFile=$TMP/log/slurmctld.log
SlurmdLogFile=$TMP/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ReturnToService=2
MinJobAge=600
DependencyParameters=kill_invalid_depend
InactiveLimit=0
KillWait=5
NodeName=$HOST${NODEADDR} CPUs=2 RealMemory=1000 State=UNKNOWN
PartitionName=smoke Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -i -f "$SLURM_CONF" >"$TMP/log/slurmctld.out" 2>&1 &
PIDS+=($!)
PIDNAMES+=(slurmctld)
slurmd -D -f "$SLURM_CONF" >"$TMP/log/slurmd.out" 2>&1 &
PIDS+=($!)
PIDNAMES+=(slurmd)
log "slurmctld (pid ${PIDS[1]}) and slurmd (pid ${PIDS[2]}) started; waiting for node $HOST"
state=""
for _ in $(seq 1 120); do
  for i in 1 2; do
    kill -0 "${PIDS[i]}" 2>/dev/null || fail "${PIDNAMES[i]} exited"
  done
  state=$(sinfo -h -n "$HOST" -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || fail "node $HOST is '${state:-unknown}' after 60 s, not idle"
log "node $HOST idle: $(sinfo -h -o '%P %a %D %t %c CPUs' | tr -s ' ')"

# One line per job record: JobId, array job_task (or -), name, state, exit code.
job_table() {
  scontrol -o show job 2>/dev/null | awk '{
    delete f
    for (i = 1; i <= NF; i++) { p = index($i, "="); if (p) f[substr($i, 1, p - 1)] = substr($i, p + 1) }
    task = ("ArrayTaskId" in f) ? f["ArrayJobId"] "_" f["ArrayTaskId"] : "-"
    print f["JobId"], task, f["JobName"], f["JobState"], f["ExitCode"], f["StdOut"], f["StdErr"]
  }' | sort -n
}

# Waits (at most $TIMEOUT s) until the queue is empty, then requires the job
# records not listed in $3 to be $2 in number and all COMPLETED with exit code 0.
# Finished jobs stay visible for MinJobAge, so no accounting is needed.
wait_jobs() {
  local what=$1 expect=$2 skip=" $3 " deadline=$(($(date +%s) + TIMEOUT)) q jobs f
  while :; do
    q=$(squeue -h -o '%i %j %T %r' 2>/dev/null) || fail "$what: squeue failed"
    [ -z "$q" ] && break
    if [ "$(date +%s)" -ge "$deadline" ]; then
      echo "$q" | sed 's/^/    queued: /'
      fail "$what: jobs still queued after $TIMEOUT s"
    fi
    sleep 1
  done
  jobs=$(job_table | awk -v skip="$skip" 'index(skip, " " $1 " ") == 0')
  echo "$jobs" | awk '{ printf "    job %-4s %-6s %-14s %-10s exit %s\n", $1, $2, $3, $4, $5 }'
  if [ "$(echo "$jobs" | grep -c .)" -ne "$expect" ] ||
    [ -n "$(echo "$jobs" | awk '$4 != "COMPLETED" || $5 != "0:0"')" ]; then
    # The output of every job that did not complete (cancelled ones never ran).
    echo "$jobs" | awk '$4 != "COMPLETED" || $5 != "0:0" { print $6; if ($7 != $6) print $7 }' |
      while IFS= read -r f; do
        [ -s "$f" ] && { echo "---- output ${f#"$TMP"/} ----"; tail -n 20 "$f"; }
      done
    fail "$what: expected $expect jobs, all COMPLETED with exit code 0"
  fi
}

# ------------------------------------------------- cluster self-check
# A plain array and a dependent job, so a broken cluster is told apart from a
# broken sensor-search.
mkdir -p "$TMP/check"
# shellcheck disable=SC2016 # expanded by the job
aid=$(sbatch --parsable --array=1-$SHARDS -o "$TMP/check/%a.out" -D "$TMP/check" \
  --wrap 'echo "task $SLURM_ARRAY_TASK_ID on $(hostname -s)"') || fail "sbatch (array) failed"
did=$(sbatch --parsable --dependency=afterok:"$aid" -o "$TMP/check/dep.out" -D "$TMP/check" \
  --wrap "cat $TMP/check/[0-9]*.out") || fail "sbatch (dependent) failed"
log "cluster check: array job $aid (tasks 1-$SHARDS), dependent job $did (afterok:$aid)"
wait_jobs "cluster check" $((SHARDS + 1)) ""
[ "$(grep -c '^task [0-9]* on ' "$TMP/check/dep.out")" -eq "$SHARDS" ] ||
  { cat "$TMP/check/dep.out"; fail "dependent job did not see the $SHARDS array outputs"; }
log "cluster check passed"
# The check's job records stay visible (MinJobAge); the netobs wait skips them.
CHECK_IDS=$(job_table | awk '{print $1}' | tr '\n' ' ')

# ------------------------------------------------------ netobs on Slurm
JOB=$TMP/job
log "sensor-search slurm --shards $SHARDS --dir $JOB -- ${RANK_ARGS[*]}"
"$BIN" slurm --shards "$SHARDS" --dir "$JOB" --partition smoke --time 00:05:00 \
  --cpus-per-task 1 --binary "$BIN" -- "${RANK_ARGS[@]}" ||
  fail "sensor-search slurm failed"
for f in shards.sbatch merge.sbatch submit.sh; do
  [ -s "$JOB/$f" ] || fail "sensor-search slurm did not write $JOB/$f"
  echo "---- ${JOB#"$TMP"/}/$f ----"
  cat "$JOB/$f"
done
echo "----"
# Run submit.sh as its #! line says (it need not be executable).
read -r -a interp < <(sed -n '1s/^#![[:space:]]*//p' "$JOB/submit.sh")
[ ${#interp[@]} -gt 0 ] || interp=(sh)
log "submitting: ${interp[*]} $JOB/submit.sh"
if ! (cd "$JOB" && "${interp[@]}" ./submit.sh) >"$TMP/log/submit.out" 2>&1; then
  cat "$TMP/log/submit.out"
  fail "submit.sh failed"
fi
sed 's/^/    submit.sh: /' "$TMP/log/submit.out"
wait_jobs "netobs" $((SHARDS + 1)) "$CHECK_IDS"
log "all $SHARDS shards and the merge completed"

# Where the merge wrote: the --out of the merge command in merge.sbatch
# (relative to the job directory, which submit.sh submits from), else the one
# directory under the job directory, shards aside, that holds a result.json.
MERGED=$(grep -E -- "merge" "$JOB/merge.sbatch" | grep -oE -- "--out[= ]+['\"]?[^ '\"]+" | head -n 1 |
  sed -E "s/^--out[= ]+['\"]?//") || true
case "$MERGED" in
  /*) ;;
  "" | *'$'*) MERGED="" ;;
  *) MERGED=$JOB/$MERGED ;;
esac
if [ ! -s "$MERGED/result.json" ]; then
  MERGED=$(find "$JOB" -name result.json -not -path '*/shard-*' -printf '%h\n')
  [ "$(echo "$MERGED" | grep -c .)" -eq 1 ] ||
    fail "cannot tell where the merge wrote result.json (found: ${MERGED:-nothing})"
fi
log "merged result: $MERGED"

# -------------------------------------------------------- local, compare
LOCAL=$TMP/local
"$BIN" rank "${RANK_ARGS[@]}" --fixed-runs --quiet --out "$LOCAL" >/dev/null ||
  fail "local sensor-search rank failed"
log "local run: $LOCAL"

python3 - "$MERGED/result.json" "$LOCAL/result.json" <<'PY' || fail "merged result.json differs from the local run"
import difflib, json, sys

def strip_timing(path):
    text = open(path, encoding="utf-8").read()
    data = json.loads(text)
    if not isinstance(data, dict) or "timing" not in data:
        sys.exit(f"{path}: no top-level timing field")
    lines = text.split("\n")
    # Pretty-printed JSON: top-level keys are the lines indented by exactly two
    # spaces; drop the timing entry's lines up to the next top-level key or "}".
    starts = [i for i, l in enumerate(lines) if l.startswith('  "timing":')]
    if len(starts) == 1:
        i = starts[0]
        j = i + 1
        while j < len(lines) and not (lines[j].startswith('  "') or lines[j] == "}"):
            j += 1
        if lines[j] == "}":  # timing was the last entry: drop the comma before it
            lines[i - 1] = lines[i - 1].rstrip(",")
        out = "\n".join(lines[:i] + lines[j:])
        rest = json.loads(out)
        del data["timing"]
        if rest != data:
            sys.exit(f"{path}: could not cut the timing field out of the text")
        return out
    del data["timing"]  # not pretty-printed: compare a canonical re-serialisation
    return json.dumps(data, indent=2, ensure_ascii=False)

merged, local = (strip_timing(p) for p in sys.argv[1:3])
if merged == local:
    print(f"result.json identical apart from timing ({len(local.encode())} bytes compared)")
    sys.exit(0)
print("result.json differs (merged vs local, timing removed):")
for line in list(difflib.unified_diff(local.split("\n"), merged.split("\n"),
                                      "local/result.json", "merged/result.json", lineterm=""))[:60]:
    print(line)
sys.exit(1)
PY
log "result.json: merged == local (timing aside)"

# The work really was split: every shard ranked a non-empty slice, the slices
# are disjoint and together they are the local run's candidate list.
python3 - "$LOCAL/result.json" "$JOB"/shard-*/result.json <<'PY' || fail "the shards did not split the candidate list"
import json, sys

def sets(path):
    return [(tuple(s["sensors"]), tuple(s.get("variables", []))) for s in json.load(open(path))["sets"]]

local, shards = sets(sys.argv[1]), [sets(p) for p in sys.argv[2:]]
seen = [s for shard in shards for s in shard]
print(f"shards: {len(shards)} slices of {[len(s) for s in shards]} sets; local run: {len(local)} sets")
if len(shards) < 2 or any(not s for s in shards):
    sys.exit("a shard ranked no set")
if len(seen) != len(set(seen)):
    sys.exit("a set was ranked by two shards")
if set(seen) != set(local):
    sys.exit("the shards' sets are not the local run's sets")
PY
[ "$(find "$JOB" -maxdepth 2 -path '*/shard-*/result.json' | wc -l)" -eq "$SHARDS" ] ||
  fail "expected $SHARDS shard result.json files"

if [ -f "$LOCAL/result.csv" ]; then
  if head -n 1 "$LOCAL/result.csv" | grep -qiE 'timing|wall|seconds'; then
    log "result.csv carries timing; not compared"
  else
    [ -f "$MERGED/result.csv" ] || fail "merged result.csv is missing"
    cmp "$MERGED/result.csv" "$LOCAL/result.csv" ||
      { diff "$LOCAL/result.csv" "$MERGED/result.csv" | head -n 20; fail "merged result.csv differs from the local run"; }
    log "result.csv: merged == local, byte for byte ($(wc -c <"$LOCAL/result.csv") bytes)"
  fi
fi

FAILED=0
