#!/usr/bin/env bash
# A picture of a generalized map (paper Figure 17), before and after:
# left the map's regions coloured by their coarse code (the exact dissolve,
# every 6-position boundary drawn thin), right ppc_coarse_regions with a
# tolerance (each shared boundary simplified once). SVG made with SQL, PNG
# with rsvg-convert.
#
#   demo/coarse.sh [--map NAME] [--positions N] [--tolerance M] OUTPUT_PREFIX
#
# Connects with the usual libpq variables. Writes OUTPUT_PREFIX.svg and
# OUTPUT_PREFIX.png and prints their paths.
set -euo pipefail
map=default positions=5 tolerance=10 prefix=''
while [ $# -gt 0 ]; do
  case "$1" in
    --map) map=${2:?--map needs a name}; shift 2 ;;
    --positions) positions=${2:?--positions needs a number}; shift 2 ;;
    --tolerance) tolerance=${2:?--tolerance needs metres}; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "coarse.sh: unknown option $1" >&2; exit 2 ;;
    *) prefix=$1; shift ;;
  esac
done
[ -n "$prefix" ] || { echo "coarse.sh: OUTPUT_PREFIX missing" >&2; exit 2; }
[[ $positions =~ ^[1-6]$ ]] || { echo "coarse.sh: --positions must be 1 to 6" >&2; exit 2; }
[[ $tolerance =~ ^[0-9]+(\.[0-9]+)?$ ]] || { echo "coarse.sh: --tolerance must be a number of metres" >&2; exit 2; }
command -v rsvg-convert >/dev/null || { echo "coarse.sh: rsvg-convert not found (Debian package librsvg2-bin)" >&2; exit 1; }
mkdir -p "$(dirname "$prefix")"
psql -X -q -At -v ON_ERROR_STOP=1 -v map="$map" -v pos="$positions" -v tol="$tolerance" >"$prefix.svg" <<'SQL'
SET client_min_messages = warning;
CREATE TEMP TABLE fine AS
  SELECT (SELECT min(left(pc, :pos)) FROM unnest(r.postcodes) pc) AS code, r.geom FROM ppc_map_regions(:'map') r;
CREATE TEMP TABLE coarse AS SELECT * FROM ppc_coarse_regions(:'map', :pos, :tol);
CREATE TEMP TABLE box AS
  SELECT ST_XMin(e) AS x0, ST_YMin(e) AS y0, ST_XMax(e) - ST_XMin(e) AS w, ST_YMax(e) - ST_YMin(e) AS h
  FROM (SELECT ST_Extent(geom)::box2d AS e FROM fine) x;
-- a colour per code, the same in both panels
CREATE TEMP TABLE colour AS
  SELECT code, format('hsl(%s,%s%%,%s%%)', (abs(hashtext(coalesce(code, ''))) % 360), 45 + abs(hashtext(code || 's')) % 30,
                      62 + abs(hashtext(code || 'l')) % 18) AS fill
  FROM (SELECT DISTINCT code FROM fine) c;
WITH px AS (SELECT 760.0 AS pw, round(760.0 * h / w) AS ph FROM box),
panel AS (
  SELECT 0 AS k, format('%s regions of 6 positions, coloured by their %s-position code', (SELECT count(*) FROM fine), :pos) AS title,
         string_agg(format('<path d="%s" fill="%s" stroke="#ffffff" stroke-width="%s"/>', ST_AsSVG(f.geom, 0, 2),
                           coalesce(c.fill, '#dddddd'), (SELECT w FROM box) / 760.0 * 0.8), '' ORDER BY f.code) AS body,
         (SELECT sum(ST_NPoints(geom)) FROM fine) AS vertices
  FROM fine f LEFT JOIN colour c ON c.code IS NOT DISTINCT FROM f.code
  UNION ALL
  SELECT 1, format('ppc_coarse_regions(map, %s, tolerance => %s m): %s codes', :pos, :tol, (SELECT count(*) FROM coarse)),
         string_agg(format('<path d="%s" fill="%s" stroke="#333333" stroke-width="%s" stroke-linejoin="round"/>', ST_AsSVG(g.geom, 0, 2),
                           coalesce(c.fill, '#dddddd'), (SELECT w FROM box) / 760.0 * 1.2), '' ORDER BY g.postcode),
         (SELECT sum(ST_NPoints(geom)) FROM coarse)
  FROM coarse g LEFT JOIN colour c ON c.code IS NOT DISTINCT FROM g.postcode)
SELECT format('<svg xmlns="http://www.w3.org/2000/svg" width="%s" height="%s" font-family="sans-serif" font-size="15">',
              2 * px.pw + 60, px.ph + 70) ||
       '<rect width="100%" height="100%" fill="#ffffff"/>' ||
       string_agg(format('<text x="%s" y="24">%s</text><text x="%s" y="44" fill="#555555" font-size="13">%s vertices</text>' ||
                         '<svg x="%s" y="56" width="%s" height="%s" viewBox="%s %s %s %s">%s</svg>',
                         20 + p.k * (px.pw + 20), p.title, 20 + p.k * (px.pw + 20), p.vertices,
                         20 + p.k * (px.pw + 20), px.pw, px.ph, b.x0, -(b.y0 + b.h), b.w, b.h, p.body), '' ORDER BY p.k) ||
       '</svg>'
FROM panel p, px, box b GROUP BY px.pw, px.ph;
SQL
rsvg-convert -w 1600 "$prefix.svg" -o "$prefix.png"
echo "$prefix.svg"
echo "$prefix.png"
