-- Partitioned builds (docs/partitioned.md; issue 17): M1 and M2 per
-- partition of the parcels, each on the edges of its halo box, stitched into
-- the serial build's faces (src/pg/partition.c, src/core/partition.cpp).

-- One partition: ppc_build_map's arguments with the partition's parcel ids
-- in place of the map name, then the frame (x0, y0, x1, y1), its open sides
-- and the whole input's smallest coordinates (for the origin).
CREATE FUNCTION _ppc_partition_faces(
  edges regclass, parcels regclass, own text[],
  edge_geom_column name, parcel_id_column name, location_column name, culture_column name, postcode_column name,
  snap float8, arc_tolerance float8, infrastructure_codes text[],
  steiner_spacing float8, false2_max_area float8, junctions text, branches text,
  branches_at_postcode_boundaries_only boolean, skeletonize boolean, two_phase boolean, split_multi boolean,
  extent geometry, gap_area float8, stray_points text, unreachable text,
  frame float8[], open_sides integer, origin_x float8, origin_y float8)
RETURNS TABLE(kind text, parcel_id text, culture_code text, postcodes text[], is_infrastructure boolean,
              origin text, area float8, key float8[], m1_key float8[], geom geometry, walk float8[])
AS 'MODULE_PATHNAME', 'ppc_partition_faces' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- The stitch's M3 and M4 (src/pg/stitch.c): the stitched faces of a table
-- (face_id, source_face_id, parcel_id, postcodes, is_infrastructure, walk)
-- with the whole input's SRID, snap and origin coordinates. Rows: 'face'
-- (id, postcodes, iteration, q, region_id) and 'region' (id, postcodes, q,
-- the counts, area, geom).
CREATE FUNCTION _ppc_stitch_map(faces regclass, srid integer, snap float8, origin_x float8, origin_y float8,
                                unreachable text)
RETURNS TABLE(kind text, id integer, postcodes text[], iteration integer, q float8, region_id integer,
              n_faces integer, n_addressed integer, n_assigned integer, n_parts integer, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_stitch_map' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- M1 and M2 per partition, stitched into pg_temp._ppc_stitched: the
-- serial build's faces (ids, parcels, M1 face ids, geometry byte for byte)
-- with the partition that built each and their walks. No partition build
-- holds more than its parcels' halo: the box around its parcels' points
-- grown by `halo` metres and further, where a face of its own reaches out
-- of the box (for an infrastructure face: until every face touching it
-- lies inside too). Returns the origin's coordinates and the SRID.
CREATE FUNCTION _ppc_partition_build(
  edges regclass, parcels regclass, partition_column name, halo float8 DEFAULT 100,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore')
RETURNS TABLE(out_x float8, out_y float8, out_srid integer)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  d record;          -- the whole input's box
  srid integer;
  v text;
  own text[];
  b float8[];        -- the halo box: x0, y0, x1, y1
  nb record;
  open_sides integer;
  n_attempt integer;
  n_parts integer := 0;
  n_total integer;
  pass integer := 0;
  ox float8;         -- the coordinates whose block is the origin
  oy float8;
  t0 timestamptz := pg_catalog.clock_timestamp();
  t1 timestamptz;
  found_null boolean;
BEGIN
  IF partition_column IS NULL THEN
    RAISE EXCEPTION 'ppc: partition_column must not be NULL'
      USING HINT = 'Name the column of the parcels that says which partition each parcel is in, e.g. ''gemeente''.';
  END IF;
  IF halo IS NULL OR NOT halo > 0 OR halo = 'Infinity'::float8 OR halo = 'NaN'::float8 THEN
    RAISE EXCEPTION 'ppc: halo must be a positive number of metres' USING HINT = 'The default is 100.';
  END IF;
  IF snap IS NULL OR NOT snap > 0 THEN
    RAISE EXCEPTION 'ppc: snap must be a positive number of metres' USING HINT = 'The default is 0.001 (1 mm).';
  END IF;
  IF parcels IS NULL OR edges IS NULL THEN
    RAISE EXCEPTION 'ppc: the edges and parcels tables must not be NULL'
      USING HINT = 'Pass the table of boundary polylines and the table of parcels.';
  END IF;
  PERFORM 1 FROM pg_catalog.pg_attribute a
   WHERE a.attrelid = parcels AND a.attname = partition_column AND a.attnum > 0 AND NOT a.attisdropped;
  IF NOT FOUND THEN
    RAISE EXCEPTION 'ppc: table % has no column %', parcels, pg_catalog.quote_ident(partition_column)
      USING HINT = 'partition_column names a column of the parcels table.';
  END IF;
  EXECUTE pg_catalog.format('SELECT %I::text, true FROM %s WHERE %I IS NULL LIMIT 1',
                            parcel_id_column, parcels, partition_column) INTO v, found_null;
  IF found_null THEN
    RAISE EXCEPTION 'ppc: parcel % has no partition (% is NULL)', v, pg_catalog.quote_ident(partition_column)
      USING HINT = 'Every parcel must be in a partition: give it a value, or pass a view without it.';
  END IF;
  -- the whole input's box (and the origin every partition builds with)
  EXECUTE pg_catalog.format(
    'SELECT ST_XMin(e) AS x0, ST_YMin(e) AS y0, ST_XMax(e) AS x1, ST_YMax(e) AS y1, s AS srid '
    'FROM (SELECT ST_Extent(%1$I)::box2d AS e, pg_catalog.min(ST_SRID(%1$I)) AS s FROM %2$s) t',
    edge_geom_column, edges) INTO d;
  IF d.x0 IS NULL THEN
    RAISE EXCEPTION 'ppc: table % (edges) is empty', edges USING HINT = 'Pass the table of parcel boundary polylines.';
  END IF;
  srid := d.srid;
  IF extent IS NOT NULL THEN
    d.x0 := least(d.x0, ST_XMin(extent)); d.y0 := least(d.y0, ST_YMin(extent));
    d.x1 := greatest(d.x1, ST_XMax(extent)); d.y1 := greatest(d.y1, ST_YMax(extent));
  END IF;

  ox := d.x0;
  oy := d.y0;
  IF pg_catalog.to_regclass('pg_temp._ppc_part_rows') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_part_rows;
  END IF;
  CREATE TEMP TABLE _ppc_part_rows(part text, attempt integer, kind text, parcel_id text, culture_code text,
                                   postcodes text[], is_infrastructure boolean, origin text, area float8,
                                   key float8[], m1_key float8[], geom geometry, walk float8[]);

  EXECUTE pg_catalog.format('SELECT pg_catalog.count(DISTINCT %I) FROM %s', partition_column, parcels) INTO n_total;
  LOOP
    pass := pass + 1;
    n_parts := 0;
    TRUNCATE pg_temp._ppc_part_rows;
    FOR v, own IN EXECUTE pg_catalog.format(
        'SELECT %1$I::text AS v, pg_catalog.array_agg(%2$I::text) FROM %3$s GROUP BY 1 ORDER BY (%1$I::text) COLLATE "C"',
        partition_column, parcel_id_column, parcels)
    LOOP
      t1 := pg_catalog.clock_timestamp();
      EXECUTE pg_catalog.format(
        'SELECT ST_XMin(e) AS x0, ST_YMin(e) AS y0, ST_XMax(e) AS x1, ST_YMax(e) AS y1 '
        'FROM (SELECT ST_Extent(%1$I)::box2d AS e FROM %2$s WHERE %3$I::text = $1) t',
        location_column, parcels, partition_column) INTO nb USING v;
      IF nb.x0 IS NULL THEN
        -- no located parcel: nothing to own (its parcels are parcels_outside)
        CONTINUE;
      END IF;
      b := ARRAY[nb.x0 - halo, nb.y0 - halo, nb.x1 + halo, nb.y1 + halo];
      n_attempt := 0;
      LOOP
        n_attempt := n_attempt + 1;
        PERFORM _ppc_partition_run(edges, parcels, v, n_attempt, own, b, ARRAY[d.x0, d.y0, d.x1, d.y1, ox, oy], srid, edge_geom_column,
                                       parcel_id_column, location_column, culture_column, postcode_column, snap,
                                       arc_tolerance, infrastructure_codes, steiner_spacing, false2_max_area,
                                       junctions, branches, branches_at_postcode_boundaries_only, skeletonize,
                                       extent, gap_area, stray_points);
        SELECT pg_catalog.min(r.key[1]) AS x0, pg_catalog.min(r.key[2]) AS y0,
               pg_catalog.max(r.key[3]) AS x1, pg_catalog.max(r.key[4]) AS y1
          INTO nb FROM pg_temp._ppc_part_rows r WHERE r.part = v AND r.attempt = n_attempt AND r.kind = 'need';
        EXIT WHEN nb.x0 IS NULL;
        IF b[1] < d.x0 AND b[2] < d.y0 AND b[3] > d.x1 AND b[4] > d.y1 THEN
          RAISE EXCEPTION 'ppc: internal error: partition % still misses faces with the whole input in its halo', v
            USING HINT = 'Please report this with the input that causes it.';
        END IF;
        DELETE FROM pg_temp._ppc_part_rows r WHERE r.part = v AND r.attempt = n_attempt;
        -- The faces it missed reach the frame (their boxes end there): the
        -- sides they reach move out by half the box or the halo, whichever
        -- is more (a face far longer than the box is reached in a few
        -- steps); the other sides stay.
        b := ARRAY[CASE WHEN nb.x0 <= b[1] + 2 * snap THEN b[1] - greatest(halo, (b[3] - b[1]) / 2) ELSE b[1] END,
                   CASE WHEN nb.y0 <= b[2] + 2 * snap THEN b[2] - greatest(halo, (b[4] - b[2]) / 2) ELSE b[2] END,
                   CASE WHEN nb.x1 >= b[3] - 2 * snap THEN b[3] + greatest(halo, (b[3] - b[1]) / 2) ELSE b[3] END,
                   CASE WHEN nb.y1 >= b[4] - 2 * snap THEN b[4] + greatest(halo, (b[4] - b[2]) / 2) ELSE b[4] END];
      END LOOP;
      n_parts := n_parts + 1;
      RAISE NOTICE 'ppc: partition % (% of %) built: % face%, halo %x% m after % attempt% (% s; ETA % s)', v,
        n_parts, n_total,
        (SELECT pg_catalog.count(*) FROM pg_temp._ppc_part_rows r WHERE r.part = v AND r.kind = 'face'),
        CASE WHEN (SELECT pg_catalog.count(*) FROM pg_temp._ppc_part_rows r WHERE r.part = v AND r.kind = 'face') = 1
             THEN '' ELSE 's' END,
        pg_catalog.round((b[3] - b[1])::numeric), pg_catalog.round((b[4] - b[2])::numeric), n_attempt,
        CASE WHEN n_attempt = 1 THEN '' ELSE 's' END,
        pg_catalog.round(EXTRACT(epoch FROM pg_catalog.clock_timestamp() - t1)::numeric, 2),
        pg_catalog.round((EXTRACT(epoch FROM pg_catalog.clock_timestamp() - t0) / n_parts
                          * (n_total - n_parts))::numeric, 1);
    END LOOP;
    -- The serial build's origin is the block below its smallest coordinate
    -- after dangling edges are removed: the smallest vertex of all faces
    -- (without extent; with one, edges outside it count too). When only
    -- dangling edges reached into a lower block, build again from there.
    EXIT WHEN extent IS NOT NULL OR pass > 1;
    SELECT pg_catalog.min(ST_XMin(r.geom)) AS x0, pg_catalog.min(ST_YMin(r.geom)) AS y0
      INTO nb FROM pg_temp._ppc_part_rows r WHERE r.kind = 'face';
    EXIT WHEN nb.x0 IS NULL
      OR (pg_catalog.floor(pg_catalog.round(nb.x0 / snap) / 1e6) = pg_catalog.floor(pg_catalog.round(ox / snap) / 1e6)
          AND pg_catalog.floor(pg_catalog.round(nb.y0 / snap) / 1e6) = pg_catalog.floor(pg_catalog.round(oy / snap) / 1e6));
    RAISE NOTICE 'ppc: only dangling edges reach into a lower kilometre block than the faces: the partitions again with the origin below (%, %)', nb.x0, nb.y0;
    ox := nb.x0;
    oy := nb.y0;
  END LOOP;

  RAISE NOTICE 'ppc: % partition% stitched (% s)', n_parts, CASE WHEN n_parts = 1 THEN '' ELSE 's' END,
    pg_catalog.round(EXTRACT(epoch FROM pg_catalog.clock_timestamp() - t0)::numeric, 2);
  -- The stitch: each face once (a face without parcel comes from every
  -- build that had it complete, the same bytes), numbered in the order of
  -- assign_face_ids (src/core/output.cpp): the M1 faces by their keys, the
  -- faces and parts by theirs.
  IF pg_catalog.to_regclass('pg_temp._ppc_stitched') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_stitched;
  END IF;
  CREATE TEMP TABLE _ppc_stitched AS
  WITH f AS (
    SELECT DISTINCT ON (r.parcel_id, r.key) r.*
      FROM pg_temp._ppc_part_rows r WHERE r.kind = 'face'
     ORDER BY r.parcel_id, r.key, r.part COLLATE "C"
  ), m1 AS (
    SELECT k.parcel_id, k.m1_key,
           pg_catalog.row_number() OVER (ORDER BY k.parcel_id IS NULL, k.parcel_id COLLATE "C",
                                         k.m1_key[1], k.m1_key[2], k.m1_key[3], k.m1_key[4], k.m1_key[5]) AS id
      FROM (SELECT DISTINCT f.parcel_id, f.m1_key FROM f) k
  )
  SELECT pg_catalog.row_number() OVER (ORDER BY f.parcel_id IS NULL, f.parcel_id COLLATE "C",
                                       f.key[1], f.key[2], f.key[3], f.key[4], f.key[5])::integer AS face_id,
         f.parcel_id, m1.id::integer AS source_face_id, f.origin, f.culture_code, f.postcodes, f.is_infrastructure,
         f.area, f.part AS partition_value, f.geom, f.walk
    FROM f JOIN m1 ON m1.parcel_id IS NOT DISTINCT FROM f.parcel_id AND m1.m1_key = f.m1_key;
  TRUNCATE pg_temp._ppc_part_rows;
  RETURN QUERY SELECT ox, oy, srid;
END
$ppc$;

-- The faces of M1 and M2 built per partition and stitched: the serial
-- build's faces (ids, parcels, M1 face ids, geometry byte for byte), with
-- the partition that built each (_ppc_partition_build).
CREATE FUNCTION ppc_partition_faces(
  edges regclass, parcels regclass, partition_column name, halo float8 DEFAULT 100,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore')
RETURNS TABLE(face_id integer, parcel_id text, source_face_id integer, origin text, culture_code text,
              postcodes text[], is_infrastructure boolean, area float8, partition_value text, geom geometry)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
BEGIN
  PERFORM _ppc_partition_build(edges, parcels, partition_column, halo, edge_geom_column, parcel_id_column,
                               location_column, culture_column, postcode_column, snap, arc_tolerance,
                               infrastructure_codes, steiner_spacing, false2_max_area, junctions, branches,
                               branches_at_postcode_boundaries_only, skeletonize, extent, gap_area, stray_points);
  RETURN QUERY SELECT s.face_id, s.parcel_id, s.source_face_id, s.origin, s.culture_code, s.postcodes,
                      s.is_infrastructure, s.area, s.partition_value, s.geom
                 FROM pg_temp._ppc_stitched s ORDER BY s.face_id;
END
$ppc$;
COMMENT ON FUNCTION ppc_partition_faces(regclass, regclass, name, float8, name, name, name, name, name, float8,
                                        float8, text[], float8, float8, text, text, boolean, boolean, geometry,
                                        float8, text) IS
'M1 and M2 per partition of the parcels (partition_column), each on its halo of edges, stitched into the faces of the serial build (docs/partitioned.md)';

-- M1 to M4 per partition and over the seams: the map of ppc_build_map with
-- the same arguments, its regions byte for byte (docs/partitioned.md). The
-- stitch (_ppc_stitch_map) matches the stitched faces' halfedges into one
-- face graph and runs M3 and M4 on it; it holds the faces' boundaries, no
-- arrangement. Not stored yet: it returns the regions.
CREATE FUNCTION ppc_partition_map(
  edges regclass, parcels regclass, partition_column name, halo float8 DEFAULT 100,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore',
  unreachable text DEFAULT 'nearest')
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  o record;
  t0 timestamptz;
BEGIN
  IF unreachable IS NULL OR NOT (unreachable OPERATOR(pg_catalog.=) ANY (ARRAY['nearest', 'null'])) THEN
    RAISE EXCEPTION 'ppc: unreachable must be ''nearest'' or ''null'', got %', pg_catalog.quote_nullable(unreachable)
      USING HINT = '''nearest'' (the default): faces region growing cannot reach take the postcode of the nearest face with one; ''null'': they keep none.',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  SELECT * INTO o FROM _ppc_partition_build(edges, parcels, partition_column, halo, edge_geom_column,
                                            parcel_id_column, location_column, culture_column, postcode_column,
                                            snap, arc_tolerance, infrastructure_codes, steiner_spacing,
                                            false2_max_area, junctions, branches,
                                            branches_at_postcode_boundaries_only, skeletonize, extent, gap_area,
                                            stray_points);
  t0 := pg_catalog.clock_timestamp();
  IF pg_catalog.to_regclass('pg_temp._ppc_stitch_rows') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_stitch_rows;
  END IF;
  CREATE TEMP TABLE _ppc_stitch_rows AS
  SELECT * FROM _ppc_stitch_map('pg_temp._ppc_stitched'::regclass, o.out_srid, snap, o.out_x, o.out_y, unreachable);
  RAISE NOTICE 'ppc: M3 and M4 over the seams: % regions (% s)',
    (SELECT pg_catalog.count(*) FROM pg_temp._ppc_stitch_rows r WHERE r.kind = 'region'),
    pg_catalog.round(EXTRACT(epoch FROM pg_catalog.clock_timestamp() - t0)::numeric, 2);
  RETURN QUERY SELECT r.id, pg_catalog.array_to_string(r.postcodes, ','), r.postcodes, r.n_faces, r.n_addressed,
                      r.n_assigned, r.n_parts, r.q, r.area, r.geom
                 FROM pg_temp._ppc_stitch_rows r WHERE r.kind = 'region' ORDER BY r.id;
END
$ppc$;
COMMENT ON FUNCTION ppc_partition_map(regclass, regclass, name, float8, name, name, name, name, name, float8,
                                      float8, text[], float8, float8, text, text, boolean, boolean, geometry,
                                      float8, text, text) IS
'M1 to M4 per partition of the parcels (partition_column) and over the seams: the regions of the serial build''s map (docs/partitioned.md)';

-- One build of a partition's halo box b (x0, y0, x1, y1; grown to the
-- whole input's box d (x0, y0, x1, y1, then the coordinates whose block is
-- the origin) where it reaches past it: an open side) into
-- pg_temp._ppc_part_rows: the caller's edges and parcels through temporary
-- views of the box.
CREATE FUNCTION _ppc_partition_run(
  edges regclass, parcels regclass, part text, attempt integer, own text[], b float8[], d float8[], srid integer,
  edge_geom_column name, parcel_id_column name, location_column name, culture_column name, postcode_column name,
  snap float8, arc_tolerance float8, infrastructure_codes text[], steiner_spacing float8, false2_max_area float8,
  junctions text, branches text, branches_at_postcode_boundaries_only boolean, skeletonize boolean,
  extent geometry, gap_area float8, stray_points text)
RETURNS void LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  open_sides integer := 0;
  box geometry;
  ext geometry;
BEGIN
  -- A side past the whole input is open: faces reaching it are the map's
  -- outside. It lies strictly beyond every coordinate (by two grid units).
  IF b[1] <= d[1] THEN b[1] := d[1] - 2 * snap; open_sides := open_sides | 1; END IF;
  IF b[2] <= d[2] THEN b[2] := d[2] - 2 * snap; open_sides := open_sides | 2; END IF;
  IF b[3] >= d[3] THEN b[3] := d[3] + 2 * snap; open_sides := open_sides | 4; END IF;
  IF b[4] >= d[4] THEN b[4] := d[4] + 2 * snap; open_sides := open_sides | 8; END IF;
  -- on the grid, so that the frame is exactly where the core tests it
  b := ARRAY[pg_catalog.round(b[1] / snap) * snap, pg_catalog.round(b[2] / snap) * snap,
             pg_catalog.round(b[3] / snap) * snap, pg_catalog.round(b[4] / snap) * snap];
  box := ST_MakeEnvelope(b[1], b[2], b[3], b[4], srid);
  ext := CASE WHEN extent IS NULL THEN box ELSE ST_Intersection(extent, box) END;
  IF pg_catalog.to_regclass('pg_temp._ppc_part_edges') IS NOT NULL THEN
    DROP VIEW pg_temp._ppc_part_edges, pg_temp._ppc_part_parcels;
  END IF;
  EXECUTE pg_catalog.format('CREATE TEMP VIEW _ppc_part_edges AS SELECT * FROM %s WHERE %I && %L::geometry',
                            edges, edge_geom_column, box::text);
  EXECUTE pg_catalog.format('CREATE TEMP VIEW _ppc_part_parcels AS SELECT * FROM %s WHERE %I && %L::geometry',
                            parcels, location_column, box::text);
  INSERT INTO pg_temp._ppc_part_rows
  SELECT part, attempt, r.*
    FROM _ppc_partition_faces('pg_temp._ppc_part_edges'::regclass, 'pg_temp._ppc_part_parcels'::regclass, own,
                                  edge_geom_column, parcel_id_column, location_column, culture_column,
                                  postcode_column, snap, arc_tolerance, infrastructure_codes, steiner_spacing,
                                  false2_max_area, junctions, branches, branches_at_postcode_boundaries_only,
                                  skeletonize, false, false, ext, gap_area, stray_points, 'nearest', b,
                                  open_sides, d[5], d[6]) r;
END
$ppc$;
