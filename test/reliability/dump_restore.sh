#!/usr/bin/env bash
# pg_dump / pg_restore of a database with ppc 0.2.0 maps (`make test` runs
# it).
#
#   test/reliability/dump_restore.sh DB-PREFIX
#
# In DB-PREFIX_src: map "town" (built by the superuser, then rebuilt, so
# that its first tables are retired and still waiting to be dropped),
# "postcodes.small" built by one role in a schema of its own and granted
# (SELECT) to a second role, and "messy" built by the second role in
# public. pg_dump -Fc, pg_restore into DB-PREFIX_dst, then: every map
# answers ppc_postcode and ppc_locate_many as before (500 points a map),
# the GRANTs are kept, so are the user's rows of ppc.culture_code, DROP EXTENSION ppc refuses (the maps' tables depend
# on the extension again), a rebuild works and the retired tables are
# dropped, and DROP EXTENSION ppc CASCADE leaves no table of any map.
# Prints "ok N - ..." / "not ok N - ..." lines and "N passed, M failed";
# exits non-zero on a failure. Uses the server of the libpq environment
# variables, as a superuser (pg_dump and pg_restore from PATH or
# PG_CONFIG's bindir); drops its databases and roles at the end
# (PPC_KEEP=1 keeps the databases).
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
p=${1:?usage: dump_restore.sh DB-PREFIX}
src=${p}_src dst=${p}_dst
alice=regress_ppc_dr_alice
bob=regress_ppc_dr_bob
bindir=$("${PG_CONFIG:-pg_config}" --bindir 2>/dev/null || dirname "$(command -v pg_dump)")
tmp=$(mktemp -d /tmp/ppc-dump.XXXXXX)
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
check() { if [ "$1" = "$2" ]; then ok "$3"; else notok "$3 (got '$1', want '$2')"; fi; }
q() { local d=$1; shift; psql -qXAt -v ON_ERROR_STOP=1 -d "$d" "$@"; }
as() { local d=$1 r=$2; shift 2; psql -qXAt -v ON_ERROR_STOP=1 -d "$d" -U "$r" "$@"; }
dropall() {
  for d in "$src" "$dst"; do psql -qX -c "DROP DATABASE IF EXISTS \"$d\"" >/dev/null 2>&1; done
  psql -qX -c "DROP ROLE IF EXISTS $alice" >/dev/null 2>&1
  psql -qX -c "DROP ROLE IF EXISTS $bob" >/dev/null 2>&1
}
finish() {
  [ "${PPC_KEEP:-0}" = 1 ] || dropall
  rm -rf "$tmp"
  echo "$((n - bad)) passed, $bad failed"
  [ "$bad" -eq 0 ]
  exit $?
}
t0=$(date +%s)

# ---- the maps
dropall
if ! { q postgres -c "CREATE ROLE $alice LOGIN" -c "CREATE ROLE $bob LOGIN" -c "CREATE DATABASE \"$src\"" &&
       q "$src" -c "CREATE EXTENSION postgis" -c "CREATE EXTENSION ppc" && "$top/test/fixtures.sh" "$src" &&
       q "$src" -c "CREATE SCHEMA postcodes AUTHORIZATION $alice; GRANT CREATE ON SCHEMA public TO $bob;
                    GRANT SELECT ON ALL TABLES IN SCHEMA public TO $alice, $bob" \
         -c "CREATE TABLE dump_points AS
             SELECT t.town, d.path[1] AS i, d.geom
             FROM (VALUES ('town'), ('small'), ('messy')) t(town),
                  LATERAL (SELECT ST_Expand(ST_Extent(x.geom), 30)::geometry AS box, min(ST_SRID(x.geom)) AS srid
                           FROM (SELECT geom FROM town_parcels WHERE t.town = 'town' UNION ALL
                                 SELECT geom FROM small_parcels WHERE t.town = 'small' UNION ALL
                                 SELECT geom FROM messy_parcels WHERE t.town = 'messy') x) e,
                  LATERAL ST_Dump(ST_GeneratePoints(ST_SetSRID(e.box, e.srid), 500, 33)) d" \
         -c "GRANT SELECT ON dump_points TO PUBLIC" \
         -c "UPDATE ppc.culture_code SET description = 'WEGEN (edited)' WHERE code = '41';
             INSERT INTO ppc.culture_code VALUES ('X1', 'water', 'a code of the user''s')" &&
       q "$src" -c "SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', map_name => 'town')" &&
       as "$src" "$alice" -c "SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', map_name => 'postcodes.small')" \
         -c "DO \$\$ BEGIN EXECUTE (SELECT format('GRANT SELECT ON %s, %s, %s, %s TO $bob', face_table, edge_table, region_table,
             anomaly_table) FROM ppc.maps WHERE qualified_name = 'postcodes.small'); END \$\$" -c "GRANT USAGE ON SCHEMA postcodes TO $bob" &&
       as "$src" "$bob" -c "SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', map_name => 'messy')" &&
       q "$src" -c "SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', map_name => 'town')"; } >"$tmp/src.log" 2>&1; then
  cat "$tmp/src.log"; notok "building the maps"; finish
fi
ok "maps town, postcodes.small ($alice, granted to $bob) and messy ($bob) built, town twice ($(($(date +%s) - t0)) s)"
check "$(q "$src" -c "SELECT count(*) FROM ppc.retired")" 4 "town's first tables wait in ppc.retired"

maps="town postcodes.small messy"
town_of() { case $1 in town) echo town ;; postcodes.small) echo small ;; messy) echo messy ;; esac; }
answers() { # DB MAP [ROLE]
  local d=$1 m=$2 t
  t=$(town_of "$2")
  local u=()
  [ -n "${3:-}" ] && u=(-U "$3")
  q "$d" "${u[@]}" -c "SELECT i, ppc_postcode(geom, '$m') FROM dump_points WHERE town = '$t' ORDER BY i" 2>&1
  q "$d" "${u[@]}" -c "SELECT l.* FROM ppc_locate_many((SELECT array_agg(geom ORDER BY i) FROM dump_points WHERE town = '$t'), '$m') l
                       ORDER BY l.ord" 2>&1
}
for m in $maps; do answers "$src" "$m" >"$tmp/before.$m"; done
listing() { # the maps and the privileges on their tables (and on the retired ones)
  q "$1" -c "SELECT qualified_name || ' ' || owner || ' ' || srid || ' ' || q || ' ' || stats::text FROM ppc.maps ORDER BY 1" \
    -c "SELECT c.relname || ' ' || coalesce(c.relacl::text, '-') || ' ' || pg_get_userbyid(c.relowner) || ' ' || coalesce(obj_description(c.oid, 'pg_class'), '-')
        FROM ppc.map m, unnest(ARRAY[m.face_table, m.edge_table, m.region_table, m.anomaly_table]) t JOIN pg_class c ON c.oid = t::oid
        UNION ALL SELECT 'retired ' || r.relid::text || ' ' || r.map_name FROM ppc.retired r ORDER BY 1"
}
listing "$src" >"$tmp/listing.src"

# ---- dump and restore
ts=$(date +%s)
if "$bindir/pg_dump" -Fc -d "$src" -f "$tmp/dump" 2>"$tmp/dump.err"; then ok "pg_dump -Fc ($(du -k "$tmp/dump" | cut -f1) kB)"
else cat "$tmp/dump.err"; notok "pg_dump -Fc"; finish; fi
q postgres -c "CREATE DATABASE \"$dst\""
if "$bindir/pg_restore" -d "$dst" "$tmp/dump" >"$tmp/restore.log" 2>&1; then
  ok "pg_restore without errors ($(($(date +%s) - ts)) s for both)"
else
  head -20 "$tmp/restore.log"; notok "pg_restore reported errors"
fi

check "$(q "$dst" -c "SELECT string_agg(code || '/' || kind || '/' || description, ' ' ORDER BY code) FROM ppc.culture_code WHERE code IN ('41', 'X1')")" \
  "41/road/WEGEN (edited) X1/water/a code of the user's" "ppc.culture_code keeps the user's edits"

# ---- the restored maps
listing "$dst" >"$tmp/listing.dst"
if cmp -s "$tmp/listing.src" "$tmp/listing.dst"; then
  ok "the same maps, owners, tables, GRANTs, comments and retired tables ($(wc -l <"$tmp/listing.dst") lines)"
else
  notok "the restored maps differ"; diff "$tmp/listing.src" "$tmp/listing.dst" | cut -c1-200 | head -20
fi
for m in $maps; do
  answers "$dst" "$m" >"$tmp/after.$m"
  if [ "$(grep -c '|.' "$tmp/before.$m")" -gt 100 ] && cmp -s "$tmp/before.$m" "$tmp/after.$m"; then
    ok "$m answers ppc_postcode and ppc_locate_many as before ($(wc -l <"$tmp/after.$m") rows)"
  else
    notok "$m answers differently after the restore"; diff "$tmp/before.$m" "$tmp/after.$m" | head -5
  fi
done
answers "$dst" postcodes.small "$bob" >"$tmp/bob.small"
if cmp -s "$tmp/before.postcodes.small" "$tmp/bob.small"; then ok "$bob still reads $alice's map (its GRANT came back)"
else notok "$bob cannot read postcodes.small after the restore"; head -3 "$tmp/bob.small"; fi
if as "$dst" "$alice" -c "SELECT ppc_postcode(geom, 'messy') FROM dump_points WHERE town = 'messy' LIMIT 1" >/dev/null 2>&1; then
  notok "$alice reads $bob's map messy, which was never granted to her"
else ok "$alice still cannot read $bob's map messy"; fi
check "$(q "$dst" -c "SELECT count(*) FROM (SELECT t FROM ppc.map m, unnest(ARRAY[m.face_table, m.edge_table, m.region_table, m.anomaly_table]) t
                      UNION ALL SELECT r.relid FROM ppc.retired r) x
                      WHERE EXISTS (SELECT 1 FROM pg_depend d WHERE d.classid = 'pg_class'::regclass AND d.objid = x.t::oid
                                      AND d.refclassid = 'pg_extension'::regclass AND d.deptype = 'n')")" 16 \
  "the 16 tables (12 of maps, 4 retired) depend on the extension again"
if q "$dst" -c "DROP EXTENSION ppc" >"$tmp/drop.log" 2>&1; then notok "DROP EXTENSION ppc succeeded without CASCADE"; finish
elif grep -q "depend" "$tmp/drop.log"; then ok "DROP EXTENSION ppc refuses"
else cat "$tmp/drop.log"; notok "DROP EXTENSION ppc failed otherwise"; fi

# ---- a rebuild after the restore
old_town=$(q "$dst" -c "SELECT string_agg(t::oid::text, ',') FROM ppc.map m, unnest(ARRAY[m.face_table, m.edge_table, m.region_table, m.anomaly_table]) t WHERE m.name = 'town'")
if q "$dst" -c "SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', map_name => 'town')" >"$tmp/rebuild.log" 2>&1; then
  ok "a rebuild of town after the restore"
else cat "$tmp/rebuild.log"; notok "a rebuild of town after the restore"; fi
check "$(q "$dst" -c "SELECT count(*) FROM ppc.retired WHERE relid::oid IN ($old_town)")" 4 "the rebuild retired town's restored tables"
if as "$dst" "$alice" -c "SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', map_name => 'postcodes.small')" >>"$tmp/rebuild.log" 2>&1; then
  ok "$alice rebuilds postcodes.small after the restore"
else cat "$tmp/rebuild.log"; notok "$alice rebuilds postcodes.small after the restore"; fi
answers "$dst" postcodes.small "$bob" >"$tmp/bob.small2"
if cmp -s "$tmp/before.postcodes.small" "$tmp/bob.small2"; then ok "the rebuilt postcodes.small kept its GRANT to $bob"
else notok "$bob cannot read the rebuilt postcodes.small"; head -3 "$tmp/bob.small2"; fi
q "$dst" -c "SELECT ppc_vacuum_maps()" >/dev/null
check "$(q "$dst" -c "SELECT count(*) FROM ppc.retired")" 0 "ppc_vacuum_maps() dropped every retired table (the dumped ones too)"

# ---- DROP EXTENSION ppc CASCADE
q "$dst" -c "SELECT t::oid FROM ppc.map m, unnest(ARRAY[m.face_table, m.edge_table, m.region_table, m.anomaly_table]) t
             UNION ALL SELECT relid::oid FROM ppc.retired" >"$tmp/tables"
q "$dst" -c "SELECT c.oid FROM pg_class c WHERE c.relkind = 'r' AND c.relname ~ '_ppc[0-9]+_(faces|edges|regions|anomalies)$'" >>"$tmp/tables"
if q "$dst" -c "DROP EXTENSION ppc CASCADE" >"$tmp/cascade.log" 2>&1; then ok "DROP EXTENSION ppc CASCADE"
else cat "$tmp/cascade.log"; notok "DROP EXTENSION ppc CASCADE"; fi
check "$(q "$dst" -c "SELECT count(*) FROM pg_class c WHERE c.oid IN ($(sort -u "$tmp/tables" | paste -sd, -))
                      OR (c.relkind = 'r' AND c.relname ~ '_ppc[0-9]+_(faces|edges|regions|anomalies)$')")" 0 \
  "no table of any map is left ($(sort -u "$tmp/tables" | wc -l) were there)"
check "$(q "$dst" -c "SELECT count(*) FROM pg_namespace WHERE nspname IN ('postcodes', 'ppc')")" 1 \
  "schema postcodes stays (only the maps' tables went), schema ppc went"

echo "# $(($(date +%s) - t0)) s"
finish
