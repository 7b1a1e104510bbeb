-- ppc 0.1.0 -> 0.2.0, the prologue (sql/updates/README.md): runs before
-- 0.2.0's own install script parts, which then create the new objects and
-- CREATE OR REPLACE the functions that 0.2.0 keeps.
--
-- 0.1.0 kept every map in the shared tables ppc.map, ppc.map_face,
-- ppc.map_edge, ppc.map_region and ppc.map_anomaly. They are moved aside,
-- with their rows, into the schema _ppc_update_0_1_0 (the epilogue makes
-- each map's own tables from them and drops that schema); so is
-- ppc.culture_code, whose rows (the user's edits) replace the seed rows of
-- the new one. Then what 0.2.0 does not have, or defines so differently
-- that CREATE OR REPLACE cannot turn the old object into the new one, is
-- dropped here. A function 0.2.0 keeps under the same signature is not
-- dropped: it keeps its OID, and a view of the user's that calls it stays.

DO $pre$
BEGIN
  IF pg_catalog.to_regclass('ppc.map_face') IS NULL
     OR (SELECT c.relkind FROM pg_catalog.pg_class c WHERE c.oid OPERATOR(pg_catalog.=) 'ppc.map_face'::pg_catalog.regclass)
        OPERATOR(pg_catalog.<>) 'r' THEN
    RAISE EXCEPTION 'ppc: this database does not have the tables of ppc 0.1.0 (ppc.map_face is missing or not a table)'
      USING HINT = 'ALTER EXTENSION ppc UPDATE TO ''0.2.0'' updates an installation of ppc 0.1.0 only.';
  END IF;
END
$pre$;

CREATE SCHEMA _ppc_update_0_1_0;

-- 0.1.0's triggers: the cascades from ppc.map to the shared row tables, and
-- the row triggers of ppc.map_region, whose C function is a statement
-- trigger of each map's regions table in 0.2.0.
DROP TRIGGER map_delete ON ppc.map;
DROP TRIGGER map_rename ON ppc.map;
DROP TRIGGER map_truncate ON ppc.map;
DROP TRIGGER map_region_rows_changed ON ppc.map_region;
DROP TRIGGER map_region_truncated ON ppc.map_region;
DROP FUNCTION ppc.map_cascade();

-- ppc.maps has other columns (CREATE OR REPLACE VIEW only appends columns).
DROP VIEW ppc.maps;

-- Functions 0.2.0 does not have (or has with other argument types):
DROP FUNCTION _ppc_check_new_map_name(text, text);
DROP FUNCTION _ppc_map_point(geometry, text);
-- (0.2.0's has a tolerance and returns parts and enclaves too)
DROP FUNCTION ppc_coarse_regions(text, integer);
-- (0.2.0's has connect_parts)
DROP FUNCTION ppc_build_map(regclass, regclass, text, name, name, name, name, name, float8, float8, text[],
                            float8, float8, text, text, boolean, boolean, boolean, boolean, geometry, float8, text, text);
DROP FUNCTION _ppc_store_map(text, integer, text, text, jsonb, jsonb, float8, ppc.map_face[], ppc.map_edge[],
                             ppc.map_region[], ppc.map_anomaly[]);
-- Functions whose privileges 0.2.0 no longer revokes from PUBLIC (CREATE
-- OR REPLACE would keep the old ones); internal, nothing else calls them:
DROP FUNCTION _ppc_region_rows_changed();
DROP FUNCTION _ppc_pending_faces(), _ppc_pending_edges(), _ppc_pending_regions(), _ppc_pending_anomalies();
-- ppc_location has no CREATE OR REPLACE; ppc_locate returns it.
DROP FUNCTION ppc_locate(geometry, text);
DROP TYPE ppc_location;

-- The data of 0.1.0, aside (the epilogue reads and drops it).
ALTER TABLE ppc.map SET SCHEMA _ppc_update_0_1_0;
ALTER TABLE ppc.map_face SET SCHEMA _ppc_update_0_1_0;
ALTER TABLE ppc.map_edge SET SCHEMA _ppc_update_0_1_0;
ALTER TABLE ppc.map_region SET SCHEMA _ppc_update_0_1_0;
ALTER TABLE ppc.map_anomaly SET SCHEMA _ppc_update_0_1_0;
ALTER TABLE ppc.culture_code SET SCHEMA _ppc_update_0_1_0;
