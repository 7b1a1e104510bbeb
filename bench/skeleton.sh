#!/usr/bin/env bash
# M2 skeleton benchmark (never run as a test). On a throwaway cluster:
#   1. Accuracy of ppc_skeletonize on generated towns (known true centrelines)
#      for every junctions x steiner_spacing x false2_max_area combination.
#   2. Speed on Cambridge (../shared/data): ppc_skeletonize with the defaults,
#      and PostGIS SFCGAL's ST_ApproximateMedialAxis on the ROAD polygons.
# Writes bench/skeleton-results.md (Markdown) and prints it.
#
# Environment (defaults in brackets):
#   PPC_SKEL_PARCELS   parcels per generated town [5000]
#   PPC_SKEL_SEEDS     town seeds [1 2 3]
#   PPC_SKEL_JUNCTIONS [jones delucia-black]
#   PPC_SKEL_SPACINGS  steiner_spacing values [0 5 10 15 25]
#   PPC_SKEL_FALSE2    false2_max_area values [0 2 5 10]
#   PPC_SKEL_CAMBRIDGE 1 = run part 2 [1]
#   PPC_SKEL_SFCGAL_MAX_POINTS  ST_ApproximateMedialAxis only on ROAD polygons
#                      with at most this many points [5000]; its time grows
#                      very fast (6,149 points: > 3 min), the two largest
#                      (17,370 and 18,604 points) would take far longer
#   PPC_SKEL_PORT      socket name of the throwaway cluster [5494]
#   PPC_SKEL_OUT       output file [bench/skeleton-results.md]
# Full run with the defaults: about 12 minutes on 2 busy cores.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
parcels=${PPC_SKEL_PARCELS:-5000}
seeds=${PPC_SKEL_SEEDS:-"1 2 3"}
junctions=${PPC_SKEL_JUNCTIONS:-"jones delucia-black"}
spacings=${PPC_SKEL_SPACINGS:-"0 5 10 15 25"}
areas=${PPC_SKEL_FALSE2:-"0 2 5 10"}
cambridge=${PPC_SKEL_CAMBRIDGE:-1}
sfmax=${PPC_SKEL_SFCGAL_MAX_POINTS:-5000}
out=${PPC_SKEL_OUT:-bench/skeleton-results.md}
t_start=$(date +%s)

dir=$(mktemp -d /tmp/ppc-skel.XXXXXX)
trap 'scripts/pgtmp.sh stop "$dir"' EXIT
. "$(PGTMP_PORT=${PPC_SKEL_PORT:-5494} scripts/pgtmp.sh start "$dir")"
psql -qX -c "CREATE DATABASE skel" && export PGDATABASE=skel
export PGOPTIONS="-c client_min_messages=warning"
P=(psql -qXAt -v ON_ERROR_STOP=1)
"${P[@]}" -c "CREATE EXTENSION ppc CASCADE"
have_sfcgal=0
if "${P[@]}" -c "CREATE EXTENSION postgis_sfcgal" 2>/dev/null; then have_sfcgal=1; fi
"${P[@]}" -f bench/skeleton.sql

# ------------------------------------------------------------ 1. accuracy
for seed in $seeds; do
  p=t$seed
  echo "skeleton: town seed $seed ($parcels parcels)"
  build/ppc_gentown --parcels "$parcels" --seed "$seed" --prefix "$p" | psql -qX -v ON_ERROR_STOP=1 >/dev/null
  "${P[@]}" -c "SELECT skb.prepare('$p', $seed)" >/dev/null
  for j in $junctions; do
    for s in $spacings; do
      for a in $areas; do
        "${P[@]}" -c "SELECT skb.measure('$p', $seed, '$j', $s, $a)" >/dev/null
      done
    done
    echo "skeleton:   seed $seed junctions $j done"
  done
done

n_seeds=$(echo $seeds | wc -w)
{
  echo "# M2 skeleton accuracy and speed"
  echo
  echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores, $(psql -XAt -c 'SELECT version()' | cut -d, -f1), $(psql -XAt -c 'SELECT postgis_lib_version()' | sed 's/^/PostGIS /')."
  echo "Regenerate: \`PPC_SKEL_PARCELS=$parcels PPC_SKEL_SEEDS=\"$seeds\" bench/skeleton.sh\` (about 12 minutes on 2 busy cores)."
  echo
  echo "## 1. Accuracy on generated towns"
  echo
  echo "Towns: \`ppc_gentown --parcels $parcels --seed S\` for S in $seeds; the true centrelines are \`<town>_centrelines\` (streets between junctions, and the canal)."
  "${P[@]}" -F' ' -c "SELECT 'Per town: ' || string_agg(format('seed %s: %s parcels, %s km of centreline, %s junctions, %s cuts', seed, parcels, round(centreline_km::numeric, 1), n_junctions, n_cuts), '; ' ORDER BY seed) || '.' FROM skb.town"
  cat <<'TXT'

What is measured, per `ppc_skeletonize(edges, parcels, junctions => J, steiner_spacing => S, false2_max_area => A)` call:

* **Samples.** Only the rows of kind `skeleton` (not the `branch`es). Each segment is cut into pieces of at most 1 m (`ST_Segmentize(geom, 1)` + `ST_DumpSegments`); a piece is represented by its midpoint and weighs its length, so the statistics are per metre of skeleton. d = distance from the midpoint to the nearest true centreline.
* **Border zone excluded:** a sample is dropped when it is closer to the town's outer boundary (the ring of the convex hull of all edges: the towns are rotated rectangles) than the width of its nearest centreline. Roads and the canal end at the map border with no true counterpart there. Everything else counts.
* **mean, p95:** length-weighted mean and 95th percentile of d (m).
* **spike/junction:** skeleton length with d > 1 m within 25 m of a junction, divided by the number of junctions (m). A junction is a point where at least 3 centreline arms meet (a centreline ending there is one arm, one passing through it two).
* **false m/town:** all skeleton length with d > 1 m (spikes included), per town (m).
* **cover:** share of the true centreline length (1 m pieces, border zone excluded the same way) that has a skeleton segment within 1 m.
* **…, no cuts:** the same for the samples farther than one road width (of the nearest centreline) from a *cut*: an edge with infrastructure faces of the same kind (road|road, water|water) on both sides, i.e. where one road parcel ends and the next begins (road|water edges, quays and bridge sides, are not cuts). Before issue 16 item 6 each face was skeletonized alone, so there the skeleton ended in a 2-triangle at a corner of the cut (or, with a Steiner point on the cut, in a fork to both corners) while the true centreline goes straight on; now a cut across the road is an open triangle edge in both faces and their skeletons meet at its midpoint (SkeletonOptions::join_cuts), so these columns differ little from the others.
* **parts:** rows of kind `part`; **s/call:** wall time of the call (its output materialized into a temp table), mean over the towns.
* Over the towns: mean and cover weighted by measured length, p95 averaged, spike summed and divided by the summed junctions.

**score = mean + p95/2 + spike/junction/10** (all in metres, smaller is better). The mean says how far the split line is from the centreline on a typical metre; p95 is the tail (halved, because much of the tail is the spikes counted again in the third term); a spike of 10 m per junction costs as much as 1 m of mean distance. With the typical magnitudes here the three terms are of the same order. *score, no cuts* is the same formula on the no-cuts columns. Sorted by score; the best row is in bold.

TXT
  echo "| # | junctions | steiner_spacing | false2_max_area | mean | p95 | spike/junction | false m/town | cover | mean, no cuts | p95, no cuts | spike/junction, no cuts | parts | s/call | score | score, no cuts |"
  echo "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  "${P[@]}" <<'SQL'
WITH a AS (
  SELECT junctions, steiner_spacing, false2_max_area,
         sum(mean_d * used_m) / sum(used_m) AS mean, avg(p95_d) AS p95,
         sum(spike_m) / sum(n_junctions) AS spike, avg(false_m) AS false_m,
         sum(cover * used_m) / sum(used_m) AS cover,
         sum(mean_nc_d * used_nc_m) / sum(used_nc_m) AS mean_nc, avg(p95_nc_d) AS p95_nc,
         sum(spike_nc_m) / sum(n_junctions) AS spike_nc,
         avg(n_parts) AS parts, avg(seconds) AS secs
  FROM skb.result GROUP BY 1, 2, 3),
s AS (SELECT *, mean + p95 / 2 + spike / 10 AS score, mean_nc + p95_nc / 2 + spike_nc / 10 AS score_nc FROM a),
r AS (SELECT *, row_number() OVER (ORDER BY score, score_nc, junctions, steiner_spacing, false2_max_area) AS rk,
             rank() OVER (ORDER BY score_nc) AS rk_nc FROM s)
SELECT '| ' || concat_ws(' | ',
       CASE WHEN rk = 1 THEN '**' || rk || '**' ELSE rk::text END,
       CASE WHEN rk = 1 THEN '**' || junctions || '**' ELSE junctions END,
       steiner_spacing, false2_max_area,
       to_char(mean, 'FM990.000'), to_char(p95, 'FM990.00'), to_char(spike, 'FM9990.0'), to_char(false_m, 'FM999990'),
       to_char(100 * cover, 'FM990.0') || ' %',
       to_char(mean_nc, 'FM990.000'), to_char(p95_nc, 'FM990.00'), to_char(spike_nc, 'FM9990.0'),
       to_char(parts, 'FM999990'), to_char(secs, 'FM990.00'),
       CASE WHEN rk = 1 THEN '**' || to_char(score, 'FM990.000') || '**' ELSE to_char(score, 'FM990.000') END,
       CASE WHEN rk_nc = 1 THEN '**' || to_char(score_nc, 'FM990.000') || '** (best)' ELSE to_char(score_nc, 'FM990.000') END)
       || ' |'
FROM r ORDER BY rk;
SQL
} >"$out"

# ------------------------------------------------------------ 2. Cambridge
if [ "$cambridge" = 1 ]; then
  echo "skeleton: loading Cambridge"
  loaders/load.sh cambridge cambridge >"$dir/cambridge-load.log" 2>&1 || { cat "$dir/cambridge-load.log"; exit 1; }
  # seconds of one statement on a fresh connection
  timed() {
    printf '%s\n' "SELECT extract(epoch FROM clock_timestamp()) AS t0 \\gset" "$1" \
      "SELECT round((extract(epoch FROM clock_timestamp()) - :t0)::numeric, 2)" | "${P[@]}" -f - | tail -1
  }
  n_infra=$("${P[@]}" -c "SELECT count(*) FROM ppc_faces('cambridge.edges', 'cambridge.parcels') WHERE is_infrastructure")
  t_m1=$(timed "SELECT count(*) FROM ppc_faces('cambridge.edges', 'cambridge.parcels');")
  t_def=$(timed "SELECT count(*) FROM ppc_skeletonize('cambridge.edges', 'cambridge.parcels');")
  t_s15=$(timed "SELECT count(*) FROM ppc_skeletonize('cambridge.edges', 'cambridge.parcels', steiner_spacing => 15);")
  defaults=$("${P[@]}" -c "SELECT string_agg(a, ', ') FROM regexp_split_to_table(pg_get_function_arguments('ppc_skeletonize(regclass, regclass, name, name, name, name, name, float8, float8, text[], float8, float8, text, text, boolean, boolean, geometry, float8, text)'::regprocedure), ', ') a WHERE a ~ '^(steiner_spacing|false2_max_area|junctions|branches) '" | sed -E 's/ (double precision|text) DEFAULT / = /g; s/::text//g')
  t_road=$(timed "SELECT count(*) FROM ppc_skeletonize('cambridge.edges', 'cambridge.parcels', infrastructure_codes => ARRAY['41']);")
  read -r n_seg n_br n_parts len < <("${P[@]}" -F' ' -c "SELECT count(*) FILTER (WHERE kind = 'skeleton'), count(*) FILTER (WHERE kind = 'branch'), count(*) FILTER (WHERE kind = 'part'), round(sum(ST_Length(geom)) FILTER (WHERE kind = 'skeleton')) FROM ppc_skeletonize('cambridge.edges', 'cambridge.parcels')")
  read -r n_road pts_road < <("${P[@]}" -F' ' -c "SELECT count(*), sum(ST_NPoints(geom)) FROM cambridge.parcel_polygons WHERE ml = 'ROAD'")
  {
    echo
    echo "## 2. Speed on Cambridge"
    echo
    echo "\`loaders/load.sh cambridge\`: $("${P[@]}" -c "SELECT count(*) FROM cambridge.parcels") parcels, $n_infra infrastructure faces (ROAD = culture 41 and RR = 44), $n_road ROAD polygons with $pts_road points in \`cambridge.parcel_polygons\` (\`ml = 'ROAD'\`). Each call on a fresh connection, \`SELECT count(*) FROM ...\`."
    echo
    echo "* \`ppc_skeletonize('cambridge.edges', 'cambridge.parcels')\` (defaults as installed: $defaults; M1 included): **$t_def s**; $n_seg skeleton segments ($len m), $n_br branches, $n_parts parts."
    echo "* the same with \`steiner_spacing => 15\`: $t_s15 s."
    echo "* the same with \`infrastructure_codes => ARRAY['41']\` (ROAD faces only): $t_road s."
    echo "* of which M1: \`ppc_faces('cambridge.edges', 'cambridge.parcels')\` alone takes $t_m1 s."
  } >>"$out"
  if [ "$have_sfcgal" = 1 ]; then
    # ppc on the same subset: a view in which only the chosen ROAD parcels are infrastructure
    "${P[@]}" <<SQL
CREATE TABLE skb.sf_sel AS SELECT parcel_id, geom FROM cambridge.parcel_polygons WHERE ml = 'ROAD' AND ST_NPoints(geom) <= $sfmax;
CREATE VIEW skb.cambridge_subset AS
  SELECT p.parcel_id, p.geom, CASE WHEN p.parcel_id IN (SELECT parcel_id FROM skb.sf_sel) THEN p.culture_code END AS culture_code, p.postcode
  FROM cambridge.parcels p;
CREATE TABLE skb.sf_time (parcel_id text, npoints int, seconds float8, length float8, note text);
SQL
    read -r n_sel pts_sel < <("${P[@]}" -F' ' -c "SELECT count(*), sum(ST_NPoints(geom)) FROM skb.sf_sel")
    t_sub=$(timed "SELECT count(*) FROM ppc_skeletonize('cambridge.edges', 'skb.cambridge_subset');")
    echo "skeleton: ST_ApproximateMedialAxis on $n_sel Cambridge ROAD polygons ($pts_sel points)"
    "${P[@]}" <<'SQL'
DO $$
DECLARE
  r record; t0 timestamptz; len float8; note text;
BEGIN
  FOR r IN SELECT parcel_id, geom FROM skb.sf_sel ORDER BY ST_NPoints(geom) LOOP
    t0 := clock_timestamp(); note := '';
    BEGIN
      len := ST_Length(ST_ApproximateMedialAxis(r.geom));
    EXCEPTION WHEN others THEN
      -- e.g. "straight skeleton of Polygon with point touching rings is not
      -- implemented": retry with the rings pulled apart by 1 mm
      note := 'failed (' || SQLERRM || '); retried on ST_Buffer(geom, -0.001, join=mitre)';
      len := ST_Length(ST_ApproximateMedialAxis(ST_Buffer(r.geom, -0.001, 'join=mitre')));
    END;
    INSERT INTO skb.sf_time VALUES (r.parcel_id, ST_NPoints(r.geom), extract(epoch FROM clock_timestamp() - t0), len, note);
  END LOOP;
END
$$;
SQL
    {
      echo "* PostGIS SFCGAL \`ST_ApproximateMedialAxis\` (extension \`postgis_sfcgal\`, shipped by Debian's \`postgresql-15-postgis-3\`) on the $n_sel ROAD polygons with at most $sfmax points ($pts_sel points): **$("${P[@]}" -c "SELECT round(sum(seconds)::numeric, 2) FROM skb.sf_time") s**, lines only (no split into parts, no branches); per polygon: $("${P[@]}" -c "SELECT string_agg(format('%s points %s s%s', npoints, round(seconds::numeric, 2), CASE WHEN note <> '' THEN ' (' || note || ')' ELSE '' END), '; ' ORDER BY npoints) FROM skb.sf_time")."
      echo "* ppc on the same $n_sel ROAD faces (the other parcels not infrastructure, M1 of the whole city included): **$t_sub s**, lines and the split."
      echo "* Not run with SFCGAL: $("${P[@]}" -c "SELECT coalesce(string_agg(ST_NPoints(geom)::text, ', ' ORDER BY ST_NPoints(geom)), 'none') FROM cambridge.parcel_polygons WHERE ml = 'ROAD' AND ST_NPoints(geom) > $sfmax") points (PPC_SKEL_SFCGAL_MAX_POINTS=$sfmax); SFCGAL's time grows far faster than linearly (a manual run on the 6,149-point polygon, which also needs the ST_Buffer retry, took 193 s on a busy machine)."
    } >>"$out"
  else
    echo "* SFCGAL: extension postgis_sfcgal not available (on Debian it comes with postgresql-15-postgis-3)." >>"$out"
  fi
fi
echo >>"$out"
echo "Total run time: $(( $(date +%s) - t_start )) s." >>"$out"
cat "$out"
