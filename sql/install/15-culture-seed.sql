-- Seed list for ppc.culture_code: AKR "soort cultuur onbebouwd" codes.
--
-- kind decides whether ppc treats a parcel as infrastructure ('road', 'rail',
-- 'water' are split at their skeleton and shared out over their neighbours;
-- 'other' is an ordinary parcel).  Codes and descriptions are the Kadaster
-- AKR domain values exactly as they occur in the AKR KOT exchange file
-- (Amsterdam sample, KOT_20150616, columns SoortCultuurOnbebouwdDomein /
-- OmschrijvingSoortCultuurOnbebouwdDomein).  Codes absent from this table are
-- treated as non-infrastructure.
--
-- Non-AKR datasets map their own classes onto these codes in their loaders:
--   Cambridge ML 'ROAD' -> 41, 'RR' -> 44
--   BGT wegdeel / ondersteunendwegdeel -> 41, spoor -> 44,
--       waterdeel / ondersteunendwaterdeel -> 89
INSERT INTO ppc.culture_code(code, kind, description) VALUES
    ('41', 'road',  'VERHARDE WEGEN'),
    ('44', 'rail',  'SPOORWEGEN'),
    ('85', 'water', 'BINNENVAARTHAVENS'),
    ('89', 'water', 'OVERIG WATER'),
    ('25', 'other', 'DELFSTOFWINNING'),
    ('34', 'other', 'WONEN MET LABORATORIA'),
    ('55', 'other', 'PARKEN EN PLANTSOENEN'),
    ('57', 'other', 'ERF EN TUIN'),
    ('63', 'other', 'GRASLAND'),
    ('92', 'other', 'BOUWTERREIN VOOR BEDRIJVIGHEID'),
    ('93', 'other', 'BOUWTERREIN VOOR OVERIGE BESTEMMINGEN'),
    ('99', 'other', 'DIVERSEN EN OVERIGE GRONDEN');

-- pg_restore runs CREATE EXTENSION (which seeds the table) and then copies
-- the dumped rows back: a row whose code is there already replaces it, so
-- the user's edits survive a dump and restore (a seed row the user deleted
-- comes back). The same holds for an INSERT of an existing code.
CREATE FUNCTION ppc._ppc_culture_code_upsert() RETURNS trigger
LANGUAGE plpgsql SET search_path = pg_catalog, pg_temp AS $$
BEGIN
  UPDATE ppc.culture_code c SET kind = NEW.kind, description = NEW.description
  WHERE c.code OPERATOR(pg_catalog.=) NEW.code;
  IF FOUND THEN RETURN NULL; END IF;
  RETURN NEW;
END
$$;
CREATE TRIGGER culture_code_upsert BEFORE INSERT ON ppc.culture_code
  FOR EACH ROW EXECUTE FUNCTION ppc._ppc_culture_code_upsert();
