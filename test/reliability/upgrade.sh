#!/usr/bin/env bash
# ALTER EXTENSION ppc UPDATE from 0.1.0 to 0.2.0 with maps in it (`make
# test` runs it).
#
#   test/reliability/upgrade.sh DB-PREFIX
#
# Builds maps with the installed 0.2.0 in database DB-PREFIX_built: "town"
# (2,000 parcels), the Voronoi map "town voronoi" (a name that needs
# quotes), "small" built by a role that is not a superuser, "messy" (SRID
# 3035). Installs 0.1.0 (test/upgrade/ppc--0.1.0.sql, copied into the
# extension directory unless it is there already) in DB-PREFIX_old, copies those
# maps' rows into 0.1.0's shared tables ("messy" owned by a role that was
# dropped since, "small" a second time under a name of 70 bytes), edits
# ppc.culture_code, makes a view that calls ppc_postcode, and updates to
# 0.2.0. Then checks that the maps are in ppc.maps with their owners; that
# ppc_postcode, ppc_locate, ppc_locate_many (500 points a map) and
# ppc_geocode answer as in DB-PREFIX_built, and ppc_validate too; that the
# catalog of the extension (test/upgrade/catalog.sql) equals that of a
# fresh install (DB-PREFIX_fresh); that a rebuild of a migrated map works
# and retires its old tables. Prints "ok N - ..." / "not ok N - ..." lines
# and "N passed, M failed"; exits non-zero on a failure. Uses the server of
# the libpq environment variables, as a superuser; drops its databases and
# roles at the end (PPC_KEEP=1 keeps the databases).
set -uo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
p=${1:?usage: upgrade.sh DB-PREFIX}
base=${p}_base built=${p}_built old=${p}_old fresh=${p}_fresh
alice=regress_ppc_up_alice
gone=regress_ppc_up_gone
long=small_map_with_a_name_that_is_longer_than_an_identifier_may_be_o
long70=${long}_12345
tmp=$(mktemp -d /tmp/ppc-upgrade.XXXXXX)
n=0
bad=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); bad=$((bad + 1)); echo "not ok $n - $1"; }
check() { if [ "$1" = "$2" ]; then ok "$3"; else notok "$3 (got '$1', want '$2')"; fi; }
q() { local d=$1; shift; psql -qXAt -v ON_ERROR_STOP=1 -d "$d" "$@"; }
dropall() {
  for d in "$base" "$built" "$old" "$fresh"; do psql -qX -c "DROP DATABASE IF EXISTS \"$d\"" >/dev/null 2>&1; done
  psql -qX -c "DROP ROLE IF EXISTS $alice" >/dev/null 2>&1
  psql -qX -c "DROP ROLE IF EXISTS $gone" >/dev/null 2>&1
}
finish() {
  [ "${PPC_KEEP:-0}" = 1 ] || dropall
  rm -rf "$tmp"
  echo "$((n - bad)) passed, $bad failed"
  [ "$bad" -eq 0 ]
  exit $?
}
t0=$(date +%s)
[ ${#long70} -eq 70 ] || { echo "the long name is ${#long70} bytes" >&2; exit 2; }

# ---- the 0.1.0 install script and the update script in the extension directory
extdir=$("${PG_CONFIG:-pg_config}" --sharedir)/extension
# (also when one is there but is not 0.1.0's: a build of 0.2.0 whose
# version was still 0.1.0 installed its own script under that name)
if ! cmp -s "$top/test/upgrade/ppc--0.1.0.sql" "$extdir/ppc--0.1.0.sql"; then
  cp "$top/test/upgrade/ppc--0.1.0.sql" "$extdir/" 2>"$tmp/cp.err" || { notok "copy ppc--0.1.0.sql into $extdir: $(cat "$tmp/cp.err")"; finish; }
fi
if [ -f "$extdir/ppc--0.1.0--0.2.0.sql" ]; then ok "ppc--0.1.0--0.2.0.sql is installed"; else notok "ppc--0.1.0--0.2.0.sql is not in $extdir"; finish; fi

# ---- the databases: fixtures and sample points in a template
dropall
q postgres -c "CREATE ROLE $alice LOGIN" -c "CREATE ROLE $gone" >/dev/null || { notok "roles"; finish; }
gone_oid=$(q postgres -c "SELECT oid FROM pg_roles WHERE rolname = '$gone'")
q postgres -c "DROP ROLE $gone"
if ! { q postgres -c "CREATE DATABASE \"$base\"" && q "$base" -c "CREATE EXTENSION postgis" &&
       "$top/test/fixtures.sh" "$base" >/dev/null &&
       q "$base" -c "GRANT CREATE ON SCHEMA public TO $alice; GRANT SELECT ON ALL TABLES IN SCHEMA public TO $alice" \
         -c "CREATE TABLE upgrade_points AS
             SELECT t.town, d.path[1] AS i, d.geom
             FROM (VALUES ('town'), ('small'), ('messy')) t(town),
                  LATERAL (SELECT ST_Expand(ST_Extent(x.geom), 30)::geometry AS box, min(ST_SRID(x.geom)) AS srid
                           FROM (SELECT geom FROM town_parcels WHERE t.town = 'town' UNION ALL
                                 SELECT geom FROM small_parcels WHERE t.town = 'small' UNION ALL
                                 SELECT geom FROM messy_parcels WHERE t.town = 'messy') x) e,
                  LATERAL ST_Dump(ST_GeneratePoints(ST_SetSRID(e.box, e.srid), 500, 21)) d" \
         -c "GRANT SELECT ON upgrade_points TO PUBLIC"; } >"$tmp/base.log" 2>&1; then
  cat "$tmp/base.log"; notok "the template database (fixtures, sample points)"; finish
fi
for d in "$built" "$old" "$fresh"; do q postgres -c "CREATE DATABASE \"$d\" TEMPLATE \"$base\""; done

# ---- maps built by 0.2.0
ts=$(date +%s)
if q "$built" -c "CREATE EXTENSION ppc" \
     -c "SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', map_name => 'town')" \
     -c "SELECT count(*) FROM ppc_build_map('messy_edges', 'messy_parcels', map_name => 'messy')" \
     -c "SELECT count(*) FROM ppc_voronoi_map('town_parcels', (SELECT ST_Envelope(ST_Collect(geom)) FROM town_parcels), '\"town voronoi\"')" \
     >"$tmp/built.log" 2>&1 &&
   psql -qXAt -v ON_ERROR_STOP=1 -d "$built" -U "$alice" \
     -c "SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', map_name => 'small')" >>"$tmp/built.log" 2>&1; then
  ok "0.2.0 built town, messy, \"town voronoi\" and (as $alice) small ($(($(date +%s) - ts)) s)"
else
  cat "$tmp/built.log"; notok "building the maps with 0.2.0"; finish
fi

# ---- 0.1.0 with those maps
super_oid=$(q "$old" -c "SELECT oid FROM pg_roles WHERE rolname = current_user")
alice_oid=$(q "$old" -c "SELECT oid FROM pg_roles WHERE rolname = '$alice'")
if ! q "$old" -c "CREATE EXTENSION ppc VERSION '0.1.0'" >"$tmp/old.log" 2>&1; then
  cat "$tmp/old.log"; notok "CREATE EXTENSION ppc VERSION '0.1.0'"; finish
fi
# copy one map's rows from $built (map $1) into the old tables (map $2, owner $3)
copy_map() {
  local from=$1 to=$2 owner=$3 ft et rt at
  IFS='|' read -r ft et rt at < <(q "$built" -c "SELECT face_table, edge_table, region_table, anomaly_table FROM ppc.map WHERE name = '$from'")
  local lit
  lit=$(q "$built" -c "SELECT quote_literal('$to')")
  {
    q "$built" -c "COPY (SELECT $lit, $owner::oid, srid, built_at, edges_table, parcels_table, parameters, stats, q, rows_changed, extent
                         FROM ppc.map WHERE name = '$from') TO STDOUT" | q "$old" -c "COPY ppc.map FROM STDIN" &&
    q "$built" -c "COPY (SELECT $lit, face_id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region_id, geom
                         FROM $ft ORDER BY face_id) TO STDOUT" | q "$old" -c "COPY ppc.map_face FROM STDIN" &&
    q "$built" -c "COPY (SELECT $lit, edge_id, left_face, right_face, kind, geom FROM $et ORDER BY edge_id) TO STDOUT" |
      q "$old" -c "COPY ppc.map_edge FROM STDIN" &&
    q "$built" -c "COPY (SELECT $lit, region_id, postcode, postcodes, n_faces, n_addressed, n_assigned, n_parts, q, area, geom
                         FROM $rt ORDER BY region_id) TO STDOUT" |
      PGOPTIONS="-c session_replication_role=replica" q "$old" -c "COPY ppc.map_region FROM STDIN" &&
    q "$built" -c "COPY (SELECT $lit, kind, parcel_id, face_id, detail, geom FROM $at) TO STDOUT" |
      q "$old" -c "COPY ppc.map_anomaly FROM STDIN"
  } 2>>"$tmp/old.log"
}
if copy_map town town "$super_oid" && copy_map 'town voronoi' 'town voronoi' "$super_oid" &&
   copy_map small small "$alice_oid" && copy_map messy messy "$gone_oid" && copy_map small "$long70" "$alice_oid" &&
   q "$old" -c "UPDATE ppc.culture_code SET description = 'WEGEN (edited)' WHERE code = '41';
                DELETE FROM ppc.culture_code WHERE code = '99';
                INSERT INTO ppc.culture_code VALUES ('X1', 'water', 'a code of the user''s')" \
     -c "CREATE VIEW upgrade_user_view AS SELECT p.i, ppc_postcode(p.geom, 'town') AS postcode FROM upgrade_points p WHERE p.town = 'town'" \
     >>"$tmp/old.log" 2>&1; then
  ok "0.1.0 holds $(q "$old" -c "SELECT count(*) FROM ppc.map") maps ($(q "$old" -c "SELECT count(*) FROM ppc.map_face") faces)"
else
  cat "$tmp/old.log"; notok "filling 0.1.0's tables"; finish
fi
before_view=$(q "$old" -c "SELECT md5(string_agg(i || ':' || coalesce(postcode, '-'), ',' ORDER BY i)) FROM upgrade_user_view")

# ---- the update
ts=$(date +%s)
if psql -qXAt -v ON_ERROR_STOP=1 -d "$old" \
     -c "ALTER EXTENSION ppc UPDATE TO '0.2.0'" >"$tmp/update.log" 2>&1; then
  ok "ALTER EXTENSION ppc UPDATE TO '0.2.0' ($(($(date +%s) - ts)) s)"
else
  cat "$tmp/update.log"; notok "ALTER EXTENSION ppc UPDATE TO '0.2.0'"; finish
fi
short=${long70:0:63}
check "$(q "$old" -c "SELECT extversion FROM pg_extension WHERE extname = 'ppc'")" "0.2.0" "the extension's version is 0.2.0"
if grep -q "map \"$long70\" is now named \"$short\"" "$tmp/update.log"; then ok "a WARNING says that the 70-byte name was clipped"
else cat "$tmp/update.log"; notok "no WARNING about the 70-byte name"; fi
if grep -q "map \"messy\" belonged to a role that no longer exists" "$tmp/update.log"; then ok "a WARNING says that messy's owner is gone"
else notok "no WARNING about messy's owner"; fi
me=$(q "$old" -c "SELECT current_user")
check "$(q "$old" -c "SELECT string_agg(qualified_name || '=' || owner, ' ' ORDER BY name) FROM ppc.maps")" \
  "public.messy=$me public.small=$alice public.$short=$alice public.town=$me public.\"town voronoi\"=$me" \
  "ppc.maps lists the 5 maps with their owners (messy's was dropped: the extension's owner)"
check "$(q "$old" -c "SELECT count(*) FROM ppc.map m, LATERAL unnest(ARRAY[m.face_table, m.edge_table, m.region_table, m.anomaly_table]) t
                      WHERE EXISTS (SELECT 1 FROM pg_depend d WHERE d.classid = 'pg_class'::regclass AND d.objid = t::oid
                                      AND d.refclassid = 'pg_extension'::regclass AND d.deptype = 'n')
                        AND NOT EXISTS (SELECT 1 FROM pg_depend d WHERE d.classid = 'pg_class'::regclass AND d.objid = t::oid
                                      AND d.deptype = 'e')")" 20 \
  "the 20 map tables depend on the extension and are not members of it"
check "$(q "$old" -c "SELECT count(*) FROM pg_namespace WHERE nspname = '_ppc_update_0_1_0'")" 0 "nothing of 0.1.0 is left aside"
check "$(q "$old" -c "SELECT string_agg(code || '/' || kind || '/' || description, ' ' ORDER BY code) FROM ppc.culture_code WHERE code IN ('41', '99', 'X1')")" \
  "41/road/WEGEN (edited) X1/water/a code of the user's" "ppc.culture_code keeps the user's edits"
check "$(q "$old" -c "SELECT md5(string_agg(i || ':' || coalesce(postcode, '-'), ',' ORDER BY i)) FROM upgrade_user_view")" \
  "$before_view" "a view of the user's that calls ppc_postcode survives the update"

# ---- the same answers as where the maps were built
# answers DB MAP TOWN [ROLE]: postcode, locate, locate_many, geocode, one file each
answers() {
  local d=$1 m=$2 t=$3 role=${4:-} out=$tmp/$1.$(echo "$2" | md5sum | cut -c1-8)
  local lit
  lit=$(q "$d" -c "SELECT quote_literal(\$m\$$m\$m\$)")
  local u=()
  [ -n "$role" ] && u=(-U "$role")
  q "$d" "${u[@]}" -c "SELECT i, ppc_postcode(geom, $lit) FROM upgrade_points WHERE town = '$t' ORDER BY i" >"$out.postcode" 2>&1
  q "$d" "${u[@]}" -c "SELECT i, ppc_locate(geom, $lit) FROM upgrade_points WHERE town = '$t' ORDER BY i" >"$out.locate" 2>&1
  q "$d" "${u[@]}" -c "SELECT l.* FROM ppc_locate_many((SELECT array_agg(geom ORDER BY i) FROM upgrade_points WHERE town = '$t'), $lit) l
                       ORDER BY l.ord" >"$out.locate_many" 2>&1
  q "$d" "${u[@]}" -c "SELECT s.pc, g.region_id, g.postcodes, g.n_parts, g.q, ST_AsEWKB(g.point), md5(ST_AsEWKB(g.geom))
                       FROM (SELECT DISTINCT unnest(postcodes) AS pc FROM ppc_map_regions($lit) ORDER BY 1 LIMIT 60) s,
                            LATERAL ppc_geocode(s.pc, $lit) g ORDER BY 1, 2" >"$out.geocode" 2>&1
  echo "$out"
}
same_answers() { # MAP-IN-BUILT MAP-IN-OLD TOWN [ROLE]
  local a b f
  a=$(answers "$built" "$1" "$3")
  b=$(answers "$old" "$2" "$3" "${4:-}")
  for f in postcode locate locate_many geocode; do
    local rows
    rows=$(wc -l <"$a.$f")
    if [ "$rows" -ge 20 ] && cmp -s "$a.$f" "$b.$f" && [ "$(grep -c '|.' "$a.$f")" -gt 0 ]; then
      ok "ppc_$f on $2${4:+ (as $4)}: the same $rows answers as before the update"
    else
      notok "ppc_$f on $2${4:+ (as $4)}: answers differ ($rows rows before)"; diff "$a.$f" "$b.$f" | head -5
    fi
  done
}
same_answers town town town
same_answers '"town voronoi"' '"town voronoi"' town
same_answers small small small "$alice"
same_answers messy messy messy
same_answers small "$short" small
same_answers town town town "$alice"

v_a=$(q "$built" -c "SELECT kind, n, round(area::numeric, 4), round(value::numeric, 9), detail FROM ppc_validate('town')" 2>&1)
v_b=$(q "$old" -c "SELECT kind, n, round(area::numeric, 4), round(value::numeric, 9), detail FROM ppc_validate('town')" 2>&1)
if [ -n "$v_a" ] && [ "$v_a" = "$v_b" ]; then ok "ppc_validate('town') as before the update ($(echo "$v_b" | wc -l) rows)"
else notok "ppc_validate('town') differs"; diff <(echo "$v_a") <(echo "$v_b") | head -10; fi

# ---- the catalog equals a fresh install's
q "$fresh" -c "CREATE EXTENSION ppc" >/dev/null
q "$fresh" -f "$top/test/upgrade/catalog.sql" >"$tmp/catalog.fresh" 2>&1
q "$old" -f "$top/test/upgrade/catalog.sql" >"$tmp/catalog.updated" 2>&1
if [ "$(wc -l <"$tmp/catalog.fresh")" -gt 500 ] && cmp -s "$tmp/catalog.fresh" "$tmp/catalog.updated"; then
  ok "the extension's catalog equals a fresh install's ($(wc -l <"$tmp/catalog.fresh") lines: members, definitions, settings, ACLs, extconfig)"
else
  notok "the extension's catalog differs from a fresh install's"
  diff "$tmp/catalog.fresh" "$tmp/catalog.updated" | cut -c1-300 | head -40
fi

# ---- rebuilding a migrated map
old_tables=$(q "$old" -c "SELECT string_agg(t::oid::text, ',') FROM ppc.map m, unnest(ARRAY[m.face_table, m.edge_table, m.region_table, m.anomaly_table]) t WHERE m.name = 'town'")
if q "$old" -c "SELECT count(*) FROM ppc_build_map('town_edges', 'town_parcels', map_name => 'town')" >"$tmp/rebuild.log" 2>&1; then
  ok "a rebuild of the migrated map town works"
else
  cat "$tmp/rebuild.log"; notok "a rebuild of the migrated map town"
fi
check "$(q "$old" -c "SELECT count(*) FROM ppc.retired WHERE relid::oid IN ($old_tables)")" 4 "the rebuild retired the 4 old tables"
q "$old" -c "SELECT ppc_vacuum_maps()" >/dev/null
check "$(q "$old" -c "SELECT count(*) FROM pg_class WHERE oid IN ($old_tables)")" 0 "ppc_vacuum_maps() dropped them"
check "$(q "$old" -c "SELECT has_table_privilege('$alice', region_table, 'SELECT') FROM ppc.map WHERE name = 'town'")" t \
  "the rebuilt map keeps the migrated map's GRANT SELECT to PUBLIC"
a=$(answers "$built" town town)
b=$(answers "$old" town town)
if cmp -s "$a.postcode" "$b.postcode"; then ok "the rebuilt town answers ppc_postcode as before"; else notok "the rebuilt town answers differently"; fi
if psql -qXAt -v ON_ERROR_STOP=1 -d "$old" -U "$alice" \
     -c "SELECT count(*) FROM ppc_build_map('small_edges', 'small_parcels', map_name => 'small')" >>"$tmp/rebuild.log" 2>&1; then
  ok "$alice rebuilds her migrated map small"
else
  cat "$tmp/rebuild.log"; notok "$alice rebuilds her migrated map small"
fi
if q "$old" -c "DROP EXTENSION ppc" >"$tmp/drop.log" 2>&1; then notok "DROP EXTENSION ppc dropped the maps' tables without CASCADE"
elif grep -q "depend" "$tmp/drop.log"; then ok "DROP EXTENSION ppc refuses: the maps' tables depend on it"
else cat "$tmp/drop.log"; notok "DROP EXTENSION ppc failed otherwise"; fi

echo "# $(($(date +%s) - t0)) s"
finish
