-- ---- culture codes checked by shape (issue 20 item 3) ----
--
-- ppc_culture_check(edges, parcels, ..., max_width, min_elongation,
-- min_area, all_faces) classifies each M1 face by its shape and lists the
-- parcels whose culture code the shape contradicts:
--   looks_like_infrastructure  not coded road, rail or water, no postcode,
--                              yet long and narrow like a road or a ditch
--   addressed_infrastructure   coded road, rail or water, yet compact and
--                              with a postcode, like a house plot
-- A face's shape: width = 2 area / perimeter (a strip's width), elongation
-- = perimeter^2 / (4 area) (a strip's length over its width; a square 4, a
-- circle pi). Its shape says infrastructure when it has no postcode, its
-- width is at most max_width m, its elongation at least min_elongation and
-- its area at least min_area m^2. The score (0..1) says how far the shape
-- is from the code:
--   looks_like_infrastructure: min(1, e / (2 min_elongation))
--       * (1 - width / max_width) * (1 if it touches a face coded
--       infrastructure, else 0.5)
--   addressed_infrastructure: (min_elongation - e) / (min_elongation - 4),
--       clamped to 0..1 (a square plot: 1)
-- With all_faces every face with a parcel is returned, finding NULL where
-- shape and code agree. A NOTICE gives the agreement by area: the share of
-- the shape-infrastructure area that is coded so (precision) and of the
-- coded area that the shape finds (recall). Rows come in face_id order.

CREATE FUNCTION ppc_culture_check(
  edges regclass, parcels regclass,
  edge_geom_column name DEFAULT 'geom', parcel_id_column name DEFAULT 'parcel_id',
  location_column name DEFAULT 'geom', culture_column name DEFAULT 'culture_code',
  postcode_column name DEFAULT 'postcode', snap float8 DEFAULT 0.001, arc_tolerance float8 DEFAULT 0.01,
  infrastructure_codes text[] DEFAULT NULL,
  extent geometry DEFAULT NULL, gap_area float8 DEFAULT 1000, stray_points text DEFAULT 'ignore',
  max_width float8 DEFAULT 25, min_elongation float8 DEFAULT 8, min_area float8 DEFAULT 500,
  all_faces boolean DEFAULT false)
RETURNS TABLE(parcel_id text, face_id integer, culture_code text, coded_kind text, shape_kind text,
              finding text, score float8, width float8, elongation float8, touches_infrastructure boolean,
              area float8, geom geometry)
LANGUAGE plpgsql VOLATILE AS $$
DECLARE
  n_faces bigint;
  n_like bigint;
  n_addr bigint;
  a_both float8;
  a_shape float8;
  a_coded float8;
  r record;
BEGIN
  IF max_width IS NULL OR min_elongation IS NULL OR min_area IS NULL OR all_faces IS NULL THEN
    RAISE EXCEPTION 'ppc: max_width, min_elongation, min_area and all_faces must not be NULL'
      USING ERRCODE = 'null_value_not_allowed';
  END IF;
  IF NOT (max_width > 0) OR max_width IN ('Infinity'::float8, 'NaN'::float8) THEN
    RAISE EXCEPTION 'ppc: max_width must be a positive number of metres, got %', max_width
      USING HINT = 'The widest a road or ditch may be (2 area / perimeter), e.g. 25.', ERRCODE = 'invalid_parameter_value';
  END IF;
  IF NOT (min_elongation > 4) OR min_elongation IN ('Infinity'::float8, 'NaN'::float8) THEN
    RAISE EXCEPTION 'ppc: min_elongation must be a number above 4, got %', min_elongation
      USING HINT = 'perimeter^2 / (4 area): 4 for a square, about length / width for a strip; e.g. 8.',
            ERRCODE = 'invalid_parameter_value';
  END IF;
  IF NOT (min_area >= 0) OR min_area IN ('Infinity'::float8, 'NaN'::float8) THEN
    RAISE EXCEPTION 'ppc: min_area must be 0 or a positive number of m^2, got %', min_area
      USING ERRCODE = 'invalid_parameter_value';
  END IF;

  n_faces := 0; n_like := 0; n_addr := 0; a_both := 0; a_shape := 0; a_coded := 0;
  FOR r IN
    WITH f AS MATERIALIZED (
      SELECT f.face_id, f.parcel_id, f.culture_code, f.postcodes, f.area, f.geom,
             CASE WHEN infrastructure_codes IS NOT NULL
                    THEN CASE WHEN f.culture_code = ANY (infrastructure_codes) THEN 'infrastructure' ELSE 'other' END
                  ELSE coalesce((SELECT c.kind FROM ppc.culture_code c WHERE c.code = f.culture_code), 'other')
             END AS coded_kind,
             ST_Perimeter(f.geom) AS perimeter
        FROM @extschema@.ppc_faces(edges, parcels, edge_geom_column, parcel_id_column, location_column, culture_column,
                                   postcode_column, snap, arc_tolerance, infrastructure_codes, extent, gap_area, stray_points) f
       WHERE f.parcel_id IS NOT NULL),
    infra AS MATERIALIZED (
      SELECT ST_Union(f.geom) AS g FROM f WHERE f.coded_kind <> 'other'),
    m AS (
      SELECT f.*, 2 * f.area / f.perimeter AS w,
             f.perimeter * f.perimeter / (4 * f.area) AS e
        FROM f WHERE f.area > 0 AND f.perimeter > 0),
    s AS (
      SELECT m.*,
             (m.postcodes IS NULL AND m.w <= max_width
              AND m.e >= min_elongation AND m.area >= min_area) AS shape_infra
        FROM m)
    SELECT s.*, CASE WHEN s.coded_kind = 'other' AND s.shape_infra THEN 'looks_like_infrastructure'
                     WHEN s.coded_kind <> 'other' AND s.postcodes IS NOT NULL
                          AND s.e < min_elongation THEN 'addressed_infrastructure' END AS fnd,
           (s.coded_kind = 'other' AND s.shape_infra
            AND coalesce((SELECT ST_Intersects(s.geom, i.g) FROM infra i WHERE i.g IS NOT NULL), false)) AS touches
      FROM s
     ORDER BY s.face_id
  LOOP
    n_faces := n_faces + 1;
    IF r.shape_infra THEN a_shape := a_shape + r.area; END IF;
    IF r.coded_kind <> 'other' THEN
      a_coded := a_coded + r.area;
      IF r.shape_infra THEN a_both := a_both + r.area; END IF;
    END IF;
    IF r.fnd = 'looks_like_infrastructure' THEN n_like := n_like + 1;
    ELSIF r.fnd = 'addressed_infrastructure' THEN n_addr := n_addr + 1;
    END IF;
    CONTINUE WHEN NOT all_faces AND r.fnd IS NULL;
    parcel_id := r.parcel_id; face_id := r.face_id; culture_code := r.culture_code; coded_kind := r.coded_kind;
    shape_kind := CASE WHEN r.shape_infra THEN 'infrastructure' ELSE 'other' END;
    finding := r.fnd;
    score := CASE r.fnd
               WHEN 'looks_like_infrastructure' THEN
                 LEAST(1.0, r.e / (2 * min_elongation))
                   * GREATEST(0.0, 1.0 - r.w / max_width)
                   * CASE WHEN r.touches THEN 1.0 ELSE 0.5 END
               WHEN 'addressed_infrastructure' THEN
                 LEAST(1.0, GREATEST(0.0, (min_elongation - r.e)
                                          / (min_elongation - 4)))
             END;
    width := r.w; elongation := r.e; touches_infrastructure := r.touches; area := r.area; geom := r.geom;
    RETURN NEXT;
  END LOOP;
  RAISE NOTICE 'ppc: culture check: % faces with a parcel; % look like infrastructure but are not coded so, % are coded infrastructure but addressed and compact; by area the shape agrees with the codes: precision %, recall %',
               n_faces, n_like, n_addr,
               CASE WHEN a_shape > 0 THEN round((a_both / a_shape)::numeric, 3)::text ELSE 'n/a' END,
               CASE WHEN a_coded > 0 THEN round((a_both / a_coded)::numeric, 3)::text ELSE 'n/a' END;
END
$$;
