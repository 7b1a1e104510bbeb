#!/usr/bin/env bash
# The scale bench (`make bench-scale`; issue 17, docs/partitioned.md),
# never run as a test. For each size of PPC_SCALE_SIZES (default "100000
# 1000000") a generated town (build/ppc_gentown, seed 17) in 16 irregular
# partitions (nearest of 16 seed points) is built
#   serial       ppc_build_map
#   1 worker     ppc_partition_map
#   2 workers    ppc_partition_map(workers => 2) (dblink)
#   2 nodes      ppc_partition_map(cluster => ...) (PL/Proxy; two more
#                throwaway instances as data nodes, each with the whole town)
# on throwaway clusters, one run after the other: wall time, the peak
# private memory (RssAnon) of every backend taking part, and whether the
# stored map equals the serial map's (the regions returned, and every
# stored face, edge and anomaly, byte for byte). Every build stores its map.
# Then the growth exponent between the two sizes and the extrapolation to
# 8.4 million parcels. PPC_SCALE_NODES=0 skips the PL/Proxy run.
# Writes bench/scale-results.md and prints it.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
sizes=${PPC_SCALE_SIZES:-"100000 1000000"}
nodes=${PPC_SCALE_NODES:-1}
base=$(mktemp -d /tmp/ppc-scale.XXXXXX)
chmod 755 "$base"
cleanup() { for x in c n0 n1; do scripts/pgtmp.sh stop "$base/$x" >/dev/null 2>&1; done; rm -rf "$base"; }
trap cleanup EXIT
port=${PGTMP_PORT:-5541}
members="c"
[ "$nodes" = 1 ] && members="c n0 n1"
for x in $members; do
  PGTMP_PORT=$port scripts/pgtmp.sh start "$base/$x" >/dev/null
  eval "port_$x=$port"
  port=$((port + 1))
done
user=$([ "$(id -u)" -eq 0 ] && echo postgres || id -un)
on() { local x=$1; shift; local p; eval "p=\$port_$x"; PGOPTIONS="-c ppc.max_memory=0" psql -qXAt -v ON_ERROR_STOP=1 -h "$base/$x" -p "$p" -U "$user" -d scale "$@"; }
for x in $members; do
  eval "p=\$port_$x"
  psql -qXAt -h "$base/$x" -p "$p" -U "$user" -d postgres -c "CREATE DATABASE scale"
  on "$x" -c "SET client_min_messages = warning" -c "CREATE EXTENSION ppc CASCADE" -c "CREATE EXTENSION dblink"
done
if [ "$nodes" = 1 ]; then
  on c -c "SET client_min_messages = warning" -c "CREATE EXTENSION plproxy" \
    -c "CREATE SERVER ppc_nodes FOREIGN DATA WRAPPER plproxy OPTIONS (
          p0 'dbname=scale host=$base/n0 port=$port_n0 user=$user options=''-c ppc.max_memory=0''',
          p1 'dbname=scale host=$base/n1 port=$port_n1 user=$user options=''-c ppc.max_memory=0''')" \
    -c "CREATE USER MAPPING FOR PUBLIC SERVER ppc_nodes" -c "SET search_path = public" -f sql/plproxy/ppc_plproxy.sql
fi

# peak RssAnon (MB) per postgres process while a command runs: "max sum"
# (the largest backend, and the sum of all backends' peaks)
peak_run() { # out-file cmd...
  local f=$1; shift
  touch "$base/sampling"
  (while [ -e "$base/sampling" ]; do
     for s in /proc/[0-9]*/status; do
       awk -v f="$s" '/^Name:/{n=$2} /^RssAnon/{if (n=="postgres") print f, int($2/1024)}' "$s" 2>/dev/null || true
     done
     sleep 0.2
   done | awk '{if ($2 > m[$1]) m[$1] = $2} END {mx = 0; s = 0; for (p in m) if (m[p] > 30) {s += m[p]; if (m[p] > mx) mx = m[p]}; print mx, s}' >"$f") &
  local sp=$! t0 t1 rc=0
  t0=$(date +%s.%N)
  "$@" >"$f.out" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  rm -f "$base/sampling"; wait $sp || true
  echo "$(awk "BEGIN{printf \"%.1f\", $t1 - $t0}") $(cat "$f") $rc"
}
R="SELECT md5(string_agg(md5(ST_AsBinary(geom)::text || postcodes::text || q || area || n_faces || n_addressed || n_assigned || n_parts), '' ORDER BY region_id)) || ' ' || count(*)"
T="SELECT concat_ws(' ',
  (SELECT md5(string_agg(concat_ws('|', face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region_id, ST_AsEWKB(geom)), ',' ORDER BY face_id)) FROM ppc_map_faces(:'m')),
  (SELECT md5(string_agg(concat_ws('|', edge_id, left_face, right_face, kind, ST_AsEWKB(geom)), ',' ORDER BY edge_id)) FROM ppc_map_edges(:'m')),
  (SELECT md5(string_agg(x, ',' ORDER BY x)) FROM (SELECT concat_ws('|', kind, parcel_id, face_id, detail, ST_AsEWKB(geom)) x FROM ppc_map_anomalies(:'m')) a))"
out=bench/scale-results.md
declare -A secs ceiling
{
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB (bench/scale.sh; one run each, one after the other)."
  echo
  echo "| parcels | faces | build | seconds | × serial | peak backend MB (largest / all) | stored map = serial's |"
  echo "|---:|---:|---|---:|---:|---:|---|"
} >"$out"
for n in $sizes; do
  for x in $members; do
    on "$x" -c "DROP TABLE IF EXISTS town_edges, town_parcels, town_buildings, town_centrelines, town_meta, town_truth, town_features, scale_parcels CASCADE" 2>/dev/null
    build/ppc_gentown --parcels "$n" --seed 17 --prefix town 2>/dev/null | on "$x" >/dev/null
    on "$x" -c "CREATE TABLE scale_parcels AS
      WITH e AS MATERIALIZED (SELECT ST_Extent(geom)::geometry AS b FROM town_parcels),
           c AS MATERIALIZED (SELECT i, ST_SetSRID(ST_Point(ST_XMin(e.b) + (ST_XMax(e.b) - ST_XMin(e.b)) * ((i * 0.618034) % 1),
                                              ST_YMin(e.b) + (ST_YMax(e.b) - ST_YMin(e.b)) * ((i * 0.414214 + 0.1) % 1)), 28992) AS g
                   FROM generate_series(1, 16) i, e)
      SELECT p.*, (SELECT c.i FROM c ORDER BY c.g <-> p.geom, c.i LIMIT 1)::text AS gemeente FROM town_parcels p" \
      -c "ANALYZE scale_parcels" -c "ANALYZE town_edges"
  done
  parcels=$(on c -c "SELECT count(*) FROM scale_parcels")
  for mode in serial w1 w2 nodes; do
    [ "$mode" = nodes ] && [ "$nodes" != 1 ] && continue
    case $mode in
      serial) label="serial (ppc_build_map)"; sql="$R FROM ppc_build_map('town_edges', 'scale_parcels', 'scale_serial')" ;;
      w1) label="partitioned, 1 worker"; sql="$R FROM ppc_partition_map('town_edges', 'scale_parcels', 'gemeente', 'scale_w1')" ;;
      w2) label="partitioned, 2 workers"; sql="$R FROM ppc_partition_map('town_edges', 'scale_parcels', 'gemeente', 'scale_w2', workers => 2, workers_conninfo => _ppc_worker_conninfo() || ' options=''-c ppc.max_memory=0''')" ;;
      nodes) label="partitioned, 2 data nodes"; sql="$R FROM ppc_partition_map('town_edges', 'scale_parcels', 'gemeente', 'scale_nodes', cluster => 'ppc_nodes')" ;;
    esac
    read -r s mx sum rc < <(peak_run "$base/$mode" on c -c "SET client_min_messages = warning" -c "$sql")
    # the regions returned, then every stored face, edge, region and anomaly
    md="$(tail -1 "$base/$mode.out") $(echo "$T" | on c -v m="scale_$mode" 2>&1)"
    [ "$rc" != 0 ] && md="ERROR: $(grep -m1 ERROR "$base/$mode.out")"
    [ "$mode" = serial ] && { serial_md=$md; secs[serial_$n]=$s; faces=$(on c -c "SELECT count(*) FROM ppc_map_faces('scale_serial')"); }
    secs[${mode}_$n]=$s
    same=$([ "$md" = "$serial_md" ] && echo yes || echo "NO ($md)")
    echo "| $parcels | $faces | $label | $s | $(awk "BEGIN{printf \"%.2f\", $s / ${secs[serial_$n]}}") | $mx / $sum | $same |" >>"$out"
  done
  # The machine's own ceiling for two backends: two serial builds of the
  # same town at once (two maps' work in that time: the throughput of 2
  # against 1 that no 2-worker build can beat here).
  t0=$(date +%s.%N)
  on c -c "SET client_min_messages = warning" -c "SELECT count(*) FROM ppc_build_map('town_edges', 'scale_parcels', 'scale_twin_a')" >/dev/null &
  on c -c "SET client_min_messages = warning" -c "SELECT count(*) FROM ppc_build_map('town_edges', 'scale_parcels', 'scale_twin_b')" >/dev/null
  wait
  t1=$(date +%s.%N)
  ceiling[$n]=$(awk "BEGIN{printf \"%.1f s: %.2f\", $t1 - $t0, 2 * ${secs[serial_$n]} / ($t1 - $t0)}")
  last=$n
  first=${first:-$n}
done
{
  echo
  echo "The machine's ceiling for 2 backends (two serial builds of the same town at once; their throughput against one build):"
  echo
  for n in $sizes; do echo "- $n parcels: ${ceiling[$n]}×"; done
} >>"$out"
if [ "$first" != "$last" ]; then
  {
    echo
    echo "Growth from $first to $last parcels (exponent a of time ∝ n^a) and the time extrapolated to 8.4 million parcels:"
    echo
    echo "| build | a | 8.4M parcels (extrapolated) |"
    echo "|---|---:|---:|"
    for mode in serial w1 w2 nodes; do
      [ -z "${secs[${mode}_$last]:-}" ] && continue
      awk -v a="${secs[${mode}_$first]}" -v b="${secs[${mode}_$last]}" -v n0="$first" -v n1="$last" -v m="$mode" \
        'BEGIN { e = log(b / a) / log(n1 / n0); t = b * exp(e * log(8400000 / n1)); printf "| %s | %.2f | %.0f s (%.1f h) |\n", m, e, t, t / 3600 }'
    done
  } >>"$out"
fi
cat "$out"
