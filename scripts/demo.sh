#!/usr/bin/env bash
# `make demo`: builds and installs ppc, starts (or reuses) a throwaway
# cluster, generates a town of about 2,000 parcels, builds its postal code
# map and, for comparison, the Voronoi baseline's; prints how many buildings
# and addressed parcels each cuts and writes pictures of the result (SVG and
# PNG) to out/demo/, among them the generalized 5-position map (coarse.png).
# Needs nothing from ../shared.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
parcels=${PPC_DEMO_PARCELS:-2000}
seed=${PPC_DEMO_SEED:-1}
scripts/build.sh
scripts/install.sh >/dev/null
dir=${PPC_DEMO_CLUSTER:-/tmp/ppc-demo-pg}
if [ -f "$dir/env" ] && (. "$dir/env"; psql -qXAt -c "SELECT 1" >/dev/null 2>&1); then
  echo "demo: reusing the cluster in $dir"
else
  scripts/pgtmp.sh stop "$dir" >/dev/null 2>&1 || true
  PGTMP_PORT=${PGTMP_PORT:-5496} scripts/pgtmp.sh start "$dir" >/dev/null
  echo "demo: started a throwaway cluster in $dir (stop it with: scripts/pgtmp.sh stop $dir)"
fi
# shellcheck disable=SC1091
. "$dir/env"
psql -qXAt -c "SELECT 1 FROM pg_database WHERE datname = 'ppc_demo'" | grep -q 1 || psql -qX -c "CREATE DATABASE ppc_demo"
export PGDATABASE=ppc_demo
psql -qX -c "DROP EXTENSION IF EXISTS ppc CASCADE" -c "CREATE EXTENSION ppc CASCADE" 2>/dev/null
echo "demo: generating a town of about $parcels parcels (seed $seed)"
build/ppc_gentown --parcels "$parcels" --seed "$seed" --prefix town | psql -qX -v ON_ERROR_STOP=1 >/dev/null
psql -X -v ON_ERROR_STOP=1 <<'SQL'
\pset footer off
SELECT count(*) AS regions, sum(n_parts) AS parts, round(avg(q)::numeric, 3) AS mean_region_q
FROM ppc_build_map('town_edges', 'town_parcels', 'demo');
SELECT name, round(q::numeric, 4) AS map_q, (stats->>'faces')::int AS parcels,
       (stats->>'infrastructure_parts')::int AS infrastructure_parts, (stats->>'regions')::int AS regions,
       round((stats->>'seconds_build')::numeric, 2) AS seconds_before_storing
FROM ppc.map WHERE name = 'demo';
SELECT postcode, (ppc_locate(ST_PointOnSurface(geom), 'demo')).postcode AS located_back
FROM ppc.map_region WHERE map = 'demo' ORDER BY region_id LIMIT 3;
SQL
# the common existing method, side by side: Voronoi cells of the address
# points merged per postcode, clipped to the same outline
psql -X -v ON_ERROR_STOP=1 <<'SQL'
\pset footer off
SELECT count(*) AS voronoi_regions
FROM ppc_voronoi_map('town_parcels', (SELECT ST_Union(geom) FROM ppc.map_region WHERE map = 'demo'), 'demo_voronoi');
SELECT m.map_name AS map, b.n_buildings, b.n_cut AS buildings_cut, round((100 * b.share)::numeric, 2) AS percent_cut
FROM (VALUES ('demo'), ('demo_voronoi')) AS m(map_name), ppc_buildings_cut(m.map_name, 'town_buildings') AS b;
SQL
mkdir -p out/demo
demo/render.sh --map demo --stages out/demo/town
demo/render.sh --map 'demo_voronoi' out/demo/voronoi
# side by side (same colour per postcode in both)
w=$(sed -n 's/.*<svg [^>]*width="\([0-9]*\)".*/\1/p' out/demo/town-map.svg | head -1)
h=$(sed -n 's/.*<svg [^>]*height="\([0-9]*\)".*/\1/p' out/demo/town-map.svg | head -1)
cat >out/demo/ppc-vs-voronoi.svg <<SVG
<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="$((2 * w + 40))" height="$((h + 60))">
<rect width="100%" height="100%" fill="#fff"/>
<text x="$((w / 2))" y="40" font-family="sans-serif" font-size="36" text-anchor="middle">ppc</text>
<text x="$((w + 40 + w / 2))" y="40" font-family="sans-serif" font-size="36" text-anchor="middle">Voronoi of the address points</text>
<image x="0" y="60" width="$w" height="$h" xlink:href="town-map.png"/>
<image x="$((w + 40))" y="60" width="$w" height="$h" xlink:href="voronoi-map.png"/>
</svg>
SVG
(cd out/demo && rsvg-convert -w 1600 ppc-vs-voronoi.svg -o ppc-vs-voronoi.png)
# the generalized 5-position map (paper Figure 17), before and after
demo/coarse.sh --map demo --positions 5 --tolerance 10 out/demo/coarse >/dev/null
echo "demo: pictures are in $top/out/demo/"
