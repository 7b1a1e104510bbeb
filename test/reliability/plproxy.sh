#!/usr/bin/env bash
# A partitioned build across data nodes with PL/Proxy (`make test` runs it;
# issue 17, docs/partitioned.md "Across nodes"):
#
#   test/reliability/plproxy.sh
#
# Starts three throwaway PostgreSQL 15 instances (scripts/pgtmp.sh: own data
# directory, Unix socket and port): a coordinator and two data nodes. Each
# node holds the generated town (build/ppc_gentown, 2,000 parcels) with a
# partition column of 7 irregular cells; the coordinator holds the same
# tables (for the single-node build compared against) and PL/Proxy with
# sql/plproxy/ppc_plproxy.sql. Checked:
#   * ppc_partition_map(..., cluster => 'ppc_nodes') gives the single-node
#     serial map's regions (geometry, postcodes, Q, area, counts);
#   * every partition was built on the node its name hashes to, and both
#     nodes built some;
#   * the coordinator's own copy of the parcels is not read: emptied, the
#     cluster build gives the same map;
#   * clear errors: no PL/Proxy functions, cluster with workers, a node
#     without the tables.
# Prints "ok N - ..." / "not ok N - ..." lines.
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
check() { if [ "$2" = "$3" ]; then ok "$1"; else notok "$1: got '$2', expected '$3'"; fi; }
if [ ! -e /usr/share/postgresql/15/extension/plproxy.control ] && \
   [ ! -e "$(pg_config --sharedir 2>/dev/null)/extension/plproxy.control" ]; then
  notok "PL/Proxy is not installed (Debian: postgresql-15-plproxy; scripts/install-deps.sh installs it)"
  exit 1
fi
base=$(mktemp -d /tmp/ppc-plproxy.XXXXXX)
chmod 755 "$base"
cleanup() {
  for x in c n0 n1; do "$top/scripts/pgtmp.sh" stop "$base/$x" >/dev/null 2>&1; done
  rm -rf "$base"
}
trap cleanup EXIT
port=${PPC_PLPROXY_PORT:-5531}
for x in c n0 n1; do
  if ! PGTMP_PORT=$port "$top/scripts/pgtmp.sh" start "$base/$x" >/dev/null; then
    notok "instance $x starts"; cat "$base/$x"/*.log 2>/dev/null | tail -5; exit 1
  fi
  echo "cluster_name = '$x'" >>"$base/$x/data/postgresql.conf"
  eval "port_$x=$port"
  port=$((port + 1))
done
# (cluster_name needs a restart)
for x in c n0 n1; do
  if [ "$(id -u)" -eq 0 ]; then
    su postgres -s /bin/sh -c "/usr/lib/postgresql/15/bin/pg_ctl -D '$base/$x/data' -w restart -l '$base/$x/server.log'" >/dev/null
  else
    /usr/lib/postgresql/15/bin/pg_ctl -D "$base/$x/data" -w restart -l "$base/$x/server.log" >/dev/null
  fi
done
user=$([ "$(id -u)" -eq 0 ] && echo postgres || id -un)
on() { local x=$1; shift; local p; eval "p=\$port_$x"; psql -qXAt -v ON_ERROR_STOP=1 -h "$base/$x" -p "$p" -U "$user" -d ppc_px "$@"; }
cells="CREATE TABLE px_parcels AS
  SELECT p.*, (SELECT s.i FROM (SELECT i, ST_SetSRID(ST_Point(ST_XMin(e.b) + (ST_XMax(e.b) - ST_XMin(e.b)) * ((i * 0.618034) % 1),
                                                            ST_YMin(e.b) + (ST_YMax(e.b) - ST_YMin(e.b)) * ((i * 0.414214 + 0.1) % 1)),
                                                   ST_SRID(p.geom)) AS c FROM generate_series(1, 7) i) s
                ORDER BY s.c <-> p.geom, s.i LIMIT 1)::text AS cell
    FROM town_parcels p, (SELECT ST_Extent(geom)::geometry AS b FROM town_parcels) e"
for x in c n0 n1; do
  eval "p=\$port_$x"
  psql -qXAt -h "$base/$x" -p "$p" -U "$user" -d postgres -c "CREATE DATABASE ppc_px" >/dev/null || { notok "createdb on $x"; exit 1; }
  on "$x" -c "SET client_min_messages = warning" -c "CREATE EXTENSION postgis" -c "CREATE EXTENSION ppc" >/dev/null ||
    { notok "postgis and ppc on $x"; exit 1; }
  "$top/build/ppc_gentown" --parcels 2000 --seed 7 --prefix town 2>/dev/null | on "$x" >/dev/null || { notok "the town on $x"; exit 1; }
  on "$x" -c "$cells" >/dev/null
done
ok "three instances with postgis, ppc and the town"
on c -c "SET client_min_messages = warning" -c "CREATE EXTENSION plproxy" \
  -c "CREATE SERVER ppc_nodes FOREIGN DATA WRAPPER plproxy OPTIONS (
        p0 'dbname=ppc_px host=$base/n0 port=$port_n0 user=$user',
        p1 'dbname=ppc_px host=$base/n1 port=$port_n1 user=$user')" \
  -c "CREATE USER MAPPING FOR PUBLIC SERVER ppc_nodes" >/dev/null || { notok "PL/Proxy on the coordinator"; exit 1; }
err() { on c -c "SET client_min_messages = warning" "$@" 2>&1 | grep -E '^ERROR' | head -1; }
e=$(err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'px_parcels', 'cell', cluster => 'ppc_nodes')")
check "without the PL/Proxy functions: a clear error" "$e" \
  "ERROR:  ppc: cluster => 'ppc_nodes' needs the PL/Proxy functions ppc_nodes_plan and ppc_nodes_build"
on c -c "SET search_path = public" -f "$top/sql/plproxy/ppc_plproxy.sql" >/dev/null || { notok "sql/plproxy/ppc_plproxy.sql"; exit 1; }
ok "sql/plproxy/ppc_plproxy.sql on the coordinator"

regions="SELECT md5(string_agg(md5(ST_AsBinary(geom)::text || postcodes::text || q || area || n_faces || n_addressed || n_assigned || n_parts), '' ORDER BY region_id)) || ' ' || count(*)"
serial=$(on c -c "SET client_min_messages = warning" -c "$regions FROM ppc_build_map('town_edges', 'px_parcels', 'px_serial')")
case "$serial" in *" 353") ok "the single-node serial map: 353 regions" ;; *) notok "the single-node serial map: got '$serial'" ;; esac
out=$(on c -c "SET client_min_messages = notice" -c "$regions FROM ppc_partition_map('town_edges', 'px_parcels', 'cell', 'px_dist', cluster => 'ppc_nodes')" 2>&1)
check "the distributed map is the single-node map" "$(echo "$out" | tail -1)" "$serial"
rows="SELECT (SELECT md5(string_agg(concat_ws('|', face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region_id, ST_AsEWKB(geom)), ',' ORDER BY face_id)) FROM ppc_map_faces(:'m'))
          || ' ' || (SELECT md5(string_agg(concat_ws('|', edge_id, left_face, right_face, kind, ST_AsEWKB(geom)), ',' ORDER BY edge_id)) FROM ppc_map_edges(:'m'))"
check "and so are its stored faces and edges" "$(echo "$rows" | on c -v m=px_dist)" "$(echo "$rows" | on c -v m=px_serial)"
built=$(echo "$out" | grep -oE "partition [0-9]+ \([0-9]+ of [0-9]+\) built on n[01]" | sed -E 's/partition ([0-9]+) .* on (n[01])/\1 \2/')
expect=$(on c -c "SELECT string_agg(cell || ' n' || (hashtext(cell) & 1), E'\n' ORDER BY cell COLLATE \"C\") FROM (SELECT DISTINCT cell FROM px_parcels) x")
check "every partition was built on the node its name hashes to" "$built" "$expect"
nodes=$(echo "$built" | awk '{print $2}' | sort -u | tr '\n' ' ')
check "both nodes built partitions" "$nodes" "n0 n1 "
on c -c "TRUNCATE px_parcels" >/dev/null
got=$(on c -c "SET client_min_messages = warning" -c "$regions FROM ppc_partition_map('town_edges', 'px_parcels', 'cell', 'px_dist', cluster => 'ppc_nodes')")
check "the coordinator's own parcels are not read (emptied: the same map)" "$got" "$serial"
e=$(err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'px_parcels', 'cell', cluster => 'ppc_nodes', workers => 2)")
check "cluster with workers: a clear error" "$e" "ERROR:  ppc: workers and cluster exclude each other"
on n1 -c "ALTER TABLE px_parcels RENAME TO px_parcels_gone" >/dev/null
e=$(err -c "SELECT count(*) FROM ppc_partition_map('town_edges', 'px_parcels', 'cell', cluster => 'ppc_nodes')")
case "$e" in *px_parcels*"does not exist"*) ok "a node without the parcels table: the node's error" ;; *) notok "a node without the parcels table: got '$e'" ;; esac
[ "$bad" -eq 0 ]
