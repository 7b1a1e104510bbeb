-- PL/Proxy functions of a partitioned build across data nodes
-- (docs/partitioned.md, "Across nodes"). Run on the coordinator, after
--   CREATE EXTENSION plproxy;
--   CREATE SERVER <cluster> FOREIGN DATA WRAPPER plproxy
--     OPTIONS (p0 'dbname=... host=... port=...', p1 '...');   -- 2^k nodes
--   CREATE USER MAPPING FOR <role or PUBLIC> SERVER <cluster> OPTIONS (...);
--   GRANT USAGE ON FOREIGN SERVER <cluster> TO <role>;
-- with search_path set to the schema ppc is installed in, e.g.
--   psql -d coordinator -c 'SET search_path = public' -f sql/plproxy/ppc_plproxy.sql
-- Then ppc_partition_map(..., cluster => '<cluster>') routes the build of
-- each partition to the node its name hashes to (hashtext), all nodes in
-- parallel, and stitches their rows here. Every data node has postgis and
-- ppc (the same version, in a schema on its search_path) and tables of the
-- same names as the coordinator's holding its partitions' rows and their
-- halos; the coordinator needs tables of those names too (they may be
-- empty: it reads nothing from them in a cluster build).

-- The cluster: the argument itself (PL/Proxy takes a function here).
CREATE FUNCTION ppc_cluster_name(cluster_name text) RETURNS text LANGUAGE sql IMMUTABLE AS 'SELECT $1';

-- Every node's plan: its box, SRID, partitions and their parcel counts.
CREATE FUNCTION ppc_nodes_plan(cluster_name text, edges text, parcels text, partition_column name,
                               edge_geom_column name, parcel_id_column name, location_column name, extent geometry)
RETURNS TABLE(x0 float8, y0 float8, x1 float8, y1 float8, srid integer, parts text[], counts bigint[])
LANGUAGE plproxy AS $$
  CLUSTER ppc_cluster_name(cluster_name);
  RUN ON ALL;
  SELECT * FROM _ppc_partition_plan(edges::regclass, parcels::regclass, partition_column, edge_geom_column,
                                    parcel_id_column, location_column, extent);
$$;

-- The partitions, each on the node its name hashes to.
CREATE FUNCTION ppc_nodes_build(
  cluster_name text, parts text[], counts bigint[], edges text, parcels text, partition_column name, halo float8,
  d float8[], srid integer, edge_geom_column name, parcel_id_column name, location_column name, culture_column name,
  postcode_column name, snap float8, arc_tolerance float8, infrastructure_codes text[], steiner_spacing float8,
  false2_max_area float8, junctions text, branches text, branches_at_postcode_boundaries_only boolean,
  skeletonize boolean, extent geometry, gap_area float8, stray_points text)
RETURNS TABLE(part text, kind text, parcel_id text, culture_code text, postcodes text[], is_infrastructure boolean,
              origin text, area float8, key float8[], m1_key float8[], geom geometry, walk float8[], detail text)
LANGUAGE plproxy AS $$
  CLUSTER ppc_cluster_name(cluster_name);
  SPLIT parts, counts;
  RUN ON hashtext(parts);
  SELECT * FROM _ppc_partition_many(parts, counts, edges::regclass, parcels::regclass, partition_column, halo, d, srid,
                                    edge_geom_column, parcel_id_column, location_column, culture_column,
                                    postcode_column, snap, arc_tolerance, infrastructure_codes, steiner_spacing,
                                    false2_max_area, junctions, branches, branches_at_postcode_boundaries_only,
                                    skeletonize, extent, gap_area, stray_points);
$$;
