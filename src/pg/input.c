/*
 * ppc PostgreSQL layer: checking the user's tables and columns and reading
 * edges and parcels through SPI (cursor, batches) into the core.
 *
 * SQL text is built only from quote_identifier()/quote_qualified_identifier()
 * of catalog names: no user string is ever concatenated unquoted.
 */
#include "ppc_pg.h"

#include <math.h>

#include "access/htup_details.h"
#include "access/relation.h"
#include "catalog/pg_class.h"
#include "catalog/pg_index.h"
#include "catalog/pg_type.h"
#include "executor/spi.h"
#include "miscadmin.h"
#include "utils/acl.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/lsyscache.h"
#include "utils/memutils.h"
#include "utils/rel.h"
#include "utils/relcache.h"
#include "utils/syscache.h"

#define PPC_BATCH 10000

typedef struct PpcRel {
  Oid relid;
  const char *argname; /* "edges" / "parcels" */
  char *qualname;      /* quoted, schema-qualified */
  char *display;       /* for messages */
  bool has_ctid;
} PpcRel;

static char *type_name_of(Oid typid) {
  HeapTuple tup = SearchSysCache1(TYPEOID, ObjectIdGetDatum(typid));
  char *name;
  if (!HeapTupleIsValid(tup)) return pstrdup("?");
  name = pstrdup(NameStr(((Form_pg_type)GETSTRUCT(tup))->typname));
  ReleaseSysCache(tup);
  return name;
}

static PpcRel open_rel(Oid relid, const char *argname) {
  PpcRel r;
  char *relname = get_rel_name(relid);
  char relkind;
  if (relname == NULL)
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_TABLE), errmsg("ppc: %s: relation with OID %u does not exist", argname, relid)));
  relkind = get_rel_relkind(relid);
  if (relkind != RELKIND_RELATION && relkind != RELKIND_VIEW && relkind != RELKIND_MATVIEW &&
      relkind != RELKIND_PARTITIONED_TABLE && relkind != RELKIND_FOREIGN_TABLE)
    ereport(ERROR, (errcode(ERRCODE_WRONG_OBJECT_TYPE), errmsg("ppc: %s: \"%s\" is not a table or view", argname, relname),
                    errhint("Pass a table, view or materialized view.")));
  r.relid = relid;
  r.argname = argname;
  r.qualname = quote_qualified_identifier(get_namespace_name(get_rel_namespace(relid)), relname);
  r.display = r.qualname;
  /* Row numbers in messages come from ctid, which needs SELECT on the whole
   * table: a caller with column privileges only gets row counts instead. */
  r.has_ctid = (relkind == RELKIND_RELATION || relkind == RELKIND_MATVIEW) &&
               pg_class_aclcheck(relid, GetUserId(), ACL_SELECT) == ACLCHECK_OK;
  if (pg_class_aclcheck(relid, GetUserId(), ACL_SELECT) != ACLCHECK_OK &&
      pg_attribute_aclcheck_all(relid, GetUserId(), ACL_SELECT, ACLMASK_ANY) != ACLCHECK_OK)
    ereport(ERROR, (errcode(ERRCODE_INSUFFICIENT_PRIVILEGE), errmsg("ppc: permission denied for table %s", r.display),
                    errhint("ppc functions run with your privileges: ask for SELECT on %s.", r.display)));
  return r;
}

typedef enum { COL_GEOMETRY, COL_ANY, COL_POSTCODE } ColKind;

/* Checks that the column exists and has a usable type; returns its type. */
static Oid require_column(const PpcRel *r, const char *col, const char *argname, ColKind kind) {
  AttrNumber att = get_attnum(r->relid, col);
  Oid typid;
  char *tname;
  if (att == InvalidAttrNumber || att < 0)
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_COLUMN), errmsg("ppc: table %s has no column \"%s\"", r->display, col),
                    errhint("Name the column with %s => '...'.", argname)));
  typid = get_atttype(r->relid, att);
  tname = type_name_of(typid);
  if (kind == COL_GEOMETRY && strcmp(tname, "geometry") != 0)
    ereport(ERROR, (errcode(ERRCODE_DATATYPE_MISMATCH),
                    errmsg("ppc: column \"%s\" of table %s is of type %s, not geometry", col, r->display, format_type_be(typid)),
                    errhint("Name a geometry column with %s => '...', or cast in a view.", argname)));
  if (kind == COL_POSTCODE) {
    Oid elem = get_element_type(typid);
    Oid base = OidIsValid(elem) ? elem : typid;
    if (base != TEXTOID && base != VARCHAROID && base != BPCHAROID)
      ereport(ERROR, (errcode(ERRCODE_DATATYPE_MISMATCH),
                      errmsg("ppc: column \"%s\" of table %s is of type %s, not text or text[]", col, r->display,
                             format_type_be(typid)),
                      errhint("Postcodes are text (one per parcel) or text[] (several per parcel).")));
  }
  return typid;
}

static const char *name_arg(FunctionCallInfo fcinfo, int i, const char *argname, bool nullable) {
  if (PG_ARGISNULL(i)) {
    if (nullable) return NULL;
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: argument %s must not be NULL", argname),
                    errhint("Name a column of the table, or leave the argument out for its default.")));
  }
  return pstrdup(NameStr(*PG_GETARG_NAME(i)));
}

void ppc_read_input_args(FunctionCallInfo fcinfo, PpcInputArgs *a, int rest) {
  const int d = rest - 2; /* the shift of the arguments after parcels */
  if (PG_ARGISNULL(0))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: argument edges must not be NULL"),
                    errhint("Pass the table of boundary polylines, e.g. 'lki_edges'.")));
  if (PG_ARGISNULL(1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: argument parcels must not be NULL"),
                    errhint("Pass the table of parcels, e.g. 'akr_parcels'.")));
  a->edges = PG_GETARG_OID(0);
  a->parcels = PG_GETARG_OID(1);
  a->edge_geom = name_arg(fcinfo, 2 + d, "edge_geom_column", false);
  a->parcel_id = name_arg(fcinfo, 3 + d, "parcel_id_column", false);
  a->location = name_arg(fcinfo, 4 + d, "location_column", false);
  a->culture = name_arg(fcinfo, 5 + d, "culture_column", true);
  a->postcode = name_arg(fcinfo, 6 + d, "postcode_column", true);
  if (PG_ARGISNULL(7 + d) || PG_ARGISNULL(8 + d))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: snap and arc_tolerance must not be NULL"),
                    errhint("Leave them out for their defaults (0.001 and 0.01 metres).")));
  a->snap = PG_GETARG_FLOAT8(7 + d);
  a->arc_tolerance = PG_GETARG_FLOAT8(8 + d);
  /* A grid finer than a micrometre makes coordinates of a country too
   * large for exact integer arithmetic on doubles; coarser than a
   * kilometre is no cadastre. */
  if (!(a->snap >= 1e-6) || a->snap > 1000)
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: snap must be between 0.000001 and 1000 metres, got %g", a->snap),
                    errhint("snap is the grid that coordinates are rounded to; the default is 0.001 (1 mm).")));
  /* An arc linearized finer than the grid its points are rounded to only
   * makes points (without bound as the tolerance goes to 0). */
  if (!(a->arc_tolerance >= a->snap) || isinf(a->arc_tolerance))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: arc_tolerance must be a finite number of metres of at least snap (%g), got %g", a->snap,
                           a->arc_tolerance),
                    errhint("arc_tolerance is the largest distance between an arc and its linearization; default 0.01.")));
  a->has_infra_codes = !PG_ARGISNULL(9 + d);
  a->infra_codes = a->has_infra_codes ? PG_GETARG_DATUM(9 + d) : (Datum)0;
  a->extent = (Datum)0;
  a->extent_type = InvalidOid;
  a->has_extent = false;
  a->gap_area = 1000;
  a->keep_stray_points = false;
  a->extent_summary = NULL;
  a->buildings = InvalidOid;
  a->has_buildings = false;
  a->building_tolerance = 0.05;
}

void ppc_read_building_args(FunctionCallInfo fcinfo, PpcInputArgs *a, int first) {
  a->has_buildings = !PG_ARGISNULL(first);
  a->buildings = a->has_buildings ? PG_GETARG_OID(first) : InvalidOid;
  if (PG_ARGISNULL(first + 1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: building_tolerance must not be NULL"),
                    errhint("Leave it out for the default 0.05 m.")));
  a->building_tolerance = PG_GETARG_FLOAT8(first + 1);
  /* footprints are snapped to the grid: a shrinking finer than it changes
   * nothing, and a footprint drawn along a parcel boundary would then only
   * touch the faces beside it */
  if (!(a->building_tolerance >= a->snap) || isinf(a->building_tolerance))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: building_tolerance must be a finite number of metres of at least snap (%g), got %g",
                           a->snap, a->building_tolerance),
                    errhint("A face counts as reached by a footprint where the footprint shrunk by building_tolerance "
                            "still overlaps it; the default is 0.05 m.")));
}

void ppc_read_territory_args(FunctionCallInfo fcinfo, PpcInputArgs *a, int first) {
  const char *stray;
  a->has_extent = !PG_ARGISNULL(first);
  a->extent = a->has_extent ? PG_GETARG_DATUM(first) : (Datum)0;
  a->extent_type = get_fn_expr_argtype(fcinfo->flinfo, first);
  if (PG_ARGISNULL(first + 1) || PG_ARGISNULL(first + 2))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: gap_area and stray_points must not be NULL"),
                    errhint("Leave them out for their defaults (1000 square metres and 'ignore').")));
  a->gap_area = PG_GETARG_FLOAT8(first + 1);
  if (!(a->gap_area >= 0) || isinf(a->gap_area))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: gap_area must be a finite number of square metres, 0 or more, got %g", a->gap_area),
                    errhint("Faces without parcel of at least gap_area are split like roads; 0 leaves them all to "
                            "region growing. The default is 1000.")));
  stray = text_to_cstring(PG_GETARG_TEXT_PP(first + 2));
  if (strcmp(stray, "ignore") == 0)
    a->keep_stray_points = false;
  else if (strcmp(stray, "keep") == 0)
    a->keep_stray_points = true;
  else
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: stray_points must be 'ignore' or 'keep', got \"%s\"", stray),
                    errhint("'ignore' (the default): a parcel's location point inside an infrastructure face of "
                            "another parcel does not give that face its postcode.")));
}

/* The extent argument, checked by PostGIS and read into the core. */
static void read_extent(PpcHandle *h, PpcInputArgs *a) {
  Oid types[2];
  Datum values[2];
  bool isnull;
  char *reason;
  Datum d;
  types[0] = a->extent_type;
  types[1] = FLOAT8OID;
  values[0] = a->extent;
  values[1] = Float8GetDatum(a->arc_tolerance);
  if (SPI_execute_with_args(
          "SELECT ST_AsEWKB(CASE WHEN ST_HasArc(g) THEN ST_CurveToLine(g, $2, 1, 1) ELSE g END), ST_IsValidReason(g), "
          "pg_catalog.json_build_object('srid', ST_SRID(g), 'type', ST_GeometryType(g), 'points', ST_NPoints(g), "
          "'area', pg_catalog.round(ST_Area(g)::numeric, 3), 'md5', pg_catalog.md5(ST_AsEWKB(g)))::text "
          "FROM (SELECT $1 AS g) s",
          2, types, values, NULL, true, 1) != SPI_OK_SELECT ||
      SPI_processed != 1)
    elog(ERROR, "ppc: could not read the extent");
  d = SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 2, &isnull);
  reason = isnull ? pstrdup("NULL") : TextDatumGetCString(d);
  if (strcmp(reason, "Valid Geometry") != 0) {
    ppc_handle_free(h);
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: the extent is not valid: %s", reason),
                    errhint("Repair it with ST_MakeValid(extent), or merge the territory's polygons with ST_Union().")));
  }
  {
    char *summary = SPI_getvalue(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 3);
    a->extent_summary = summary ? SPI_palloc(strlen(summary) + 1) : NULL; /* outlives SPI_finish */
    if (summary) strcpy(a->extent_summary, summary);
  }
  d = SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1, &isnull);
  if (isnull) elog(ERROR, "ppc: the extent has no WKB");
  {
    bytea *b = DatumGetByteaPP(d);
    PPC_CALL(h, ppc_add_extent(h->ctx, (const uint8_t *)VARDATA_ANY(b), VARSIZE_ANY_EXHDR(b), "the extent"),
             NULL);
  }
}

static void check_srid_projected(PpcHandle *h) {
  int32 srid = ppc_ctx_srid(h->ctx);
  Oid argtypes[1] = {INT4OID};
  Datum values[1];
  bool isnull;
  Datum d;
  values[0] = Int32GetDatum(srid);
  if (SPI_execute_with_args("SELECT coalesce(s.proj4text OPERATOR(pg_catalog.~~) '%+proj=longlat%' OR "
                            "s.srtext OPERATOR(pg_catalog.~~) 'GEOGCS%', false) "
                            "FROM spatial_ref_sys s WHERE s.srid OPERATOR(pg_catalog.=) $1",
                            1, argtypes, values, NULL, true, 1) != SPI_OK_SELECT)
    elog(ERROR, "ppc: could not read spatial_ref_sys");
  if (SPI_processed == 0) {
    if (srid == 0) return; /* no SRID: lookups then take points without one */
    ppc_handle_free(h);
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: SRID %d is not in spatial_ref_sys", srid),
                    errhint("Give the input a projected SRID that PostGIS knows (a row of spatial_ref_sys), e.g. "
                            "28992 for the Netherlands; lookups transform points to the map's SRID.")));
  }
  d = SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1, &isnull);
  if (!isnull && DatumGetBool(d)) {
    ppc_handle_free(h);
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: SRID %d is geographic (longitude/latitude), ppc needs a projected SRID in metres", srid),
                    errhint("Transform the input first, e.g. ST_Transform(geom, 28992) for the Netherlands.")));
  }
}

/* "row (block,offset)" from the row's ctid (column 1, as tidout writes
 * it), or "row n" where the relation has none (a view); in buf, without a
 * palloc: this runs for every input row. */
static const char *rowref(char *buf, size_t size, HeapTuple tup, TupleDesc td, uint64 n) {
  bool isnull;
  Datum d = SPI_getbinval(tup, td, 1, &isnull);
  if (!isnull) {
    ItemPointer tid = (ItemPointer)DatumGetPointer(d);
    snprintf(buf, size, "row (%u,%u)", ItemPointerGetBlockNumberNoCheck(tid), ItemPointerGetOffsetNumberNoCheck(tid));
  } else
    snprintf(buf, size, "row %llu", (unsigned long long)n);
  return buf;
}

/* Opens a cursor for the query; callers fetch in batches. */
static Portal open_cursor(const char *sql, int nargs, Oid *types, Datum *values, const char *nulls) {
  SPIPlanPtr plan = SPI_prepare(sql, nargs, types);
  Portal p;
  if (plan == NULL) elog(ERROR, "ppc: SPI_prepare failed: %s", SPI_result_code_string(SPI_result));
  p = SPI_cursor_open(NULL, plan, values, nulls, false);
  if (p == NULL) elog(ERROR, "ppc: SPI_cursor_open failed");
  return p;
}

static void read_edges(PpcHandle *h, const PpcInputArgs *a, const PpcRel *r, MemoryContext batch) {
  char *sql;
  Oid types[1] = {FLOAT8OID};
  Datum values[1];
  Portal portal;
  uint64 n = 0;
  char refbuf[64];
  char *context = psprintf("table %s, column %s", r->display, quote_identifier(a->edge_geom));
  values[0] = Float8GetDatum(a->arc_tolerance);
  sql = psprintf(
      "SELECT %s, CASE WHEN g IS NULL THEN NULL WHEN ST_HasArc(g) THEN ST_AsEWKB(ST_CurveToLine(g, $1, 1, 1)) "
      "ELSE ST_AsEWKB(g) END FROM (SELECT %s%s AS g FROM %s) s",
      r->has_ctid ? "c" : "NULL::tid", r->has_ctid ? "ctid AS c, " : "", quote_identifier(a->edge_geom), r->qualname);
  portal = open_cursor(sql, 1, types, values, NULL);
  for (;;) {
    uint64 i;
    SPI_cursor_fetch(portal, true, PPC_BATCH);
    if (SPI_processed == 0) break;
    for (i = 0; i < SPI_processed; ++i) {
      HeapTuple tup = SPI_tuptable->vals[i];
      TupleDesc td = SPI_tuptable->tupdesc;
      bool isnull;
      Datum d;
      MemoryContext old = MemoryContextSwitchTo(batch);
      ++n;
      d = SPI_getbinval(tup, td, 2, &isnull);
      if (isnull) {
        const char *ref = rowref(refbuf, sizeof refbuf, tup, td, n);
        ppc_handle_free(h);
        ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED),
                        errmsg("ppc: %s: the edge at %s is NULL", context, ref),
                        errhint("Pass a view without NULL geometries: WHERE %s IS NOT NULL.", quote_identifier(a->edge_geom))));
      }
      {
        bytea *b = DatumGetByteaPP(d);
        PPC_CALL(h, ppc_add_edge(h->ctx, (const uint8_t *)VARDATA_ANY(b), VARSIZE_ANY_EXHDR(b),
                                  rowref(refbuf, sizeof refbuf, tup, td, n)),
                 context);
      }
      MemoryContextSwitchTo(old);
    }
    SPI_freetuptable(SPI_tuptable);
    MemoryContextReset(batch);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
  if (n == 0) {
    ppc_handle_free(h);
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: table %s (edges) is empty", r->display),
                    errhint("Pass the table of parcel boundary polylines.")));
  }
}

static void read_parcels(PpcHandle *h, const PpcInputArgs *a, const PpcRel *r, Oid postcode_type, MemoryContext batch) {
  StringInfoData sql;
  Oid types[1] = {TEXTARRAYOID};
  Datum values[1];
  char nulls[1] = {' '};
  Portal portal;
  uint64 n = 0;
  char refbuf[64];
  char *context = psprintf("table %s", r->display);
  const char *cul = a->culture ? quote_identifier(a->culture) : NULL;

  initStringInfo(&sql);
  appendStringInfo(&sql, "SELECT %s, p.%s::text, ST_AsEWKB(p.%s), ", r->has_ctid ? "p.ctid" : "NULL::tid",
                   quote_identifier(a->parcel_id), quote_identifier(a->location));
  if (cul == NULL)
    appendStringInfoString(&sql, "NULL::text, false, ");
  else if (a->has_infra_codes)
    appendStringInfo(&sql, "p.%s::text, coalesce(p.%s::text = ANY($1), false), ", cul, cul);
  else
    appendStringInfo(&sql, "p.%s::text, coalesce(k.kind IN ('road', 'rail', 'water'), false), ", cul);
  if (a->postcode == NULL)
    appendStringInfoString(&sql, "NULL::text[] ");
  else if (OidIsValid(get_element_type(postcode_type)))
    appendStringInfo(&sql,
                     "(SELECT pg_catalog.array_agg(DISTINCT pg_catalog.btrim(e)) FROM pg_catalog.unnest(p.%s::text[]) e "
                     "WHERE e IS NOT NULL AND btrim(e) <> '') ",
                     quote_identifier(a->postcode));
  else
    appendStringInfo(&sql, "CASE WHEN btrim(p.%s::text) <> '' THEN ARRAY[btrim(p.%s::text)] END ",
                     quote_identifier(a->postcode), quote_identifier(a->postcode));
  appendStringInfo(&sql, "FROM %s p", r->qualname);
  if (cul != NULL && !a->has_infra_codes)
    appendStringInfo(&sql, " LEFT JOIN ppc.culture_code k ON k.code = p.%s::text", cul);
  if (a->has_infra_codes)
    values[0] = a->infra_codes;
  else {
    values[0] = (Datum)0;
    nulls[0] = 'n';
  }
  portal = open_cursor(sql.data, 1, types, values, nulls);
  for (;;) {
    uint64 i;
    SPI_cursor_fetch(portal, true, PPC_BATCH);
    if (SPI_processed == 0) break;
    for (i = 0; i < SPI_processed; ++i) {
      HeapTuple tup = SPI_tuptable->vals[i];
      TupleDesc td = SPI_tuptable->tupdesc;
      bool isnull, locnull, culnull, infranull, pcnull;
      Datum did, dloc, dcul, dinfra, dpc;
      char *id, *culture = NULL;
      const char **pcs = NULL;
      int npc = 0;
      MemoryContext old = MemoryContextSwitchTo(batch);
      ++n;
      did = SPI_getbinval(tup, td, 2, &isnull);
      if (isnull) {
        const char *ref = rowref(refbuf, sizeof refbuf, tup, td, n);
        ppc_handle_free(h);
        ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED),
                        errmsg("ppc: %s, column %s: the parcel id at %s is NULL", context, quote_identifier(a->parcel_id), ref),
                        errhint("Every parcel needs a unique id.")));
      }
      id = TextDatumGetCString(did);
      dloc = SPI_getbinval(tup, td, 3, &locnull);
      if (locnull) {
        ppc_handle_free(h);
        ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED),
                        errmsg("ppc: %s, column %s: parcel %s has no location point", context, quote_identifier(a->location), id),
                        errhint("Give every parcel a point inside it, e.g. ST_PointOnSurface(polygon).")));
      }
      dcul = SPI_getbinval(tup, td, 4, &culnull);
      if (!culnull) culture = TextDatumGetCString(dcul);
      dinfra = SPI_getbinval(tup, td, 5, &infranull);
      dpc = SPI_getbinval(tup, td, 6, &pcnull);
      if (!pcnull) {
        Datum *elems;
        bool *enulls;
        int k;
        deconstruct_array(DatumGetArrayTypeP(dpc), TEXTOID, -1, false, TYPALIGN_INT, &elems, &enulls, &npc);
        pcs = palloc(sizeof(char *) * (npc > 0 ? npc : 1));
        size_t total = 0;
        for (k = 0; k < npc; ++k) {
          size_t len;
          pcs[k] = enulls[k] ? "" : TextDatumGetCString(elems[k]);
          len = strlen(pcs[k]);
          total += len + 1;
          if (len > PPC_MAX_POSTCODE || total > PPC_MAX_POSTCODES + 1) {
            ppc_handle_free(h);
            ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                            len > PPC_MAX_POSTCODE
                                ? errmsg("ppc: %s, column %s: a postcode of parcel %s is %zu bytes long, at most %d are allowed",
                                         context, quote_identifier(a->postcode), id, len, PPC_MAX_POSTCODE)
                                : errmsg("ppc: %s, column %s: parcel %s has %d postcodes, more than %d bytes together",
                                         context, quote_identifier(a->postcode), id, npc, PPC_MAX_POSTCODES),
                            errhint("Postcodes are short codes such as 2628BX; a parcel's postcodes are stored "
                                    "joined with ',' as a key of the map's index.")));
          }
        }
      }
      {
        bytea *b = DatumGetByteaPP(dloc);
        PPC_CALL(h,
                 ppc_add_parcel(h->ctx, id, (const uint8_t *)VARDATA_ANY(b), VARSIZE_ANY_EXHDR(b), culture,
                                !infranull && DatumGetBool(dinfra), pcs, npc,
                                  rowref(refbuf, sizeof refbuf, tup, td, n)),
                 psprintf("%s, column %s", context, quote_identifier(a->location)));
      }
      MemoryContextSwitchTo(old);
    }
    SPI_freetuptable(SPI_tuptable);
    MemoryContextReset(batch);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
  if (n == 0) {
    ppc_handle_free(h);
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: table %s (parcels) is empty", r->display),
                    errhint("Pass the table of parcels: id, location point, culture code, postcode(s).")));
  }
}

/* The footprints: the geometry column "geom", else the table's only
 * geometry column; ids from the single-column primary key, else the row.
 * Each footprint goes to the core shrunk by building_tolerance (GEOS's
 * ST_Buffer), in the edges' SRID (transformed where both have one),
 * repaired with ST_MakeValid where invalid, arcs linearized. */
static void read_buildings(PpcHandle *h, const PpcInputArgs *a, MemoryContext batch) {
  PpcRel r = open_rel(a->buildings, "buildings");
  const char *geom = NULL, *id = NULL;
  char *context, *sql;
  Oid types[3] = {FLOAT8OID, INT4OID, FLOAT8OID};
  Datum values[3];
  Portal portal;
  uint64 n = 0;
  char refbuf[64];
  AttrNumber att = get_attnum(r.relid, "geom");
  if (att != InvalidAttrNumber && att > 0 && strcmp(type_name_of(get_atttype(r.relid, att)), "geometry") == 0)
    geom = "geom";
  else {
    Relation rel = relation_open(r.relid, AccessShareLock);
    TupleDesc td = RelationGetDescr(rel);
    int i, found = 0;
    for (i = 0; i < td->natts; ++i) {
      Form_pg_attribute at = TupleDescAttr(td, i);
      if (at->attisdropped || strcmp(type_name_of(at->atttypid), "geometry") != 0) continue;
      ++found;
      geom = pstrdup(NameStr(at->attname));
    }
    relation_close(rel, AccessShareLock);
    if (found != 1) {
      ppc_handle_free(h);
      ereport(ERROR, (errcode(ERRCODE_UNDEFINED_COLUMN),
                      errmsg("ppc: table %s (buildings) has %s geometry column and none named \"geom\"", r.display,
                             found == 0 ? "no" : "more than one"),
                      errhint("Pass a view with the footprints in a column named geom.")));
    }
  }
  {
    /* the single-column primary key, if any */
    Relation rel = relation_open(r.relid, AccessShareLock);
    Oid pk = RelationGetPrimaryKeyIndex(rel);
    if (OidIsValid(pk)) {
      HeapTuple t = SearchSysCache1(INDEXRELID, ObjectIdGetDatum(pk));
      if (HeapTupleIsValid(t)) {
        Form_pg_index ix = (Form_pg_index)GETSTRUCT(t);
        if (ix->indnatts == 1 && ix->indkey.values[0] > 0)
          id = pstrdup(NameStr(TupleDescAttr(RelationGetDescr(rel), ix->indkey.values[0] - 1)->attname));
        ReleaseSysCache(t);
      }
    }
    relation_close(rel, AccessShareLock);
  }
  context = psprintf("table %s, column %s (buildings)", r.display, quote_identifier(geom));
  values[0] = Float8GetDatum(a->building_tolerance);
  values[1] = Int32GetDatum(ppc_ctx_srid(h->ctx));
  values[2] = Float8GetDatum(a->arc_tolerance);
  sql = psprintf(
      "SELECT c, i, ST_Dimension(g), GeometryType(g), "
      "ST_AsEWKB(ST_Buffer(CASE WHEN ST_IsValid(g) THEN g ELSE ST_CollectionExtract(ST_MakeValid(g), 3) END, "
      "OPERATOR(pg_catalog.-) $1)) "
      "FROM (SELECT c, i, ST_Force2D(CASE WHEN ST_SRID(g) OPERATOR(pg_catalog.=) 0 OR $2 OPERATOR(pg_catalog.=) 0 "
      "OR ST_SRID(g) OPERATOR(pg_catalog.=) $2 THEN g ELSE ST_Transform(g, $2) END) AS g "
      "FROM (SELECT %s AS c, %s AS i, CASE WHEN ST_HasArc(t.%s) THEN ST_CurveToLine(t.%s, $3, 1, 1) ELSE t.%s END AS g "
      "FROM %s t WHERE t.%s IS NOT NULL AND NOT ST_IsEmpty(t.%s)) s) s",
      r.has_ctid ? "t.ctid" : "NULL::tid", id ? psprintf("t.%s::text", quote_identifier(id)) : "NULL::text",
      quote_identifier(geom), quote_identifier(geom), quote_identifier(geom), r.qualname, quote_identifier(geom),
      quote_identifier(geom));
  portal = open_cursor(sql, 3, types, values, NULL);
  for (;;) {
    uint64 i;
    SPI_cursor_fetch(portal, true, PPC_BATCH);
    if (SPI_processed == 0) break;
    for (i = 0; i < SPI_processed; ++i) {
      HeapTuple tup = SPI_tuptable->vals[i];
      TupleDesc td = SPI_tuptable->tupdesc;
      bool isnull;
      Datum d;
      const char *ref, *bid;
      MemoryContext old = MemoryContextSwitchTo(batch);
      ++n;
      ref = rowref(refbuf, sizeof refbuf, tup, td, n);
      bid = SPI_getvalue(tup, td, 2);
      if (bid == NULL) bid = ref;
      d = SPI_getbinval(tup, td, 3, &isnull);
      if (isnull || DatumGetInt32(d) != 2) {
        char *type = SPI_getvalue(tup, td, 4);
        ppc_handle_free(h);
        ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                        errmsg("ppc: %s: building %s is a %s, not a POLYGON or MULTIPOLYGON", context, bid,
                               type ? type : "NULL"),
                        errhint("Pass a view of the footprints only: WHERE ST_Dimension(%s) = 2.", quote_identifier(geom))));
      }
      d = SPI_getbinval(tup, td, 5, &isnull);
      if (!isnull) {
        bytea *b = DatumGetByteaPP(d);
        PPC_CALL(h, ppc_add_building(h->ctx, bid, (const uint8_t *)VARDATA_ANY(b), VARSIZE_ANY_EXHDR(b), ref), context);
      }
      MemoryContextSwitchTo(old);
    }
    SPI_freetuptable(SPI_tuptable);
    MemoryContextReset(batch);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
}

void ppc_read_input(PpcHandle *h, PpcInputArgs *a) {
  PpcRel edges = open_rel(a->edges, "edges");
  PpcRel parcels = open_rel(a->parcels, "parcels");
  Oid pctype = InvalidOid;
  MemoryContext batch;

  require_column(&edges, a->edge_geom, "edge_geom_column", COL_GEOMETRY);
  require_column(&parcels, a->parcel_id, "parcel_id_column", COL_ANY);
  require_column(&parcels, a->location, "location_column", COL_GEOMETRY);
  if (a->culture) require_column(&parcels, a->culture, "culture_column", COL_ANY);
  if (a->postcode) pctype = require_column(&parcels, a->postcode, "postcode_column", COL_POSTCODE);

  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  batch = AllocSetContextCreate(CurrentMemoryContext, "ppc input batch", ALLOCSET_DEFAULT_SIZES);
  PPC_CALL(h, ppc_set_territory_options(h->ctx, a->gap_area, a->keep_stray_points), NULL);
  read_edges(h, a, &edges, batch);
  read_parcels(h, a, &parcels, pctype, batch);
  if (a->has_extent) read_extent(h, a);
  check_srid_projected(h);
  if (a->has_buildings) read_buildings(h, a, batch);
  MemoryContextDelete(batch);
  SPI_finish();
}
