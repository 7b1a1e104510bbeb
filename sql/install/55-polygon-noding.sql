-- ppc's noding for ppc_edges_from_polygons (60-edges-from-polygons.sql),
-- in C++ (src/pg/polygon_edges.c, src/core/polygon_edges.cpp): the rings of
-- the valid 2D polygons in a table, snapped to the grid, noded in one exact
-- sweep, as node-to-node lines with ids 1..n in a canonical order; with
-- report_as, a NOTICE counts the gaps and overlaps of that noding (invalid:
-- the polygons the caller repaired). Apart from 60-... so that the loaders
-- can install that file without the extension (it then nodes with GEOS).
CREATE FUNCTION _ppc_node_polygons(
    polygons regclass, geom_column name, snap float8, report_as text, invalid bigint)
RETURNS TABLE(edge_id bigint, geom geometry)
AS 'MODULE_PATHNAME', 'ppc_node_polygons' LANGUAGE C VOLATILE PARALLEL UNSAFE;
