/*
 * ppc PostgreSQL layer: the noding of ppc_edges_from_polygons()
 * (sql/install/60-edges-from-polygons.sql makes the polygons valid and 2D
 * in a temporary table and calls _ppc_node_polygons on it). The core
 * (src/core/polygon_edges.cpp) nodes the rings in one exact sweep and
 * counts the polygons over each face; this reads the polygons in batches,
 * returns the edges and, when asked, reports the gaps and overlaps.
 */
#include "ppc_pg.h"

#include "catalog/pg_type.h"
#include "executor/spi.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/builtins.h"
#include "utils/lsyscache.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_node_polygons);

#define PPC_POLYGON_BATCH 10000

/* _ppc_node_polygons(polygons regclass, geom_column name, snap float8,
 *                    report_as text, invalid bigint)
 * RETURNS TABLE(edge_id bigint, geom geometry). report_as: the table named
 * in the NOTICE with the gaps and overlaps (NULL: no NOTICE); invalid: the
 * number of polygons the caller repaired, for that NOTICE. */
Datum ppc_node_polygons(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  Oid relid;
  const char *col;
  double snap;
  char *qualname, *sql, *context;
  PpcHandle *h;
  PpcGeomOut g;
  Portal portal;
  SPIPlanPtr plan;
  MemoryContext batch;
  ppc_polygon_edges_summary sum;
  uint64 n = 0;
  size_t i, count;

  if (PG_ARGISNULL(0) || PG_ARGISNULL(1) || PG_ARGISNULL(2))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: polygons, geom_column and snap must not be NULL"),
                    errhint("_ppc_node_polygons is called by ppc_edges_from_polygons().")));
  relid = PG_GETARG_OID(0);
  col = NameStr(*PG_GETARG_NAME(1));
  snap = PG_GETARG_FLOAT8(2);
  if (!(snap >= 0.000001 && snap <= 1000))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: snap must be between 0.000001 and 1000, got %g", snap),
                    errhint("snap is the grid the vertices are rounded to.")));
  {
    char *relname = get_rel_name(relid);
    if (relname == NULL)
      ereport(ERROR, (errcode(ERRCODE_UNDEFINED_TABLE), errmsg("ppc: no table with OID %u", relid)));
    qualname = quote_qualified_identifier(get_namespace_name(get_rel_namespace(relid)), relname);
  }

  InitMaterializedSRF(fcinfo, 0);
  ppc_geom_out_init(&g);
  h = ppc_handle_new(snap);
  context = psprintf("table %s, column %s", qualname, quote_identifier(col));
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  batch = AllocSetContextCreate(CurrentMemoryContext, "ppc polygon batch", ALLOCSET_DEFAULT_SIZES);
  sql = psprintf("SELECT ST_AsEWKB(%s) FROM %s WHERE %s IS NOT NULL", quote_identifier(col), qualname,
                 quote_identifier(col));
  plan = SPI_prepare(sql, 0, NULL);
  if (plan == NULL) elog(ERROR, "ppc: SPI_prepare failed: %s", SPI_result_code_string(SPI_result));
  portal = SPI_cursor_open(NULL, plan, NULL, NULL, true);
  if (portal == NULL) elog(ERROR, "ppc: SPI_cursor_open failed");
  for (;;) {
    uint64 k;
    SPI_cursor_fetch(portal, true, PPC_POLYGON_BATCH);
    if (SPI_processed == 0) break;
    for (k = 0; k < SPI_processed; ++k) {
      bool isnull;
      Datum d = SPI_getbinval(SPI_tuptable->vals[k], SPI_tuptable->tupdesc, 1, &isnull);
      MemoryContext old = MemoryContextSwitchTo(batch);
      char ref[32];
      ++n;
      if (!isnull) {
        bytea *b = DatumGetByteaPP(d);
        snprintf(ref, sizeof ref, "row %llu", (unsigned long long)n);
        PPC_CALL(h, ppc_add_polygon(h->ctx, (const uint8_t *)VARDATA_ANY(b), VARSIZE_ANY_EXHDR(b), ref), context);
      }
      MemoryContextSwitchTo(old);
    }
    SPI_freetuptable(SPI_tuptable);
    MemoryContextReset(batch);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
  MemoryContextDelete(batch);
  SPI_finish();

  PPC_CALL(h, ppc_run_polygon_edges(h->ctx, &sum), context);
  count = ppc_polygon_edge_count(h->ctx);
  for (i = 0; i < count; ++i) {
    const uint8_t *wkb;
    size_t len;
    Datum values[2];
    bool nulls[2] = {false, false};
    if ((i & 1023) == 0) CHECK_FOR_INTERRUPTS();
    ppc_polygon_edge_get(h->ctx, i, &wkb, &len);
    values[0] = Int64GetDatum((int64)(i + 1));
    values[1] = ppc_geom_from_wkb(&g, wkb, len);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  if (!PG_ARGISNULL(3)) {
    const char *as = text_to_cstring(PG_GETARG_TEXT_PP(3));
    int64 invalid = PG_ARGISNULL(4) ? 0 : PG_GETARG_INT64(4);
    ereport(NOTICE, (errmsg("ppc_edges_from_polygons(%s): %zu edges; %zu gaps (area %.3f), %zu overlaps (area %.3f), "
                            "%lld invalid polygons repaired",
                            as, count, sum.gaps, sum.gap_area, sum.overlaps, sum.overlap_area, (long long)invalid)));
  }
  if (sum.inconsistent > 0)
    ereport(WARNING, (errmsg("ppc_edges_from_polygons: %zu faces got different polygon counts by different ways", sum.inconsistent),
                      errhint("The polygons were not valid after ST_MakeValid(); the gap and overlap counts are unreliable.")));
  return (Datum)0;
}
