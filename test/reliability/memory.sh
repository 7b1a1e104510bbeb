#!/usr/bin/env bash
# Memory flatness (`make test` runs it):
#
#   test/reliability/memory.sh DATABASE [CALLS]
#
# In one backend, CALLS (default 1,000) consecutive ppc_build_map calls on a
# small generated town (100 parcels), each its own transaction, then CALLS
# ppc_skeletonize calls, after a warm-up of 50 calls each. Prints the
# backend's resident memory (VmRSS and RssAnon, from /proc, read with
# pg_read_file, so the role must be superuser) before and after, and fails
# when the private memory (RssAnon) grew by more than 1 MB per 1,000 calls
# (VmRSS also counts the shared buffers the backend touched, which grow as
# the stored map tables are rewritten: not a leak). Each build makes the
# map's four tables anew and retires the old ones: it also fails when the
# retired tables pile up instead of being dropped by the next build.
# Creating and dropping tables grows PostgreSQL's own catalog caches
# (CacheMemoryContext: about 2-4 kB per build here, and as much for the
# same CREATE/INDEX/ANALYZE/DROP of four tables in plain SQL, which ppc does
# not allocate in): that growth is printed and left out of the limit, which
# applies to the rest of RssAnon (ppc's contexts, CGAL, GMP).
# libpq environment variables give the server.
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
db=${1:?usage: memory.sh DATABASE [CALLS]}
calls=${2:-1000}
tmp=$(mktemp -d /tmp/ppc-memory.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

"$top/build/ppc_gentown" --parcels 100 --seed 3 --prefix mem | psql -qX -v ON_ERROR_STOP=1 -d "$db" >/dev/null 2>&1 ||
  { echo "not ok 1 - generating the town"; exit 1; }

rss="SELECT 'rss ' || (regexp_match(s, 'VmRSS:\s+(\d+)'))[1] || ' ' || (regexp_match(s, 'RssAnon:\s+(\d+)'))[1] || ' '
              || (SELECT sum(total_bytes)::bigint / 1024 FROM pg_backend_memory_contexts WHERE name = 'CacheMemoryContext')
       FROM pg_read_file('/proc/self/status') AS s;"
build="SELECT count(*) FROM ppc_build_map('mem_edges', 'mem_parcels', 'mem');"
skel="SELECT count(*) FROM ppc_skeletonize('mem_edges', 'mem_parcels');"
{
  echo "SET ppc.report_timings = off; SET client_min_messages = warning;"
  for _ in $(seq 50); do echo "$build"; echo "$skel"; done
  echo "$rss"
  for _ in $(seq "$calls"); do echo "$build"; done
  echo "$rss"
  echo "SELECT 'tables ' || count(*) FROM pg_class WHERE relname ~ '^mem_ppc[0-9]+_' AND relkind = 'r';"
  for _ in $(seq "$calls"); do echo "$skel"; done
  echo "$rss"
  echo "SELECT ppc_drop_map('mem');"
  echo "SELECT ppc_vacuum_maps();"
} >"$tmp/script.sql"
t0=$(date +%s)
if ! psql -qXAt -v ON_ERROR_STOP=1 -d "$db" -f "$tmp/script.sql" >"$tmp/out" 2>"$tmp/err"; then
  echo "not ok 1 - $calls calls"; cat "$tmp/err"; exit 1
fi
secs=$(($(date +%s) - t0))
mapfile -t r < <(grep '^rss ' "$tmp/out")
read -r _ rss0 anon0 cache0 <<<"${r[0]}"
read -r _ rss1 anon1 cache1 <<<"${r[1]}"
read -r _ rss2 anon2 cache2 <<<"${r[2]}"
bad=0
check() { # label anon_before anon_after rss_before rss_after cache_before cache_after
  local growth=$(($3 - $2)) cache=$(($7 - $6))
  local per=$(( (growth - cache) * 1000 / calls ))
  local what="RssAnon $2 -> $3 kB (${growth} kB; of it PostgreSQL's catalog caches ${cache} kB; the rest ${per} kB per 1,000 calls"
  if [ "$per" -le 1024 ]; then
    echo "ok - $calls x $1: $what); VmRSS $4 -> $5 kB"
  else
    bad=1
    echo "not ok - $calls x $1: $what, limit 1024); VmRSS $4 -> $5 kB"
  fi
}
check ppc_build_map "$anon0" "$anon1" "$rss0" "$rss1" "$cache0" "$cache1"
# the live map's four tables and at most the four the last build retired
tables=$(grep '^tables ' "$tmp/out" | cut -d' ' -f2)
if [ -n "$tables" ] && [ "$tables" -le 8 ]; then
  echo "ok - after $calls x ppc_build_map: $tables tables of map \"mem\" (the retired ones are dropped by the next build)"
else
  bad=1
  echo "not ok - after $calls x ppc_build_map: ${tables:-?} tables of map \"mem\" (at most 8: the retired ones pile up)"
fi
check ppc_skeletonize "$anon1" "$anon2" "$rss1" "$rss2" "$cache1" "$cache2"
echo "memory: $((2 * calls + 100)) calls in ${secs} s"
[ "$bad" -eq 0 ]
