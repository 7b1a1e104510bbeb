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
              origin text, area float8, key float8[], m1_key float8[], geom geometry, walk float8[], detail text)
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

-- The plan of a partitioned build, read from the input: its checks, the
-- whole input's box (and SRID) and the partitions with their parcel
-- counts, in "C" order. Runs where the input is: the caller's database, or
-- each data node (ppc_nodes_plan).
CREATE FUNCTION _ppc_partition_plan(edges regclass, parcels regclass, partition_column name, edge_geom_column name,
                                    parcel_id_column name, location_column name, extent geometry)
RETURNS TABLE(x0 float8, y0 float8, x1 float8, y1 float8, srid integer, parts text[], counts bigint[])
LANGUAGE plpgsql STABLE PARALLEL UNSAFE AS $ppc$
DECLARE
  d record;
  v text;
  found_null boolean;
BEGIN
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
  IF extent IS NOT NULL THEN
    d.x0 := least(d.x0, ST_XMin(extent)); d.y0 := least(d.y0, ST_YMin(extent));
    d.x1 := greatest(d.x1, ST_XMax(extent)); d.y1 := greatest(d.y1, ST_YMax(extent));
  END IF;

  RETURN QUERY EXECUTE pg_catalog.format(
    'SELECT $1, $2, $3, $4, $5, pg_catalog.array_agg(s.v ORDER BY s.v COLLATE "C"), '
    'pg_catalog.array_agg(s.n ORDER BY s.v COLLATE "C") '
    'FROM (SELECT %I::text AS v, pg_catalog.count(*) AS n FROM %s GROUP BY 1) s', partition_column, parcels)
    USING d.x0, d.y0, d.x1, d.y1, d.srid;
END
$ppc$;

-- M1 and M2 per partition, stitched into pg_temp._ppc_stitched: the
-- serial build's faces (ids, parcels, M1 face ids, geometry byte for byte)
-- with the partition that built each and their walks. No partition build
-- holds more than its parcels' halo: the box around its parcels' points
-- grown by `halo` metres and further, where a face of its own reaches out
-- of the box (for an infrastructure face: until every face touching it
-- lies inside too). Returns the origin's coordinates and the SRID.
CREATE FUNCTION _ppc_partition_build(
  edges regclass, parcels regclass, partition_column name, halo float8,
  edge_geom_column name, parcel_id_column name, location_column name, culture_column name,
  postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[],
  steiner_spacing float8, false2_max_area float8, junctions text,
  branches text, branches_at_postcode_boundaries_only boolean, skeletonize boolean,
  extent geometry, gap_area float8, stray_points text, workers integer, workers_conninfo text, cluster text)
RETURNS TABLE(out_x float8, out_y float8, out_srid integer, out_partitions integer)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  d record;          -- the whole input's box
  srid integer;
  nb record;
  parts text[];      -- the partitions, in "C" order, and their parcels
  counts bigint[];
  n_parts integer := 0;
  n_total integer;
  i integer;
  pass integer := 0;
  -- workers (dblink)
  dbl name;          -- dblink's schema
  conns text[];
  busy integer[];    -- per connection: the partition it builds, 0 idle
  sent timestamptz[];
  nxt integer;
  k integer;
  queue integer[];  -- the partitions by size, largest first (the last to finish is small)
  q text;
  rowtype text;
  ox float8;         -- the coordinates whose block is the origin
  oy float8;
  t0 timestamptz := pg_catalog.clock_timestamp();
  t1 timestamptz;
  isbusy integer;
BEGIN
  IF partition_column IS NULL THEN
    RAISE EXCEPTION 'ppc: partition_column must not be NULL'
      USING HINT = 'Name the column of the parcels that says which partition each parcel is in, e.g. ''gemeente''.';
  END IF;
  IF workers IS NULL OR workers < 1 OR workers > 64 THEN
    RAISE EXCEPTION 'ppc: workers must be 1 to 64, got %', coalesce(workers::text, 'NULL')
      USING HINT = 'The number of sessions that build partitions at once (dblink); 1, the default, builds them in this session.',
            ERRCODE = 'invalid_parameter_value';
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
  IF cluster IS NOT NULL AND workers > 1 THEN
    RAISE EXCEPTION 'ppc: workers and cluster exclude each other'
      USING HINT = 'With cluster the data nodes build the partitions in parallel; leave workers at 1.',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF cluster IS NULL THEN
    SELECT * INTO d FROM _ppc_partition_plan(edges, parcels, partition_column, edge_geom_column, parcel_id_column,
                                             location_column, extent);
  ELSE
    IF pg_catalog.to_regprocedure('ppc_nodes_plan(text,text,text,name,name,name,name,geometry)') IS NULL
       OR pg_catalog.to_regprocedure('ppc_nodes_build(text,text[],bigint[],text,text,name,double precision,double precision[],integer,name,name,name,name,name,double precision,double precision,text[],double precision,double precision,text,text,boolean,boolean,geometry,double precision,text)') IS NULL THEN
      RAISE EXCEPTION 'ppc: cluster => % needs the PL/Proxy functions ppc_nodes_plan and ppc_nodes_build', pg_catalog.quote_literal(cluster)
        USING HINT = 'On the coordinator: CREATE EXTENSION plproxy, a SERVER for the data nodes, then sql/plproxy/ppc_plproxy.sql (docs/partitioned.md).',
              ERRCODE = 'undefined_function';
    END IF;
    -- every node's view of the input: the box is the union, a partition's
    -- count is its home node's (the most any node sees)
    EXECUTE 'WITH n AS (SELECT * FROM ppc_nodes_plan($1, $2, $3, $4, $5, $6, $7, $8)), '
            'c AS (SELECT x.v, pg_catalog.max(x.k) AS k FROM n, ROWS FROM (pg_catalog.unnest(n.parts), pg_catalog.unnest(n.counts)) x(v, k) GROUP BY 1) '
            'SELECT pg_catalog.min(n.x0) AS x0, pg_catalog.min(n.y0) AS y0, pg_catalog.max(n.x1) AS x1, '
            'pg_catalog.max(n.y1) AS y1, pg_catalog.min(n.srid) AS srid, '
            '(SELECT pg_catalog.array_agg(c.v ORDER BY c.v COLLATE "C") FROM c) AS parts, '
            '(SELECT pg_catalog.array_agg(c.k ORDER BY c.v COLLATE "C") FROM c) AS counts FROM n'
      INTO d USING cluster, _ppc_qualified(edges), _ppc_qualified(parcels), partition_column, edge_geom_column,
                   parcel_id_column, location_column, extent;
    IF d.x0 IS NULL THEN
      RAISE EXCEPTION 'ppc: the data nodes of cluster % have no edges', pg_catalog.quote_literal(cluster)
        USING HINT = 'Load each node''s partitions (and their halos) into tables of the same names.';
    END IF;
  END IF;
  srid := d.srid;
  parts := d.parts;
  counts := d.counts;
  ox := d.x0;
  oy := d.y0;
  IF pg_catalog.to_regclass('pg_temp._ppc_part_rows') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_part_rows;
  END IF;
  CREATE TEMP TABLE _ppc_part_rows(part text, kind text, parcel_id text, culture_code text,
                                   postcodes text[], is_infrastructure boolean, origin text, area float8,
                                   key float8[], m1_key float8[], geom geometry, walk float8[], detail text);

  n_total := coalesce(pg_catalog.cardinality(parts), 0);
  IF workers > 1 THEN
    SELECT n.nspname INTO dbl FROM pg_catalog.pg_extension e JOIN pg_catalog.pg_namespace n ON n.oid = e.extnamespace
     WHERE e.extname = 'dblink';
    IF dbl IS NULL THEN
      RAISE EXCEPTION 'ppc: workers => % needs the extension dblink', workers
        USING HINT = 'CREATE EXTENSION dblink; (or build with workers => 1)', ERRCODE = 'feature_not_supported';
    END IF;
    IF EXISTS (SELECT 1 FROM pg_catalog.pg_class c WHERE c.oid IN (edges, parcels) AND c.relpersistence = 't') THEN
      RAISE EXCEPTION 'ppc: workers cannot read temporary tables'
        USING HINT = 'Workers are sessions of their own: pass tables or views they can read, committed, or build with workers => 1.',
              ERRCODE = 'feature_not_supported';
    END IF;
    workers := least(workers, greatest(n_total, 1));
    rowtype := pg_catalog.format('kind text, parcel_id text, culture_code text, postcodes text[], is_infrastructure boolean, '
                                 'origin text, area float8, key float8[], m1_key float8[], geom %I.geometry, walk float8[], detail text',
                                 (SELECT n.nspname FROM pg_catalog.pg_extension e
                                    JOIN pg_catalog.pg_namespace n ON n.oid = e.extnamespace WHERE e.extname = 'postgis'));
  END IF;
  LOOP
    pass := pass + 1;
    n_parts := 0;
    TRUNCATE pg_temp._ppc_part_rows;
    t1 := pg_catalog.clock_timestamp();
    IF cluster IS NOT NULL THEN
      -- PL/Proxy: each partition to the node its name hashes to, the nodes
      -- in parallel (ppc_nodes_build, SPLIT), every row back here
      EXECUTE 'INSERT INTO pg_temp._ppc_part_rows SELECT * FROM ppc_nodes_build($1, $2, $3, $4, $5, $6, $7, $8, $9, '
              '$10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22, $23, $24, $25, $26)'
        USING cluster, parts, counts, _ppc_qualified(edges), _ppc_qualified(parcels), partition_column, halo,
              ARRAY[d.x0, d.y0, d.x1, d.y1, ox, oy], srid, edge_geom_column, parcel_id_column, location_column,
              culture_column, postcode_column, snap, arc_tolerance, infrastructure_codes, steiner_spacing,
              false2_max_area, junctions, branches, branches_at_postcode_boundaries_only, skeletonize, extent, gap_area,
              stray_points;
      FOR i IN 1 .. n_total LOOP
        n_parts := n_parts + 1;
        PERFORM _ppc_partition_report(parts[i], n_parts, n_total, pg_catalog.clock_timestamp() - t1, t0, true);
      END LOOP;
    ELSIF workers <= 1 THEN
      FOR i IN 1 .. n_total LOOP
        INSERT INTO pg_temp._ppc_part_rows
        SELECT parts[i], r.*
          FROM _ppc_partition_one(edges, parcels, partition_column, parts[i], NULL, halo,
                                  ARRAY[d.x0, d.y0, d.x1, d.y1, ox, oy], srid, edge_geom_column, parcel_id_column,
                                  location_column, culture_column, postcode_column, snap, arc_tolerance,
                                  infrastructure_codes, steiner_spacing, false2_max_area, junctions, branches,
                                  branches_at_postcode_boundaries_only, skeletonize, extent, gap_area, stray_points) r;
        n_parts := n_parts + 1;
        PERFORM _ppc_partition_report(parts[i], n_parts, n_total, pg_catalog.clock_timestamp() - t1, t0, false);
        t1 := pg_catalog.clock_timestamp();
      END LOOP;
    ELSE
      -- One dblink connection per worker, each building one partition at a
      -- time (_ppc_partition_one in its own session, as the caller's role);
      -- the rows come back here. Any error (or cancel) closes them.
      conns := ARRAY[]::text[];
      busy := ARRAY[]::integer[];
      sent := ARRAY[]::timestamptz[];
      BEGIN
        FOR i IN 1 .. workers LOOP
          conns := conns || pg_catalog.format('ppc_worker_%s_%s', pg_catalog.pg_backend_pid(), i);
          busy := busy || 0;
          sent := sent || pg_catalog.clock_timestamp();
          EXECUTE pg_catalog.format('SELECT %I.dblink_connect($1, $2)', dbl)
            USING conns[i], coalesce(workers_conninfo, _ppc_worker_conninfo());
        END LOOP;
        SELECT pg_catalog.array_agg(g.i ORDER BY counts[g.i] DESC, g.i) INTO queue
          FROM pg_catalog.generate_series(1, n_total) g(i);
        nxt := 1;
        LOOP
          FOR i IN 1 .. workers LOOP
            IF busy[i] > 0 THEN
              EXECUTE pg_catalog.format('SELECT %I.dblink_is_busy($1)', dbl) INTO isbusy USING conns[i];
              IF isbusy = 0 THEN
                -- the build's result is its row count; the rows wait in the
                -- worker's temporary table until fetched here, at the
                -- socket's speed (streamed while this session polls, a
                -- worker would stall writing them)
                EXECUTE pg_catalog.format('SELECT pg_catalog.count(*) FROM %I.dblink_get_result($1) AS r(n bigint)', dbl)
                  USING conns[i];
                EXECUTE pg_catalog.format('SELECT pg_catalog.count(*) FROM %I.dblink_get_result($1) AS r(n bigint)', dbl)
                  USING conns[i];
                EXECUTE pg_catalog.format('INSERT INTO pg_temp._ppc_part_rows SELECT $1, r.* FROM %I.dblink($2, $3) AS r(%s)',
                                          dbl, rowtype)
                  USING parts[busy[i]], conns[i], 'SELECT * FROM pg_temp._ppc_worker_rows';
                n_parts := n_parts + 1;
                PERFORM _ppc_partition_report(parts[busy[i]], n_parts, n_total, pg_catalog.clock_timestamp() - sent[i], t0,
                                              false);
                busy[i] := 0;
              END IF;
            END IF;
            IF busy[i] = 0 AND nxt <= n_total THEN
              k := queue[nxt];
              q := pg_catalog.format(
                'SELECT %I._ppc_partition_stage(%L::pg_catalog.regclass, %L::pg_catalog.regclass, %L, %L, %L, %L, '
                '%L::float8[], %L, %L, %L, %L, %L, %L, %L, %L, %L::text[], %L, %L, %L, %L, %L, %L, %L::%I.geometry, %L, %L)',
                '@extschema@', _ppc_qualified(edges), _ppc_qualified(parcels), partition_column, parts[k], counts[k],
                halo, ARRAY[d.x0, d.y0, d.x1, d.y1, ox, oy], srid, edge_geom_column, parcel_id_column, location_column,
                culture_column, postcode_column, snap, arc_tolerance, infrastructure_codes, steiner_spacing,
                false2_max_area, junctions, branches, branches_at_postcode_boundaries_only, skeletonize, extent,
                (SELECT n.nspname FROM pg_catalog.pg_extension e JOIN pg_catalog.pg_namespace n ON n.oid = e.extnamespace
                  WHERE e.extname = 'postgis'), gap_area, stray_points);
              EXECUTE pg_catalog.format('SELECT %I.dblink_send_query($1, $2)', dbl) USING conns[i], q;
              busy[i] := k;
              sent[i] := pg_catalog.clock_timestamp();
              nxt := nxt + 1;
            END IF;
          END LOOP;
          EXIT WHEN nxt > n_total AND NOT (0 < ANY (busy));
          PERFORM pg_catalog.pg_sleep(0.005);
        END LOOP;
        FOR i IN 1 .. workers LOOP
          EXECUTE pg_catalog.format('SELECT %I.dblink_disconnect($1)', dbl) USING conns[i];
        END LOOP;
      EXCEPTION WHEN OTHERS OR query_canceled THEN
        FOR i IN 1 .. pg_catalog.cardinality(conns) LOOP
          BEGIN
            IF conns[i] OPERATOR(pg_catalog.=) ANY (_ppc_dblink_names(dbl)) THEN
              EXECUTE pg_catalog.format('SELECT %I.dblink_cancel_query($1)', dbl) USING conns[i];
              EXECUTE pg_catalog.format('SELECT %I.dblink_disconnect($1)', dbl) USING conns[i];
            END IF;
          EXCEPTION WHEN OTHERS THEN NULL;
          END;
        END LOOP;
        RAISE;
      END;
    END IF;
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
         f.area, f.part AS partition_value, f.geom, f.walk, f.m1_key
    FROM f JOIN m1 ON m1.parcel_id IS NOT DISTINCT FROM f.parcel_id AND m1.m1_key = f.m1_key
   ORDER BY 1;
  -- The anomalies: each once (a face without parcel, or a crossing on a
  -- seam, is reported by every partition that returns a face it names or
  -- meets: src/core/partition.h, partition_anomalies), naming M1 faces by
  -- their stitched ids (their keys identify them: two faces never share
  -- their lowest halfedge).
  IF pg_catalog.to_regclass('pg_temp._ppc_stitched_anomalies') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_stitched_anomalies;
  END IF;
  CREATE TEMP TABLE _ppc_stitched_anomalies AS
  SELECT DISTINCT a.origin AS kind, a.parcel_id, m1.source_face_id AS face_id, a.detail, a.geom,
                  a.m1_key IS NOT NULL AND m1.source_face_id IS NULL AS lost
    FROM pg_temp._ppc_part_rows a
    LEFT JOIN (SELECT DISTINCT s.m1_key, s.source_face_id FROM pg_temp._ppc_stitched s) m1 ON m1.m1_key = a.m1_key
   WHERE a.kind = 'anomaly';
  IF EXISTS (SELECT 1 FROM pg_temp._ppc_stitched_anomalies a WHERE a.lost) THEN
    RAISE EXCEPTION 'ppc: internal error: a partition reports an anomaly of an M1 face that no partition returns'
      USING HINT = 'Please report this with the input that causes it.';
  END IF;
  ALTER TABLE pg_temp._ppc_stitched_anomalies DROP COLUMN lost;
  TRUNCATE pg_temp._ppc_part_rows;
  RETURN QUERY SELECT ox, oy, srid, n_total;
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
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore',
  workers integer DEFAULT 1, workers_conninfo text DEFAULT NULL, cluster text DEFAULT NULL)
RETURNS TABLE(face_id integer, parcel_id text, source_face_id integer, origin text, culture_code text,
              postcodes text[], is_infrastructure boolean, area float8, partition_value text, geom geometry)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
BEGIN
  PERFORM _ppc_partition_build(edges, parcels, partition_column, halo, edge_geom_column, parcel_id_column,
                               location_column, culture_column, postcode_column, snap, arc_tolerance,
                               infrastructure_codes, steiner_spacing, false2_max_area, junctions, branches,
                               branches_at_postcode_boundaries_only, skeletonize, extent, gap_area, stray_points,
                               workers, workers_conninfo, cluster);
  RETURN QUERY SELECT s.face_id, s.parcel_id, s.source_face_id, s.origin, s.culture_code, s.postcodes,
                      s.is_infrastructure, s.area, s.partition_value, s.geom
                 FROM pg_temp._ppc_stitched s ORDER BY s.face_id;
END
$ppc$;
COMMENT ON FUNCTION ppc_partition_faces(regclass, regclass, name, float8, name, name, name, name, name, float8,
                                        float8, text[], float8, float8, text, text, boolean, boolean, geometry,
                                        float8, text, integer, text, text) IS
'M1 and M2 per partition of the parcels (partition_column), each on its halo of edges, stitched into the faces of the serial build (docs/partitioned.md)';

-- M1 to M4 per partition and over the seams: the map of ppc_build_map with
-- the same arguments, its regions byte for byte (docs/partitioned.md). The
-- stitch (_ppc_stitch_map) matches the stitched faces' halfedges into one
-- face graph and runs M3 and M4 on it; it holds the faces' boundaries, no
-- arrangement. Not stored yet: it returns the regions.
-- ppc_partition_map's build, map_name qualified (_ppc_check_new_map).
CREATE FUNCTION _ppc_partition_map(
  edges regclass, parcels regclass, partition_column name, map_name text, halo float8, edge_geom_column name,
  parcel_id_column name, location_column name, culture_column name, postcode_column name, snap float8,
  arc_tolerance float8, infrastructure_codes text[], steiner_spacing float8, false2_max_area float8, junctions text,
  branches text, branches_at_postcode_boundaries_only boolean, skeletonize boolean, extent geometry, gap_area float8,
  stray_points text, unreachable text, workers integer, workers_conninfo text, cluster text)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  o record;
  t0 timestamptz := pg_catalog.clock_timestamp();
  params jsonb;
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
                                            stray_points, workers, workers_conninfo, cluster);
  params := pg_catalog.jsonb_build_object(
    'partition_column', partition_column, 'halo', halo, 'workers', workers, 'cluster', cluster,
    'edge_geom_column', edge_geom_column, 'parcel_id_column', parcel_id_column, 'location_column', location_column,
    'culture_column', culture_column, 'postcode_column', postcode_column, 'snap', snap,
    'arc_tolerance', arc_tolerance, 'infrastructure_codes', infrastructure_codes, 'steiner_spacing', steiner_spacing,
    'false2_max_area', false2_max_area, 'junctions', junctions, 'branches', branches,
    'branches_at_postcode_boundaries_only', branches_at_postcode_boundaries_only, 'skeletonize', skeletonize,
    'two_phase', false, 'split_multi', false,
    'extent', CASE WHEN extent IS NULL THEN NULL ELSE pg_catalog.jsonb_build_object(
                'srid', ST_SRID(extent), 'type', ST_GeometryType(extent), 'points', ST_NPoints(extent),
                'area', pg_catalog.round(ST_Area(extent)::numeric, 3), 'md5', pg_catalog.md5(ST_AsEWKB(extent))) END,
    'gap_area', gap_area, 'stray_points', stray_points, 'unreachable', unreachable);
  RETURN QUERY
  SELECT * FROM _ppc_store_stitched(
    map_name, 'pg_temp._ppc_stitched'::regclass, 'pg_temp._ppc_stitched_anomalies'::regclass, o.out_srid, snap,
    o.out_x, o.out_y, unreachable, edges::text, parcels::text, params,
    pg_catalog.jsonb_build_object('partitions', o.out_partitions,
                                  'seconds_partitions', EXTRACT(epoch FROM pg_catalog.clock_timestamp() - t0)),
    extent);
END
$ppc$;
-- The map's name is resolved through the caller's search_path first (as
-- ppc_build_map's): a name the caller could not make or replace is refused
-- before the partitions are built.
CREATE FUNCTION ppc_partition_map(
  edges regclass, parcels regclass, partition_column name, map_name text DEFAULT 'default', halo float8 DEFAULT 100,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  steiner_spacing float8 DEFAULT 25, false2_max_area float8 DEFAULT 0, junctions text DEFAULT 'jones',
  branches text DEFAULT 'closest', branches_at_postcode_boundaries_only boolean DEFAULT false,
  skeletonize boolean DEFAULT true,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore',
  unreachable text DEFAULT 'nearest', workers integer DEFAULT 1, workers_conninfo text DEFAULT NULL,
  cluster text DEFAULT NULL)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
LANGUAGE sql VOLATILE SECURITY INVOKER PARALLEL UNSAFE AS
$$ SELECT * FROM @extschema@._ppc_partition_map($1, $2, $3, @extschema@._ppc_check_new_map($4), $5, $6, $7, $8, $9,
                                                $10, $11, $12, $13, $14, $15, $16, $17, $18, $19, $20, $21, $22, $23,
                                                $24, $25, $26) $$;
COMMENT ON FUNCTION ppc_partition_map(regclass, regclass, name, text, float8, name, name, name, name, name, float8,
                                      float8, text[], float8, float8, text, text, boolean, boolean, geometry,
                                      float8, text, text, integer, text, text) IS
'M1 to M4 per partition of the parcels (partition_column) and over the seams: the serial build''s map, stored as map_name (docs/partitioned.md)';

-- A partitioned build's map, stored (src/pg/build_map.c): the stitch of the
-- stitched faces (as _ppc_stitch_map reads them), its M3, M4 and edge rows,
-- and the anomalies, stored as map_name with the given parameters and
-- statistics; the regions, as ppc_build_map returns them.
CREATE FUNCTION _ppc_store_stitched(
  map_name text, faces regclass, anomalies regclass, srid integer, snap float8, origin_x float8, origin_y float8,
  unreachable text, edges_table text, parcels_table text, parameters jsonb, stats jsonb, extent geometry)
RETURNS TABLE(region_id integer, postcode text, postcodes text[], n_faces integer, n_addressed integer,
              n_assigned integer, n_parts integer, q float8, area float8, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_store_stitched' LANGUAGE C VOLATILE PARALLEL UNSAFE;

-- The M3 and M4 results of stitched face `id` of the build being stored
-- (_ppc_store_stitched): its postcodes, round, Q and region.
CREATE FUNCTION _ppc_pending_stitch_face(id integer, OUT postcodes text[], OUT iteration integer, OUT q float8,
                                         OUT region integer)
RETURNS record
AS 'MODULE_PATHNAME', 'ppc_pending_stitch_face' LANGUAGE C VOLATILE STRICT PARALLEL UNSAFE;

-- One partition, built until it owns every face of its parcels
-- (_ppc_partition_run per attempt, the halo growing where faces it missed
-- reach the box): its face rows and a last row of kind 'done' (area: the
-- attempts, key: the final box; no key: no located parcel). Runs in the
-- caller's session or in a worker's (dblink); n_expected, when given, is
-- the number of the partition's parcels the caller sees: a worker that sees
-- another number (uncommitted rows) refuses.
CREATE FUNCTION _ppc_partition_one(
  edges regclass, parcels regclass, partition_column name, part text, n_expected bigint, halo float8, d float8[],
  srid integer, edge_geom_column name, parcel_id_column name, location_column name, culture_column name,
  postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[], steiner_spacing float8,
  false2_max_area float8, junctions text, branches text, branches_at_postcode_boundaries_only boolean,
  skeletonize boolean, extent geometry, gap_area float8, stray_points text)
RETURNS TABLE(kind text, parcel_id text, culture_code text, postcodes text[], is_infrastructure boolean,
              origin text, area float8, key float8[], m1_key float8[], geom geometry, walk float8[], detail text)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
#variable_conflict use_column
DECLARE
  own text[];
  b float8[];        -- the halo box: x0, y0, x1, y1
  nb record;
  n_attempt integer := 0;
BEGIN
  EXECUTE pg_catalog.format('SELECT pg_catalog.array_agg(%I::text) FROM %s WHERE %I::text = $1',
                            parcel_id_column, parcels, partition_column) INTO own USING part;
  IF n_expected IS NOT NULL AND coalesce(pg_catalog.cardinality(own), 0) <> n_expected THEN
    RAISE EXCEPTION 'ppc: a worker sees % parcels of partition %, the caller %', coalesce(pg_catalog.cardinality(own), 0),
      pg_catalog.quote_literal(part), n_expected
      USING HINT = 'Workers are sessions of their own and read committed rows: commit the edges and parcels first, or build with workers => 1.',
            ERRCODE = 'object_not_in_prerequisite_state';
  END IF;
  EXECUTE pg_catalog.format(
    'SELECT ST_XMin(e) AS x0, ST_YMin(e) AS y0, ST_XMax(e) AS x1, ST_YMax(e) AS y1 '
    'FROM (SELECT ST_Extent(%1$I)::box2d AS e FROM %2$s WHERE %3$I::text = $1) t',
    location_column, parcels, partition_column) INTO nb USING part;
  IF nb.x0 IS NULL THEN
    -- no located parcel: nothing to own (its parcels are parcels_outside)
    RETURN QUERY SELECT 'done'::text, _ppc_node_name(), NULL::text, NULL::text[], NULL::boolean, NULL::text, 0::float8,
                        NULL::float8[], NULL::float8[], NULL::geometry, NULL::float8[], NULL::text;
    RETURN;
  END IF;
  IF pg_catalog.to_regclass('pg_temp._ppc_one_rows') IS NULL THEN
    CREATE TEMP TABLE _ppc_one_rows(attempt integer, kind text, parcel_id text, culture_code text, postcodes text[],
                                    is_infrastructure boolean, origin text, area float8, key float8[], m1_key float8[],
                                    geom geometry, walk float8[], detail text);
  ELSE
    TRUNCATE pg_temp._ppc_one_rows;
  END IF;
  b := ARRAY[nb.x0 - halo, nb.y0 - halo, nb.x1 + halo, nb.y1 + halo];
  LOOP
    n_attempt := n_attempt + 1;
    PERFORM _ppc_partition_run(edges, parcels, n_attempt, own, b, d, srid, edge_geom_column,
                               parcel_id_column, location_column, culture_column, postcode_column, snap,
                               arc_tolerance, infrastructure_codes, steiner_spacing, false2_max_area,
                               junctions, branches, branches_at_postcode_boundaries_only, skeletonize,
                               extent, gap_area, stray_points);
    SELECT pg_catalog.min(r.key[1]) AS x0, pg_catalog.min(r.key[2]) AS y0,
           pg_catalog.max(r.key[3]) AS x1, pg_catalog.max(r.key[4]) AS y1
      INTO nb FROM pg_temp._ppc_one_rows r WHERE r.attempt = n_attempt AND r.kind = 'need';
    EXIT WHEN nb.x0 IS NULL;
    IF b[1] < d[1] AND b[2] < d[2] AND b[3] > d[3] AND b[4] > d[4] THEN
      RAISE EXCEPTION 'ppc: internal error: partition % still misses faces with the whole input in its halo', part
        USING HINT = 'Please report this with the input that causes it.';
    END IF;
    DELETE FROM pg_temp._ppc_one_rows r WHERE r.attempt = n_attempt;
    -- The faces it missed reach the frame (their boxes end there): the
    -- sides they reach move out by half the box or the halo, whichever
    -- is more (a face far longer than the box is reached in a few
    -- steps); the other sides stay.
    b := ARRAY[CASE WHEN nb.x0 <= b[1] + 2 * snap THEN b[1] - greatest(halo, (b[3] - b[1]) / 2) ELSE b[1] END,
               CASE WHEN nb.y0 <= b[2] + 2 * snap THEN b[2] - greatest(halo, (b[4] - b[2]) / 2) ELSE b[2] END,
               CASE WHEN nb.x1 >= b[3] - 2 * snap THEN b[3] + greatest(halo, (b[3] - b[1]) / 2) ELSE b[3] END,
               CASE WHEN nb.y1 >= b[4] - 2 * snap THEN b[4] + greatest(halo, (b[4] - b[2]) / 2) ELSE b[4] END];
  END LOOP;
  RETURN QUERY SELECT r.kind, r.parcel_id, r.culture_code, r.postcodes, r.is_infrastructure, r.origin, r.area, r.key,
                      r.m1_key, r.geom, r.walk, r.detail
                 FROM pg_temp._ppc_one_rows r WHERE r.kind IN ('face', 'anomaly') AND r.attempt = n_attempt
               UNION ALL
               SELECT 'done', _ppc_node_name(), NULL, NULL, NULL, NULL, n_attempt::float8, b, NULL, NULL, NULL, NULL;
  -- (the rows returned may point into the table's TOAST: emptied by the
  -- next call, not here)
END
$ppc$;

-- A worker's build of one partition (_ppc_partition_one) into its
-- temporary table _ppc_worker_rows, for the caller to fetch: the number of
-- rows.
CREATE FUNCTION _ppc_partition_stage(
  edges regclass, parcels regclass, partition_column name, part text, n_expected bigint, halo float8, d float8[],
  srid integer, edge_geom_column name, parcel_id_column name, location_column name, culture_column name,
  postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[], steiner_spacing float8,
  false2_max_area float8, junctions text, branches text, branches_at_postcode_boundaries_only boolean,
  skeletonize boolean, extent geometry, gap_area float8, stray_points text)
RETURNS bigint LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  n bigint;
BEGIN
  IF pg_catalog.to_regclass('pg_temp._ppc_worker_rows') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_worker_rows;
  END IF;
  CREATE TEMP TABLE _ppc_worker_rows AS
  SELECT * FROM _ppc_partition_one(edges, parcels, partition_column, part, n_expected, halo, d, srid, edge_geom_column,
                                   parcel_id_column, location_column, culture_column, postcode_column, snap,
                                   arc_tolerance, infrastructure_codes, steiner_spacing, false2_max_area, junctions,
                                   branches, branches_at_postcode_boundaries_only, skeletonize, extent, gap_area,
                                   stray_points);
  GET DIAGNOSTICS n = ROW_COUNT;
  RETURN n;
END
$ppc$;

-- The partitions of one data node (ppc_nodes_build): _ppc_partition_one
-- for each, its rows with the partition's name.
CREATE FUNCTION _ppc_partition_many(
  parts text[], counts bigint[], edges regclass, parcels regclass, partition_column name, halo float8, d float8[],
  srid integer, edge_geom_column name, parcel_id_column name, location_column name, culture_column name,
  postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[], steiner_spacing float8,
  false2_max_area float8, junctions text, branches text, branches_at_postcode_boundaries_only boolean,
  skeletonize boolean, extent geometry, gap_area float8, stray_points text)
RETURNS TABLE(part text, kind text, parcel_id text, culture_code text, postcodes text[], is_infrastructure boolean,
              origin text, area float8, key float8[], m1_key float8[], geom geometry, walk float8[], detail text)
LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  i integer;
BEGIN
  IF pg_catalog.cardinality(parts) IS DISTINCT FROM pg_catalog.cardinality(counts) THEN
    RAISE EXCEPTION 'ppc: % partitions but % counts', pg_catalog.cardinality(parts), pg_catalog.cardinality(counts);
  END IF;
  -- (each partition's rows are copied out before the next call empties
  -- the table they point into)
  IF pg_catalog.to_regclass('pg_temp._ppc_many_rows') IS NOT NULL THEN
    DROP TABLE pg_temp._ppc_many_rows;
  END IF;
  CREATE TEMP TABLE _ppc_many_rows(part text, kind text, parcel_id text, culture_code text, postcodes text[],
                                   is_infrastructure boolean, origin text, area float8, key float8[], m1_key float8[],
                                   geom geometry, walk float8[], detail text);
  FOR i IN 1 .. coalesce(pg_catalog.cardinality(parts), 0) LOOP
    INSERT INTO pg_temp._ppc_many_rows
    SELECT parts[i], r.* FROM _ppc_partition_one(edges, parcels, partition_column, parts[i], counts[i], halo, d, srid,
                                                 edge_geom_column, parcel_id_column, location_column, culture_column,
                                                 postcode_column, snap, arc_tolerance, infrastructure_codes,
                                                 steiner_spacing, false2_max_area, junctions, branches,
                                                 branches_at_postcode_boundaries_only, skeletonize, extent, gap_area,
                                                 stray_points) r;
  END LOOP;
  RETURN QUERY SELECT * FROM pg_temp._ppc_many_rows;
END
$ppc$;

-- The server a partition was built on: its cluster_name, else its port.
CREATE FUNCTION _ppc_node_name() RETURNS text LANGUAGE sql STABLE PARALLEL SAFE AS $ppc$
  SELECT coalesce(nullif(pg_catalog.current_setting('cluster_name'), ''), 'port ' || pg_catalog.current_setting('port'))
$ppc$;

-- The NOTICE for a finished partition: its faces, final box and attempts
-- (its 'done' row in pg_temp._ppc_part_rows), seconds and an ETA.
CREATE FUNCTION _ppc_partition_report(part text, n_done integer, n_total integer, took interval, t0 timestamptz,
                                      show_node boolean)
RETURNS void LANGUAGE plpgsql VOLATILE PARALLEL UNSAFE AS $ppc$
DECLARE
  n bigint;
  r record;
BEGIN
  SELECT pg_catalog.count(*) INTO n FROM pg_temp._ppc_part_rows p WHERE p.part = $1 AND p.kind = 'face';
  SELECT p.key, p.area, p.parcel_id AS node INTO r FROM pg_temp._ppc_part_rows p WHERE p.part = $1 AND p.kind = 'done';
  IF NOT FOUND THEN
    RAISE EXCEPTION 'ppc: partition % was not built', pg_catalog.quote_literal(part)
      USING HINT = 'A data node returned no rows for it: check that every node has ppc of the same version.';
  END IF;
  IF r.key IS NULL THEN
    RAISE NOTICE 'ppc: partition % (% of %) has no located parcel: nothing to build', part, n_done, n_total;
    RETURN;
  END IF;
  RAISE NOTICE 'ppc: partition % (% of %) built%: % face%, halo %x% m after % attempt% (% s; ETA % s)', part,
    n_done, n_total, CASE WHEN show_node THEN ' on ' || r.node ELSE '' END, n, CASE WHEN n = 1 THEN '' ELSE 's' END,
    pg_catalog.round((r.key[3] - r.key[1])::numeric), pg_catalog.round((r.key[4] - r.key[2])::numeric), r.area,
    CASE WHEN r.area = 1 THEN '' ELSE 's' END,
    pg_catalog.round(EXTRACT(epoch FROM took)::numeric, 2),
    pg_catalog.round((EXTRACT(epoch FROM pg_catalog.clock_timestamp() - t0) / n_done * (n_total - n_done))::numeric, 1);
END
$ppc$;

-- A relation's schema-qualified name (a worker's search_path is its own).
CREATE FUNCTION _ppc_qualified(rel regclass) RETURNS text LANGUAGE sql STABLE PARALLEL SAFE AS $ppc$
  SELECT pg_catalog.quote_ident(n.nspname) OPERATOR(pg_catalog.||) '.' OPERATOR(pg_catalog.||)
         pg_catalog.quote_ident(c.relname)
    FROM pg_catalog.pg_class c JOIN pg_catalog.pg_namespace n ON n.oid = c.relnamespace WHERE c.oid = rel
$ppc$;

-- The connection string of a worker when the caller gives none: this
-- database on this server's first Unix socket (or localhost), as the
-- current role, quiet (the caller reports).
CREATE FUNCTION _ppc_conninfo_value(v text) RETURNS text LANGUAGE sql IMMUTABLE PARALLEL SAFE AS $ppc$
  SELECT '''' || pg_catalog.replace(pg_catalog.replace(v, '\', '\\'), '''', '\''') || ''''
$ppc$;
CREATE FUNCTION _ppc_worker_conninfo() RETURNS text LANGUAGE plpgsql STABLE PARALLEL UNSAFE AS $ppc$
DECLARE
  sock text;
BEGIN
  BEGIN
    sock := nullif(pg_catalog.btrim(pg_catalog.split_part(pg_catalog.current_setting('unix_socket_directories'), ',', 1)), '');
  EXCEPTION WHEN insufficient_privilege THEN
    sock := NULL;  -- (readable by superusers and pg_read_all_settings: libpq's default then)
  END;
  RETURN 'dbname=' || _ppc_conninfo_value(pg_catalog.current_database()) ||
         ' user=' || _ppc_conninfo_value(CURRENT_USER::text) ||
         ' port=' || pg_catalog.current_setting('port') ||
         CASE WHEN sock IS NULL THEN '' ELSE ' host=' || _ppc_conninfo_value(sock) END ||
         ' options=''-c client_min_messages=warning''';
END
$ppc$;

-- The names of this session's open dblink connections.
CREATE FUNCTION _ppc_dblink_names(dbl name) RETURNS text[] LANGUAGE plpgsql STABLE PARALLEL UNSAFE AS $ppc$
DECLARE names text[];
BEGIN
  EXECUTE pg_catalog.format('SELECT %I.dblink_get_connections()', dbl) INTO names;
  RETURN coalesce(names, ARRAY[]::text[]);
END
$ppc$;

-- One build of a partition's halo box b (x0, y0, x1, y1; grown to the
-- whole input's box d (x0, y0, x1, y1, then the coordinates whose block is
-- the origin) where it reaches past it: an open side) into
-- pg_temp._ppc_one_rows: the caller's edges and parcels through temporary
-- views of the box.
CREATE FUNCTION _ppc_partition_run(
  edges regclass, parcels regclass, attempt integer, own text[], b float8[], d float8[], srid integer,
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
  INSERT INTO pg_temp._ppc_one_rows
  SELECT attempt, r.*
    FROM _ppc_partition_faces('pg_temp._ppc_part_edges'::regclass, 'pg_temp._ppc_part_parcels'::regclass, own,
                                  edge_geom_column, parcel_id_column, location_column, culture_column,
                                  postcode_column, snap, arc_tolerance, infrastructure_codes, steiner_spacing,
                                  false2_max_area, junctions, branches, branches_at_postcode_boundaries_only,
                                  skeletonize, false, false, ext, gap_area, stray_points, 'nearest', b,
                                  open_sides, d[5], d[6]) r;
END
$ppc$;
