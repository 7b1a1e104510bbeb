/*
 * ppc PostgreSQL layer: the stitch of a partitioned build
 * (docs/partitioned.md). _ppc_stitch_map() reads the stitched faces (the
 * serial build's faces, numbered as it numbers them, each with its
 * boundary's halfedge walks) from a table, matches the halfedges into one
 * face map and runs M3 and M4 on it (src/core/stitch.h). It returns a row
 * per face (kind 'face': its postcodes, round, Q and region) and per region
 * (kind 'region': ppc_build_map's region columns). The table is the
 * caller's (a temporary table of ppc_partition_map); every value read from
 * it is checked before the core indexes anything with it.
 */
#include "ppc_pg.h"

#include <math.h>

#include "catalog/pg_type.h"
#include "executor/spi.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/lsyscache.h"
#include "utils/memutils.h"
#include "utils/regproc.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_stitch_map);

#define STITCH_NATTS 12
#define STITCH_BATCH 1000

static void bad_stitch(const char *what) {
  ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: %s", what),
                  errhint("_ppc_stitch_map() is an internal function of the partitioned build "
                          "(docs/partitioned.md); ppc_partition_map() calls it.")));
}

/* The columns the stitch reads, with their types. */
static const char *const stitch_cols[6] = {"face_id", "source_face_id", "parcel_id", "postcodes",
                                           "is_infrastructure", "walk"};
static const Oid stitch_types[6] = {INT4OID, INT4OID, TEXTOID, TEXTARRAYOID, BOOLOID, FLOAT8ARRAYOID};

void ppc_stitch_read_faces(PpcHandle *h, Oid rel) {
  char *sql = psprintf("SELECT face_id, source_face_id, parcel_id, postcodes, is_infrastructure, walk FROM %s "
                       "ORDER BY face_id",
                       DatumGetCString(DirectFunctionCall1(regclassout, ObjectIdGetDatum(rel))));
  SPIPlanPtr plan = SPI_prepare(sql, 0, NULL);
  Portal portal;
  MemoryContext batch = AllocSetContextCreate(CurrentMemoryContext, "ppc stitch batch", ALLOCSET_DEFAULT_SIZES);
  int c;
  if (plan == NULL)
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: the stitched faces cannot be read from %s",
                           DatumGetCString(DirectFunctionCall1(regclassout, ObjectIdGetDatum(rel)))),
                    errhint("The table needs the columns face_id, source_face_id, parcel_id, postcodes, "
                            "is_infrastructure and walk (docs/partitioned.md).")));
  portal = SPI_cursor_open(NULL, plan, NULL, NULL, true);
  if (portal == NULL) elog(ERROR, "ppc: SPI_cursor_open failed");
  for (;;) {
    uint64 i;
    SPI_cursor_fetch(portal, true, STITCH_BATCH);
    if (SPI_processed == 0) break;
    for (c = 0; c < 6; ++c)
      if (SPI_gettypeid(SPI_tuptable->tupdesc, c + 1) != stitch_types[c])
        bad_stitch(psprintf("the stitched faces' column %s has type %s, not %s", stitch_cols[c],
                            format_type_be(SPI_gettypeid(SPI_tuptable->tupdesc, c + 1)),
                            format_type_be(stitch_types[c])));
    for (i = 0; i < SPI_processed; ++i) {
      HeapTuple tup = SPI_tuptable->vals[i];
      TupleDesc td = SPI_tuptable->tupdesc;
      bool isnull[6];
      Datum d[6];
      const char *parcel = NULL;
      Datum *pc_items = NULL;
      bool *pc_nulls = NULL;
      int n_pc = 0, k;
      const char **pcs = NULL;
      ArrayType *walk;
      MemoryContext old = MemoryContextSwitchTo(batch);
      for (c = 0; c < 6; ++c) d[c] = SPI_getbinval(tup, td, c + 1, &isnull[c]);
      if (isnull[0] || isnull[1] || isnull[4] || isnull[5])
        bad_stitch("a stitched face has a NULL face_id, source_face_id, is_infrastructure or walk");
      if (!isnull[2]) parcel = TextDatumGetCString(d[2]);
      if (!isnull[3]) {
        ArrayType *a = DatumGetArrayTypeP(d[3]);
        if (ARR_NDIM(a) > 1) bad_stitch("a stitched face's postcodes are not a one-dimensional array");
        deconstruct_array(a, TEXTOID, -1, false, TYPALIGN_INT, &pc_items, &pc_nulls, &n_pc);
        pcs = palloc(sizeof(char *) * (n_pc + 1));
        for (k = 0; k < n_pc; ++k) {
          if (pc_nulls[k]) bad_stitch("a stitched face's postcodes contain NULL");
          pcs[k] = TextDatumGetCString(pc_items[k]);
        }
      }
      walk = DatumGetArrayTypeP(d[5]);
      if (ARR_NDIM(walk) != 1 || ARR_HASNULL(walk))
        bad_stitch("a stitched face's walk must be a one-dimensional float8[] without NULLs");
      PPC_CALL(h,
               ppc_stitch_add_face(h->ctx, DatumGetInt32(d[0]), DatumGetInt32(d[1]), parcel, n_pc, pcs,
                                   DatumGetBool(d[4]), (const double *)ARR_DATA_PTR(walk), (size_t)ARR_DIMS(walk)[0]),
               "the stitched faces");
      MemoryContextSwitchTo(old);
    }
    MemoryContextReset(batch);
    SPI_freetuptable(SPI_tuptable);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
  MemoryContextDelete(batch);
}

Datum ppc_stitch_map(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcHandle *h;
  PpcGeomOut g;
  ppc_pipeline p;
  double snap;
  size_t k, n;
  int i;

  InitMaterializedSRF(fcinfo, 0);
  for (i = 0; i < 6; ++i)
    if (PG_ARGISNULL(i)) bad_stitch("the stitch's arguments must not be NULL");
  snap = PG_GETARG_FLOAT8(2);
  if (!(snap > 0) || !isfinite(snap)) bad_stitch("snap must be a positive number of metres");
  if (!isfinite(PG_GETARG_FLOAT8(3)) || !isfinite(PG_GETARG_FLOAT8(4))) bad_stitch("the origin must be finite");
  ppc_pipeline_init(&p, PPC_UNTIL_MAP);
  ppc_read_unreachable(fcinfo, 5, &p);

  ppc_geom_out_init(&g);
  h = ppc_handle_new(snap);
  PPC_CALL(h, ppc_stitch_begin(h->ctx, PG_GETARG_INT32(1), PG_GETARG_FLOAT8(3), PG_GETARG_FLOAT8(4)), NULL);
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  ppc_stitch_read_faces(h, PG_GETARG_OID(0));
  SPI_finish();
  PPC_CALL(h, ppc_run_stitch(h->ctx, !p.unreachable_null), "the stitch");
  ppc_debug_stats(h);

  n = ppc_stitch_face_count(h->ctx);
  for (k = 0; k < n; ++k) {
    ppc_stitch_face r;
    Datum values[STITCH_NATTS];
    bool nulls[STITCH_NATTS];
    if ((k & 1023) == 0) CHECK_FOR_INTERRUPTS();
    memset(nulls, true, sizeof nulls);
    ppc_stitch_face_get(h->ctx, k, &r);
    values[0] = CStringGetTextDatum("face"), nulls[0] = false;
    values[1] = Int32GetDatum(r.face_id), nulls[1] = false;
    if (r.n_postcodes > 0) values[2] = ppc_text_array(r.postcodes, r.n_postcodes), nulls[2] = false;
    if (r.iteration >= 0) values[3] = Int32GetDatum(r.iteration), nulls[3] = false;
    values[4] = Float8GetDatum(r.q), nulls[4] = false;
    if (r.region_id > 0) values[5] = Int32GetDatum(r.region_id), nulls[5] = false;
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  n = ppc_region_count(h->ctx);
  for (k = 0; k < n; ++k) {
    ppc_region_row r;
    Datum values[STITCH_NATTS];
    bool nulls[STITCH_NATTS];
    if ((k & 255) == 0) CHECK_FOR_INTERRUPTS();
    memset(nulls, false, sizeof nulls);
    ppc_region_get(h->ctx, k, &r);
    values[0] = CStringGetTextDatum("region");
    values[1] = Int32GetDatum(r.region_id);
    if (r.n_postcodes > 0) values[2] = ppc_text_array(r.postcodes, r.n_postcodes); else nulls[2] = true;
    nulls[3] = true;
    values[4] = Float8GetDatum(r.q);
    nulls[5] = true;
    values[6] = Int32GetDatum(r.n_faces);
    values[7] = Int32GetDatum(r.n_addressed);
    values[8] = Int32GetDatum(r.n_assigned);
    values[9] = Int32GetDatum(r.n_parts);
    values[10] = Float8GetDatum(r.area);
    values[11] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  return (Datum)0;
}
