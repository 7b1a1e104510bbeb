/*
 * ppc PostgreSQL layer: steps M1-M3 as SQL. ppc_assign() returns the faces
 * after the skeleton split and the assignment: the rows ppc_build_map()
 * stores in ppc.map_face, without the region ids (M4 makes the regions).
 */
#include "ppc_pg.h"

#include "funcapi.h"
#include "miscadmin.h"
#include "utils/builtins.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_assign);

/* The pipeline options of ppc_assign() and ppc_build_map(): the skeleton
 * options from argument `first`, then skeletonize, two_phase and
 * split_multi. */
void ppc_read_build_options(FunctionCallInfo fcinfo, int first, ppc_pipeline *p) {
  static const char *const flags[3] = {"skeletonize", "two_phase", "split_multi"};
  int k;
  ppc_read_skeleton_options(fcinfo, first, false, &p->skeleton);
  for (k = 0; k < 3; ++k)
    if (PG_ARGISNULL(first + 5 + k))
      ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: %s must not be NULL", flags[k]),
                      errhint("Leave it out for its default.")));
  p->skeletonize = PG_GETARG_BOOL(first + 5);
  p->two_phase = PG_GETARG_BOOL(first + 6);
  p->split_multi = PG_GETARG_BOOL(first + 7);
}

void ppc_read_unreachable(FunctionCallInfo fcinfo, int arg, ppc_pipeline *p) {
  const char *v;
  if (PG_ARGISNULL(arg))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: unreachable must not be NULL"),
                    errhint("Leave it out for its default, 'nearest'.")));
  v = text_to_cstring(PG_GETARG_TEXT_PP(arg));
  if (strcmp(v, "nearest") == 0)
    p->unreachable_null = 0;
  else if (strcmp(v, "null") == 0)
    p->unreachable_null = 1;
  else
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: unreachable must be 'nearest' or 'null', got \"%s\"", v),
                    errhint("'nearest' (the default): faces region growing cannot reach take the postcode of the "
                            "nearest face with one; 'null': they keep none.")));
}

Datum ppc_assign(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcInputArgs a;
  ppc_pipeline p;
  PpcHandle *h;
  PpcGeomOut g;
  size_t i, n;

  InitMaterializedSRF(fcinfo, 0);
  ppc_pipeline_init(&p, PPC_UNTIL_ASSIGN);
  ppc_read_input_args(fcinfo, &a, 2);
  ppc_read_build_options(fcinfo, 10, &p);
  ppc_read_territory_args(fcinfo, &a, 18);
  ppc_read_unreachable(fcinfo, 21, &p);
  ppc_geom_out_init(&g);
  h = ppc_run_build(&a, &p);

  n = ppc_face_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_face_row r;
    Datum values[9];
    bool nulls[9] = {false};
    if ((i & 4095) == 0) CHECK_FOR_INTERRUPTS();
    ppc_face_get(h->ctx, i, &r);
    values[0] = Int32GetDatum(r.face_id);
    values[1] = Int32GetDatum(r.source_face_id);
    if (r.parcel_id) values[2] = CStringGetTextDatum(r.parcel_id); else nulls[2] = true;
    values[3] = CStringGetTextDatum(r.origin);
    if (r.n_postcodes > 0) values[4] = ppc_text_array(r.postcodes, r.n_postcodes); else nulls[4] = true;
    if (r.iteration >= 0) values[5] = Int32GetDatum(r.iteration); else nulls[5] = true;
    values[6] = Float8GetDatum(r.q);
    values[7] = Float8GetDatum(r.area);
    values[8] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  return (Datum)0;
}
