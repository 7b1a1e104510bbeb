#!/usr/bin/env bash
# Two roles, one database: does another role's map change my lookup time?
# (issue 21; bench/run.sh runs it, or run it alone on a running cluster).
#
#   bench/isolation.sh [OUT.md]     libpq environment variables give the server (a superuser)
#
# alice builds map "iso" (a generated town of PPC_BENCH_ISO_PARCELS, default
# 10,000, seed 21) in her schema; her search_path is "alice, bob, public".
# bob owns schema bob (alice may use it), and one of these at a time:
#   flood    bob.flood: 20,000 large overlapping regions (_ppc_store_map)
#   srid     bob.iso_3857: the same town's coordinates in SRID 3857, built
#   samename bob.iso: a map named like hers, in the next schema of her path
#   all      the three at once
# For each repetition (PPC_BENCH_ISO_REPS, default 5) and each state in turn:
# bob's maps are made and vacuumed, alice's answers checked unchanged, then
# pgbench as alice runs ppc_postcode(random point, 'iso') (2 clients,
# PPC_BENCH_ISO_SECONDS, default 5), then bob's maps are dropped and
# ppc_vacuum_maps() runs; every state's run lies between two runs without
# bob's maps, and its change is against their mean (a shared machine's
# speed drifts by far more than 20 % within minutes). Reports the medians
# (the target: within 20 %).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-/dev/stdout}
secs=${PPC_BENCH_ISO_SECONDS:-5}
reps=${PPC_BENCH_ISO_REPS:-5}
parcels=${PPC_BENCH_ISO_PARCELS:-10000}
tmp=$(mktemp -d /tmp/ppc-iso.XXXXXX)
q() { psql -qXAt -v ON_ERROR_STOP=1 "$@"; }
as() { local r=$1; shift; PGOPTIONS="-c client_min_messages=warning" psql -qXAt -v ON_ERROR_STOP=1 -U "$r" "$@"; }
cleanup() {
  for r in bench_alice bench_bob; do
    as "$r" -c "SELECT ppc_drop_map(m.qualified_name, if_exists => true) FROM ppc.maps m WHERE m.owner = '$r'" >/dev/null 2>&1 || true
  done
  q -c "SET client_min_messages = warning; DROP OWNED BY bench_alice, bench_bob CASCADE" >/dev/null 2>&1 || true
  q -c "DROP ROLE IF EXISTS bench_alice, bench_bob" >/dev/null 2>&1 || true
  q -c "SELECT ppc_vacuum_maps()" >/dev/null 2>&1 || true
  q -c "DROP TABLE IF EXISTS iso_edges, iso_parcels, iso_edges_3857, iso_parcels_3857" >/dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT
cleanup
mkdir -p "$tmp"

"$top/build/ppc_gentown" --parcels "$parcels" --seed 21 --prefix iso | psql -qX -v ON_ERROR_STOP=1 >/dev/null
q <<'SQL'
SET client_min_messages = warning;
CREATE ROLE bench_alice LOGIN;
CREATE ROLE bench_bob LOGIN;
CREATE SCHEMA alice AUTHORIZATION bench_alice;
CREATE SCHEMA bob AUTHORIZATION bench_bob;
GRANT USAGE ON SCHEMA bob TO bench_alice;
ALTER ROLE bench_alice SET search_path = alice, bob, public;
ALTER ROLE bench_bob SET search_path = bob, public;
CREATE TABLE iso_edges_3857 AS SELECT ST_SetSRID(geom, 3857) AS geom FROM iso_edges;
CREATE TABLE iso_parcels_3857 AS SELECT parcel_id, ST_SetSRID(geom, 3857) AS geom, culture_code, postcode FROM iso_parcels;
GRANT SELECT ON iso_edges, iso_parcels TO bench_alice, bench_bob;
GRANT SELECT ON iso_edges_3857, iso_parcels_3857 TO bench_bob;
SQL
as bench_alice -c "SELECT count(*) FROM ppc_build_map('iso_edges', 'iso_parcels', 'iso')" >/dev/null
as bench_alice -c "VACUUM ANALYZE alice.iso_edges" >/dev/null 2>&1 || true
read -r xmin ymin xmax ymax < <(as bench_alice -F' ' -c "SELECT round(ST_XMin(e)), round(ST_YMin(e)), round(ST_XMax(e)), round(ST_YMax(e))
  FROM (SELECT ST_Extent(geom)::geometry e FROM ppc_map_regions('iso')) x")
cat >"$tmp/alice.sql" <<SQL
\set x random($xmin, $xmax)
\set y random($ymin, $ymax)
SELECT ppc_postcode(ST_SetSRID(ST_MakePoint(:x, :y), 28992), 'iso');
SQL
w=$((xmax - xmin)); h=$((ymax - ymin))
make_flood="SELECT _ppc_store_map('bob.flood', 28992, '', '', '{}', '{}', 1, NULL, NULL,
  ARRAY(SELECT ROW(i, 'FLOOD' || i, ARRAY['FLOOD' || i], 1, 1, 0, 1, 1, 1,
                   ST_Multi(ST_MakeEnvelope($xmin + (i * 7919) % $w * 0.5, $ymin + (i * 104729) % $h * 0.5,
                                            $xmin + (i * 7919) % $w * 0.5 + $w * 0.5, $ymin + (i * 104729) % $h * 0.5 + $h * 0.5, 28992)))::ppc.region_row
        FROM generate_series(1, 20000) i), NULL)"
make_srid="SELECT count(*) FROM ppc_build_map('iso_edges_3857', 'iso_parcels_3857', 'bob.iso_3857')"
make_same="SELECT count(*) FROM ppc_build_map('iso_edges', 'iso_parcels', 'bob.iso')"
state_up() {
  case $1 in
    none) ;;
    flood) as bench_bob -c "$make_flood" >/dev/null ;;
    srid) as bench_bob -c "$make_srid" >/dev/null ;;
    samename) as bench_bob -c "$make_same" >/dev/null ;;
    all) as bench_bob -c "$make_flood" -c "$make_srid" -c "$make_same" >/dev/null ;;
  esac
  # bob's new tables vacuumed now, not by autovacuum during the measurement
  [ "$1" = none ] || echo "SELECT format('VACUUM ANALYZE %s', c.oid::regclass) FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace
                            WHERE n.nspname = 'bob' AND c.relkind = 'r' \\gexec" | as bench_bob >/dev/null
  q -c "CHECKPOINT" >/dev/null
}
state_down() {
  [ "$1" = none ] && return 0
  as bench_bob -c "SELECT ppc_drop_map(m, if_exists => true) FROM unnest(ARRAY['bob.flood', 'bob.iso_3857', 'bob.iso']) m" >/dev/null
  q -c "SELECT ppc_vacuum_maps()" >/dev/null
}
# sanity: alice's answers are hers whichever of bob's maps exist
probe="SELECT md5(string_agg(coalesce(ppc_postcode(ST_SetSRID(ST_MakePoint($xmin + i * $w / 200.0, $ymin + i * $h / 200.0), 28992), 'iso'), '-'), ',' ORDER BY i)) FROM generate_series(1, 199) i"
base_answers=$(as bench_alice -c "$probe")
states="flood srid samename all"
declare -A res ratio
tps() { pgbench -n -U bench_alice -c 2 -j 2 -T "$secs" -f "$tmp/alice.sql" 2>/dev/null | awk '/^tps/ { printf "%.0f", $3 }'; }
# each state between two runs without bob's maps: its ratio to their mean
# cancels the drift of a shared machine
for r in $(seq 1 "$reps"); do
  prev=$(tps)
  res[none]="${res[none]:-} $prev"
  for s in $states; do
    state_up "$s"
    got=$(as bench_alice -c "$probe")
    [ "$got" = "$base_answers" ] || { echo "isolation: alice's answers changed with bob's $s map(s)" >&2; exit 1; }
    t=$(tps)
    state_down "$s"
    next=$(tps)
    res[none]="${res[none]} $next"
    res[$s]="${res[$s]:-} $t"
    ratio[$s]="${ratio[$s]:-} $(awk -v t="$t" -v a="$prev" -v b="$next" 'BEGIN { printf "%.3f", 2 * t / (a + b) }')"
    echo "isolation: rep $r, $s: $t lookups/s (without: $prev, $next)" >&2
    prev=$next
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }'; }
{
  echo
  echo "Isolation: alice's ppc_postcode(point, 'iso') on her ${parcels}-parcel map (pgbench as alice, 2 clients, ${secs} s per run; $reps repetitions, each state run between two runs without bob's maps; change = median over the repetitions of the run's lookups/s against the mean of the two runs around it) while bob has:"
  echo
  echo "| bob's maps | lookups/s (median) | runs | change (median) | changes |"
  echo "|---|---:|---|---:|---|"
  printf '| none | %s | %s | | |\n' "$(echo "${res[none]}" | median)" "$(echo "${res[none]}" | sed 's/^ //; s/ /, /g')"
  for s in $states; do
    case $s in
      flood) label="a flood map of 20,000 large overlapping regions (bob.flood)" ;;
      srid) label="the same town in SRID 3857 (bob.iso_3857)" ;;
      samename) label="a map named like hers in the next schema of her search_path (bob.iso)" ;;
      all) label="all three" ;;
    esac
    printf '| %s | %s | %s | %+.1f %% | %s |\n' "$label" "$(echo "${res[$s]}" | median)" "$(echo "${res[$s]}" | sed 's/^ //; s/ /, /g')" \
      "$(echo "${ratio[$s]}" | median | awk '{ print ($1 - 1) * 100 }')" \
      "$(for x in ${ratio[$s]}; do awk -v x="$x" 'BEGIN { printf "%+.1f %%\n", (x - 1) * 100 }'; done | paste -sd, | sed 's/,/, /g')"
  done
} >>"$out"
