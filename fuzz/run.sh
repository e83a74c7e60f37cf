#!/bin/sh
# Runs every libFuzzer target for SECONDS each (`make fuzz`): corpora made by
# make-corpus.sh in BUILD/corpus (grown by the runs), findings (crash-*,
# leak-*, timeout-*, oom-*) in BUILD/findings. Fails when any target found
# something.
#   fuzz/run.sh BUILD SHARED SECONDS [TARGET...]
# FUZZ_TIMEOUT (default 10) is libFuzzer's -timeout, in wall seconds: raise it
# for long runs niced on a busy machine, where a starved process can take 10 s
# of wall time over an input that needs 0.2 s of CPU. FUZZ_SEED (default 0:
# random) is libFuzzer's -seed: CI fixes it, so that a landing is not failed
# by the luck of one run's mutations (the long runs keep random seeds).
set -u
build=$1
shared=$2
seconds=$3
shift 3
targets=${*:-"gltf glb obj datauri image envmap bake"}
here=$(dirname "$0")
mkdir -p "$build/corpus" "$build/findings"
sh "$here/make-corpus.sh" "$shared" "$build/corpus" || exit 1
failed=""
for t in $targets; do
    echo "== fuzz_$t for ${seconds}s"
    # -rss_limit_mb: the hardening promise is well under 4 GiB; -timeout: 10 s an input
    LSAN_OPTIONS="suppressions=$here/lsan.supp" "$build/fuzz/fuzz_$t" "$build/corpus/$t" -max_total_time="$seconds" -seed="${FUZZ_SEED:-0}" -rss_limit_mb=4096 -malloc_limit_mb=2048 \
        -timeout="${FUZZ_TIMEOUT:-10}" -max_len=262144 -print_final_stats=1 -artifact_prefix="$build/findings/$t-" \
        >"$build/findings/$t.log" 2>&1
    rc=$?
    tail -n 12 "$build/findings/$t.log" | grep -E '^(#|stat::|==|SUMMARY|Done)' | tail -n 4
    [ $rc -eq 0 ] || failed="$failed $t"
done
if [ -n "$failed" ]; then
    echo "fuzz: findings in:$failed (see $build/findings)"
    exit 1
fi
echo "fuzz: no findings"
