/*
 * The core's EWKB straight into PostGIS's geometry datum (GSERIALIZED
 * version 2, PostGIS 3), without going through ST_GeomFromEWKB: no bytea
 * copy, no LWGEOM, one write of the coordinates. A map's rows are millions
 * of geometries (6.9M at 1M parcels), and the parse-and-serialize of
 * PostGIS was a copy and a few allocations each.
 *
 * Only what the core writes takes this path: little-endian 2D EWKB of
 * points, lines, polygons and their multis and collections, with an SRID
 * in 1..999999 or none, rings of at least 4 closed points and lines of at
 * least 2 (what PostGIS's parser checks). Anything else goes through
 * PostGIS, which parses or refuses it as before. The layout and the
 * bounding box rules are PostGIS's (liblwgeom/gserialized2.c: a box of
 * float4 rounded outwards for every non-empty geometry but a point, a
 * line of 2 points or a multi of one such; a polygon's box is its outer
 * ring's). Once per backend the writer is checked against PostGIS on a
 * few samples; if a byte differs (another PostGIS, another format) the
 * fast path stays off and every geometry goes through PostGIS.
 */
#include "ppc_pg.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "utils/builtins.h"
#include "utils/memutils.h"

#define WKB_POINT 1
#define WKB_LINE 2
#define WKB_POLYGON 3
#define WKB_MULTIPOINT 4
#define WKB_MULTILINE 5
#define WKB_MULTIPOLYGON 6
#define WKB_COLLECTION 7
#define WKB_SRID_FLAG 0x20000000u
#define G2_BBOX 0x04
#define G2_VERSION 0x40
#define MAX_DEPTH 8

typedef struct Scan {
  const uint8_t *p, *end;
  double xmin, xmax, ymin, ymax;
  bool have_box;   /* a point was added to the box */
  uint64 npoints;  /* in the whole geometry */
  uint32 top_n;    /* the top geometry's count: points, rings or parts */
  size_t body;     /* bytes of the serialized body */
} Scan;

static inline bool take_u32(Scan *s, uint32 *v) {
  if (s->end - s->p < 4) return false;
  *v = (uint32)s->p[0] | (uint32)s->p[1] << 8 | (uint32)s->p[2] << 16 | (uint32)s->p[3] << 24;
  s->p += 4;
  return true;
}

static inline void scan_box(Scan *s, const uint8_t *xy, uint32 n) {
  uint32 i;
  for (i = 0; i < n; ++i) {
    double x, y;
    memcpy(&x, xy + 16 * (size_t)i, 8);
    memcpy(&y, xy + 16 * (size_t)i + 8, 8);
    if (!s->have_box) {
      s->xmin = s->xmax = x;
      s->ymin = s->ymax = y;
      s->have_box = true;
    } else {
      if (x < s->xmin) s->xmin = x;
      if (x > s->xmax) s->xmax = x;
      if (y < s->ymin) s->ymin = y;
      if (y > s->ymax) s->ymax = y;
    }
  }
}

/* One geometry (byte order, type, body) at s->p: checked, sized, boxed.
 * *type gets its WKB type. false: not for the fast path. */
static bool scan_geom(Scan *s, int depth, bool top, uint32 *type, int32 *srid) {
  uint32 t, n, i;
  if (depth > MAX_DEPTH || s->p >= s->end || *s->p != 1) return false; /* little-endian only */
  s->p++;
  if (!take_u32(s, &t)) return false;
  if (t & WKB_SRID_FLAG) {
    uint32 v;
    if (!top || !take_u32(s, &v)) return false;
    if ((int32)v < 1 || (int32)v > 999999) return false;
    *srid = (int32)v;
    t &= ~WKB_SRID_FLAG;
  } else if (top)
    *srid = 0;
  if (t < WKB_POINT || t > WKB_COLLECTION) return false; /* Z, M, curves: PostGIS */
  *type = t;
  s->body += 8;
  if (top) s->top_n = t == WKB_POINT ? 1 : 0; /* the others set it below */
  switch (t) {
    case WKB_POINT: {
      double x, y;
      if (s->end - s->p < 16) return false;
      memcpy(&x, s->p, 8);
      memcpy(&y, s->p + 8, 8);
      if (isnan(x) || isnan(y)) return false; /* POINT EMPTY: PostGIS */
      scan_box(s, s->p, 1);
      s->p += 16;
      s->body += 16;
      s->npoints += 1;
      return true;
    }
    case WKB_LINE:
      if (!take_u32(s, &n) || (n == 1) || (size_t)(s->end - s->p) / 16 < n) return false;
      if (top) s->top_n = n;
      scan_box(s, s->p, n);
      s->p += 16 * (size_t)n;
      s->body += 16 * (size_t)n;
      s->npoints += n;
      return true;
    case WKB_POLYGON:
      if (!take_u32(s, &n) || (size_t)(s->end - s->p) / 20 < n) return false;
      if (top) s->top_n = n;
      s->body += 4 * (size_t)n + (n % 2 ? 4 : 0);
      for (i = 0; i < n; ++i) {
        uint32 m;
        if (!take_u32(s, &m) || m < 4 || (size_t)(s->end - s->p) / 16 < m) return false;
        if (memcmp(s->p, s->p + 16 * ((size_t)m - 1), 16) != 0) return false; /* not closed: PostGIS */
        if (i == 0) scan_box(s, s->p, m); /* the outer ring's box, as PostGIS */
        s->p += 16 * (size_t)m;
        s->body += 16 * (size_t)m;
        s->npoints += m;
      }
      return true;
    default: {
      uint32 want = t == WKB_MULTIPOINT ? WKB_POINT : t == WKB_MULTILINE ? WKB_LINE : t == WKB_MULTIPOLYGON ? WKB_POLYGON : 0;
      if (!take_u32(s, &n) || (size_t)(s->end - s->p) / 9 < n) return false;
      if (top) s->top_n = n;
      for (i = 0; i < n; ++i) {
        uint32 sub;
        if (!scan_geom(s, depth + 1, false, &sub, srid)) return false;
        if (want && sub != want) return false;
      }
      return true;
    }
  }
}

/* The body again, written at out (sizes checked by scan_geom). */
static const uint8_t *write_geom(const uint8_t *p, uint8_t **out) {
  uint32 t, n, i;
  p++;
  memcpy(&t, p, 4); /* little-endian host: gserialize checks */
  p += 4;
  if (t & WKB_SRID_FLAG) p += 4;
  t &= ~WKB_SRID_FLAG;
  memcpy(*out, &t, 4);
  *out += 4;
  if (t == WKB_POINT) {
    n = 1;
    memcpy(*out, &n, 4);
    memcpy(*out + 4, p, 16);
    *out += 20;
    return p + 16;
  }
  memcpy(&n, p, 4);
  p += 4;
  memcpy(*out, &n, 4);
  *out += 4;
  if (t == WKB_LINE) {
    memcpy(*out, p, 16 * (size_t)n);
    *out += 16 * (size_t)n;
    return p + 16 * (size_t)n;
  }
  if (t == WKB_POLYGON) {
    const uint8_t *q = p;
    for (i = 0; i < n; ++i) { /* the ring sizes first, then padding, then the points */
      uint32 m;
      memcpy(&m, q, 4);
      memcpy(*out, &m, 4);
      *out += 4;
      q += 4 + 16 * (size_t)m;
    }
    if (n % 2) {
      memset(*out, 0, 4);
      *out += 4;
    }
    for (i = 0; i < n; ++i) {
      uint32 m;
      memcpy(&m, p, 4);
      memcpy(*out, p + 4, 16 * (size_t)m);
      *out += 16 * (size_t)m;
      p += 4 + 16 * (size_t)m;
    }
    return p;
  }
  for (i = 0; i < n; ++i) p = write_geom(p, out);
  return p;
}

/* PostGIS's next_float_down / next_float_up: the float box contains the
 * double one. */
static float float_down(double d) {
  float r;
  if (d > (double)FLT_MAX) return FLT_MAX;
  if (d <= (double)-FLT_MAX) return -FLT_MAX;
  r = (float)d;
  if ((double)r <= d) return r;
  return nextafterf(r, -FLT_MAX);
}

static float float_up(double d) {
  float r;
  if (d >= (double)FLT_MAX) return FLT_MAX;
  if (d < (double)-FLT_MAX) return -FLT_MAX;
  r = (float)d;
  if ((double)r >= d) return r;
  return nextafterf(r, FLT_MAX);
}

/* The geometry datum of wkb, or false (then PostGIS converts it). */
static bool gserialize(const uint8_t *wkb, size_t len, Datum *out) {
  Scan s;
  uint32 type;
  int32 srid = 0;
  bool bbox;
  size_t size;
  uint8_t *g, *w;
  uint16 one = 1;
  if (*(const uint8_t *)&one != 1) return false; /* the writer copies little-endian words */
  memset(&s, 0, sizeof s);
  s.p = wkb;
  s.end = wkb + len;
  if (!scan_geom(&s, 0, true, &type, &srid) || s.p != s.end) return false;
  /* lwgeom_needs_bbox, for a non-empty geometry (a point was boxed) */
  bbox = s.have_box && !(type == WKB_POINT || (type == WKB_LINE && s.npoints <= 2) ||
                         (type == WKB_MULTIPOINT && s.top_n == 1) ||
                         (type == WKB_MULTILINE && s.top_n == 1 && s.npoints <= 2));
  size = 8 + (bbox ? 16 : 0) + s.body;
  if (size > MaxAllocSize) return false;
  g = palloc(size);
  SET_VARSIZE(g, size);
  g[4] = (uint8_t)((srid & 0x001F0000) >> 16);
  g[5] = (uint8_t)((srid & 0x0000FF00) >> 8);
  g[6] = (uint8_t)(srid & 0x000000FF);
  g[7] = G2_VERSION | (bbox ? G2_BBOX : 0);
  w = g + 8;
  if (bbox) {
    float f[4];
    f[0] = float_down(s.xmin);
    f[1] = float_up(s.xmax);
    f[2] = float_down(s.ymin);
    f[3] = float_up(s.ymax);
    memcpy(w, f, 16);
    w += 16;
  }
  (void)write_geom(wkb, &w);
  if ((size_t)(w - g) != size) elog(ERROR, "ppc: internal error: a geometry of %zu bytes wrote %zu", size, (size_t)(w - g));
  *out = PointerGetDatum(g);
  return true;
}

/* Whether gserialize writes what PostGIS writes: checked once per backend
 * on samples of every shape the core writes. */
static int fast_ok = -1;

static bool same_as_postgis(PpcGeomOut *g, const char *hex) {
  bytea *wkb = DatumGetByteaPP(DirectFunctionCall2(binary_decode, CStringGetTextDatum(hex), CStringGetTextDatum("hex")));
  Datum ours, theirs;
  if (!gserialize((const uint8_t *)VARDATA_ANY(wkb), VARSIZE_ANY_EXHDR(wkb), &ours)) return false;
  theirs = FunctionCall1(&g->fn, PointerGetDatum(wkb));
  return VARSIZE_ANY(DatumGetPointer(theirs)) == VARSIZE_ANY(DatumGetPointer(ours)) &&
         memcmp(VARDATA_ANY(DatumGetPointer(theirs)), VARDATA_ANY(DatumGetPointer(ours)),
                VARSIZE_ANY_EXHDR(DatumGetPointer(ours))) == 0;
}

static bool fast_path_checked(PpcGeomOut *g) {
  /* EWKB in SRID 28992 (ST_AsEWKB): POINT(120 127); LINESTRING(0 0,1 1);
   * LINESTRING(121.2 127.4,0.1 2.3,-0.3 1e-7) (no float holds these);
   * POLYGON((0 0,10 0,10 10,0 10,0 0),(2 2,2 3,3 3,2 2)) (the box is the
   * outer ring's); MULTIPOLYGON(((0 0,2 0,0 2,0 0)),((-5 -5,-7 -5,-5 -6.1,
   * -5 -5))); MULTILINESTRING((1 2,3 4)) and MULTIPOINT((1 2)) (no box);
   * GEOMETRYCOLLECTION(POINT(0 0),LINESTRING(1 1,2 2.3)); LINESTRING EMPTY;
   * MULTIPOLYGON EMPTY; a triangle at Dutch RD coordinates */
  static const char *const samples[] = {
      "0101000020407100000000000000005e400000000000c05f40",
      "0102000020407100000200000000000000000000000000000000000000000000000000f03f000000000000f03f",
      "01020000204071000003000000cdcccccccc4c5e409a99999999d95f409a9999999999b93f66666666666602403333333333"
      "33d3bf48afbc9af2d77a3e",
      "0103000020407100000200000005000000000000000000000000000000000000000000000000002440000000000000000000"
      "0000000000244000000000000024400000000000000000000000000000244000000000000000000000000000000000040000"
      "0000000000000000400000000000000040000000000000004000000000000008400000000000000840000000000000084000"
      "000000000000400000000000000040",
      "0106000020407100000200000001030000000100000004000000000000000000000000000000000000000000000000000040"
      "0000000000000000000000000000000000000000000000400000000000000000000000000000000001030000000100000004"
      "00000000000000000014c000000000000014c00000000000001cc000000000000014c000000000000014c066666666666618"
      "c000000000000014c000000000000014c0",
      "01050000204071000001000000010200000002000000000000000000f03f0000000000000040000000000000084000000000"
      "00001040",
      "010400002040710000010000000101000000000000000000f03f0000000000000040",
      "01070000204071000002000000010100000000000000000000000000000000000000010200000002000000000000000000f0"
      "3f000000000000f03f00000000000000406666666666660240",
      "01020000204071000000000000",
      "01060000204071000000000000",
      "010300002040710000010000000400000074d3adf981c0f44082a75bf363481b419a99999921c1f440cdcccccc60481b41cd"
      "ccccccd8c0f4401953555585481b4174d3adf981c0f44082a75bf363481b41",
  };

  int k;
  if (fast_ok >= 0) return fast_ok == 1;
  fast_ok = 1;
  for (k = 0; k < (int)lengthof(samples); ++k)
    if (!same_as_postgis(g, samples[k])) {
      elog(DEBUG1, "ppc: sample %d is serialized differently by this PostGIS: geometries go through ST_GeomFromEWKB", k);
      fast_ok = 0;
      break;
    }
  return fast_ok == 1;
}

Datum ppc_geom_from_wkb(PpcGeomOut *g, const uint8_t *wkb, size_t len) {
  Datum d;
  if (fast_path_checked(g) && gserialize(wkb, len, &d)) return d;
  return FunctionCall1(&g->fn, PointerGetDatum(ppc_bytea(wkb, len)));
}
