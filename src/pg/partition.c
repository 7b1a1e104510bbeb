/*
 * ppc PostgreSQL layer: one partition of a partitioned build
 * (docs/partitioned.md). _ppc_partition_faces() runs M1 and M2 on the edges
 * and parcels it is given (the caller's views of a partition's halo box)
 * with the whole input's origin and the box as the frame, and returns the
 * faces the partition owns ('face' rows, with the keys the stitch orders
 * them by and their boundaries as halfedge walks for the stitch's M3 and
 * M4), the own parcels whose faces reach the frame ('need' rows,
 * with the box the halo must grow past, in `key`) and the anomalies that
 * are the partition's ('anomaly' rows: parcel_id, origin the anomaly's
 * kind, m1_key the M1 face it names, geom, detail). Its arguments are
 * ppc_build_map()'s, with the partition's parcel ids in place of the map
 * name and the frame, open sides and origin after them.
 */
#include "ppc_pg.h"

#include "catalog/pg_type.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/lsyscache.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_partition_faces);

#define PARTITION_NATTS 12

/* A float8[] of n doubles (n < 2^27: the walk of a face). */
static Datum float8_array(const double *v, size_t n) {
  ArrayType *a;
  int dims[1], lbs[1] = {1};
  size_t bytes;
  if (n >= ((size_t)1 << 27))
    ereport(ERROR, (errcode(ERRCODE_PROGRAM_LIMIT_EXCEEDED),
                    errmsg("ppc: a face's boundary has %zu coordinates, more than a partition row can hold", n),
                    errhint("Split the face's parcel, or build without partition_column.")));
  dims[0] = (int)n;
  bytes = ARR_OVERHEAD_NONULLS(1) + n * sizeof(float8);
  a = (ArrayType *)palloc0(bytes);
  SET_VARSIZE(a, bytes);
  a->ndim = 1;
  a->dataoffset = 0;
  a->elemtype = FLOAT8OID;
  memcpy(ARR_DIMS(a), dims, sizeof dims);
  memcpy(ARR_LBOUND(a), lbs, sizeof lbs);
  if (n) memcpy(ARR_DATA_PTR(a), v, n * sizeof(float8));
  return PointerGetDatum(a);
}

static void bad_internal(const char *what) {
  ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: %s", what),
                  errhint("_ppc_partition_faces() is an internal function of the partitioned build "
                          "(docs/partitioned.md).")));
}

Datum ppc_partition_faces(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcInputArgs a;
  ppc_pipeline p;
  PpcHandle *h;
  PpcGeomOut g;
  ArrayType *own, *frame;
  Datum *own_items = NULL;
  bool *own_nulls = NULL;
  int n_own = 0, i, open_sides;
  double box[4], origin_x, origin_y;
  size_t k, n;

  InitMaterializedSRF(fcinfo, 0);
  if (PG_NARGS() != 27 || PG_ARGISNULL(2) || PG_ARGISNULL(23) || PG_ARGISNULL(24) || PG_ARGISNULL(25) ||
      PG_ARGISNULL(26))
    bad_internal("the partition's parcel ids, frame, open sides and origin must not be NULL");
  own = PG_GETARG_ARRAYTYPE_P(2);
  frame = PG_GETARG_ARRAYTYPE_P(23);
  if (ARR_NDIM(frame) != 1 || ARR_DIMS(frame)[0] != 4 || ARR_HASNULL(frame) || ARR_ELEMTYPE(frame) != FLOAT8OID)
    bad_internal("the partition's frame must be float8[4] (x0, y0, x1, y1) without NULLs");
  memcpy(box, ARR_DATA_PTR(frame), sizeof box);
  open_sides = PG_GETARG_INT32(24);
  origin_x = PG_GETARG_FLOAT8(25);
  origin_y = PG_GETARG_FLOAT8(26);
  deconstruct_array(own, TEXTOID, -1, false, TYPALIGN_INT, &own_items, &own_nulls, &n_own);
  for (i = 0; i < n_own; ++i)
    if (own_nulls[i]) bad_internal("the partition's parcel ids must not contain NULL");

  ppc_pipeline_init(&p, PPC_UNTIL_SKELETON);
  ppc_read_input_args(fcinfo, &a, 3);
  ppc_read_build_options(fcinfo, 11, &p);
  ppc_read_territory_args(fcinfo, &a, 19);
  ppc_read_unreachable(fcinfo, 22, &p);
  if (p.two_phase || p.split_multi)
    ereport(ERROR, (errcode(ERRCODE_FEATURE_NOT_SUPPORTED),
                    errmsg("ppc: a partitioned build cannot use two_phase or split_multi yet"),
                    errhint("Build without partition_column, or without those options (docs/partitioned.md).")));
  p.partition = 1;

  ppc_geom_out_init(&g);
  h = ppc_handle_new(a.snap);
  ppc_handle_quiet(h);
  PPC_CALL(h, ppc_set_origin_below(h->ctx, origin_x, origin_y), NULL);
  PPC_CALL(h, ppc_set_partition_frame(h->ctx, box[0], box[1], box[2], box[3], open_sides), NULL);
  for (i = 0; i < n_own; ++i) {
    char *id = TextDatumGetCString(own_items[i]);
    PPC_CALL(h, ppc_add_own_parcel(h->ctx, id), NULL);
    pfree(id);
  }
  ppc_read_input(h, &a);
  ppc_run_pipeline(h, &p);

  n = ppc_partition_face_count(h->ctx);
  for (k = 0; k < n; ++k) {
    ppc_partition_face r;
    Datum values[PARTITION_NATTS];
    bool nulls[PARTITION_NATTS] = {false};
    if ((k & 1023) == 0) CHECK_FOR_INTERRUPTS();
    ppc_partition_face_get(h->ctx, k, &r);
    values[0] = CStringGetTextDatum("face");
    if (r.face.parcel_id) values[1] = CStringGetTextDatum(r.face.parcel_id); else nulls[1] = true;
    if (r.face.culture) values[2] = CStringGetTextDatum(r.face.culture); else nulls[2] = true;
    if (r.face.n_postcodes > 0) values[3] = ppc_text_array(r.face.postcodes, r.face.n_postcodes); else nulls[3] = true;
    values[4] = BoolGetDatum(r.face.is_infrastructure != 0);
    values[5] = CStringGetTextDatum(r.face.origin);
    values[6] = Float8GetDatum(r.face.area);
    values[7] = float8_array(r.key, 5);
    values[8] = float8_array(r.m1_key, 5);
    values[9] = ppc_geom_from_wkb(&g, r.face.wkb, r.face.wkb_len);
    {
      size_t nw;
      const double *w = ppc_partition_face_walk(h->ctx, k, &nw);
      values[10] = float8_array(w, nw);
    }
    nulls[11] = true;
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  n = ppc_partition_need_count(h->ctx);
  for (k = 0; k < n; ++k) {
    ppc_partition_need r;
    double b[4];
    Datum values[PARTITION_NATTS];
    bool nulls[PARTITION_NATTS] = {false};
    ppc_partition_need_get(h->ctx, k, &r);
    b[0] = r.x0, b[1] = r.y0, b[2] = r.x1, b[3] = r.y1;
    values[0] = CStringGetTextDatum("need");
    values[1] = CStringGetTextDatum(r.parcel_id);
    nulls[2] = nulls[3] = nulls[4] = nulls[5] = nulls[6] = nulls[8] = nulls[9] = nulls[10] = true;
    values[7] = float8_array(b, 4);
    nulls[11] = true;
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  n = ppc_partition_anomaly_count(h->ctx);
  for (k = 0; k < n; ++k) {
    ppc_partition_anomaly r;
    Datum values[PARTITION_NATTS];
    bool nulls[PARTITION_NATTS];
    memset(nulls, true, sizeof nulls);
    ppc_partition_anomaly_get(h->ctx, k, &r);
    values[0] = CStringGetTextDatum("anomaly"), nulls[0] = false;
    if (r.row.parcel_id) values[1] = CStringGetTextDatum(r.row.parcel_id), nulls[1] = false;
    values[5] = CStringGetTextDatum(r.row.kind), nulls[5] = false;
    if (r.has_m1_key) values[8] = float8_array(r.m1_key, 5), nulls[8] = false;
    if (r.row.wkb) values[9] = ppc_geom_from_wkb(&g, r.row.wkb, r.row.wkb_len), nulls[9] = false;
    if (r.row.detail && r.row.detail[0]) values[11] = CStringGetTextDatum(r.row.detail), nulls[11] = false;
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  return (Datum)0;
}
