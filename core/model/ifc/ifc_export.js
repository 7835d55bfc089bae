// covplan's IFC reader: triangulates an IFC file (IFC2X3, IFC4, IFC4X3) with web-ifc and writes
// the triangles with the BIM element each came from, for core/model/ifc_loader.cc.
//
//   node ifc_export.js MODEL.ifc OUT.bin
//
// Contract (the reader checks every count against the file's size):
//   "CPIFC001"                                      8 bytes
//   header: u64 length + UTF-8 JSON, the covplan.v1.IfcImportHeader message (bundle.proto):
//     schema, web_ifc_version, origin_offset_m, storeys [{global_id, name, elevation_m}],
//     elements [{global_id, ifc_class, name, storey, predefined_type, express_id}],
//     georeference (IfcSite's location and true north, IfcMapConversion; when the file has one)
//   vertices: u64 count + count × 3 float32 (x, y, z)
//   triangles: u64 count + count × 3 uint32 (indices into the vertices)
//   triangle_element: u64 count (= triangles) + count × uint32 (index into elements)
// Frame: the IFC's own project frame, Z up, metres (web-ifc applies the file's length unit and
// returns Y up: (x, y, z)_webifc = (x, z, -y)_ifc, rotated back here). Coordinates are computed
// in double; when the model lies far from its origin (float32 would lose millimetres) the whole
// metres of its centre are subtracted and reported as origin_offset_m, so the reader adds them
// back to every output.
// Every element with geometry is written, IfcSpace and IfcOpeningElement included: which
// classes navigate, occlude or are targets is decided by the reader's options.
// Errors: a message on stderr starting "covplan-ifc: error: " and exit code 2; web-ifc's own
// log lines go to stderr too.
'use strict';
const fs = require('fs');
const path = require('path');

const kFarFromOrigin_m = 2000;  // float32 spacing there is 0.12 mm

function fail(message) {
  process.stderr.write('covplan-ifc: error: ' + message + '\n');
  process.exit(2);
}

function text(attr) {
  return attr && typeof attr.value === 'string' ? attr.value : '';
}

function number(attr) {
  if (attr == null) return 0;
  if (typeof attr.value === 'number') return attr.value;
  if (typeof attr._representationValue === 'number') return attr._representationValue;
  const v = Number(attr.value);
  return Number.isFinite(v) ? v : 0;
}

const kSiPrefix = {EXA: 1e18, PETA: 1e15, TERA: 1e12, GIGA: 1e9, MEGA: 1e6, KILO: 1e3, HECTO: 1e2,
  DECA: 1e1, DECI: 1e-1, CENTI: 1e-2, MILLI: 1e-3, MICRO: 1e-6, NANO: 1e-9};

// Metres per unit of a length unit (IfcSIUnit with its prefix, or IfcConversionBasedUnit);
// null for another kind of unit.
function metresPerUnit(api, model, unit) {
  if (!unit || !unit.UnitType || unit.UnitType.value !== 'LENGTHUNIT') return null;
  if (unit.Prefix !== undefined || unit.Name && unit.Name.value === 'METRE') {
    return unit.Prefix && unit.Prefix.value ? kSiPrefix[unit.Prefix.value] || 1 : 1;
  }
  if (unit.ConversionFactor) {  // IfcConversionBasedUnit: factor × its base unit
    const m = api.GetLine(model, unit.ConversionFactor.value);
    const base = m && m.UnitComponent ? api.GetLine(model, m.UnitComponent.value) : null;
    const basePrefix = base && base.Prefix && base.Prefix.value ? kSiPrefix[base.Prefix.value] : 1;
    const factor = m ? number(m.ValueComponent) : 0;
    if (factor > 0) return factor * (basePrefix || 1);
  }
  return null;
}

function lengthUnitScale(api, model, WebIFC) {
  const assignments = api.GetLineIDsWithType(model, WebIFC.IFCUNITASSIGNMENT);
  for (let i = 0; i < assignments.size(); i++) {
    for (const ref of api.GetLine(model, assignments.get(i)).Units || []) {
      const scale = metresPerUnit(api, model, api.GetLine(model, ref.value));
      if (scale !== null) return scale;
    }
  }
  return 1;
}

// An IfcCompoundPlaneAngleMeasure (degrees, minutes, seconds, millionths of a second, each with
// the angle's sign) in degrees; null when absent.
function compoundAngle(attr) {
  const parts = attr && Array.isArray(attr.value) ? attr.value.map(Number) : null;
  if (!parts || parts.length < 3 || !parts.every(Number.isFinite)) return null;
  return parts[0] + parts[1] / 60 + (parts[2] + (parts[3] || 0) / 1e6) / 3600;
}

// The georeference message of bundle.proto, or null when the file says nothing of it.
function georeference(api, model, WebIFC, unitScale) {
  const g = {};
  const sites = api.GetLineIDsWithType(model, WebIFC.IFCSITE);
  for (let i = 0; i < sites.size() && !g.has_site_location; i++) {
    const s = api.GetLine(model, sites.get(i));
    const lat = compoundAngle(s.RefLatitude), lon = compoundAngle(s.RefLongitude);
    if (lat === null || lon === null || Math.abs(lat) > 90 || Math.abs(lon) > 180) continue;
    Object.assign(g, {has_site_location: true, latitude_deg: lat, longitude_deg: lon,
                      elevation_m: number(s.RefElevation) * unitScale});
  }
  const contexts = api.GetLineIDsWithType(model, WebIFC.IFCGEOMETRICREPRESENTATIONCONTEXT);
  for (let i = 0; i < contexts.size(); i++) {
    const c = api.GetLine(model, contexts.get(i));
    if (c.TrueNorth && g.true_north_deg === undefined) {
      const d = api.GetLine(model, c.TrueNorth.value);
      const r = (d && d.DirectionRatios || []).map(number);
      if (r.length >= 2 && Math.hypot(r[0], r[1]) > 0) {
        g.true_north_deg = Math.atan2(-r[0], r[1]) * 180 / Math.PI;  // from +y, ccw
      }
    }
  }
  const conversions = api.GetLineIDsWithType(model, WebIFC.IFCMAPCONVERSION);
  if (conversions.size() > 0) {
    const m = api.GetLine(model, conversions.get(0));
    const crs = m.TargetCRS ? api.GetLine(model, m.TargetCRS.value) : null;
    const a = m.XAxisAbscissa ? number(m.XAxisAbscissa) : 1;
    const b = m.XAxisOrdinate ? number(m.XAxisOrdinate) : 0;
    // Eastings and northings are in the CRS's map unit (the project's when it names none);
    // Scale takes project units to map units. Written here in metres, scale per model metre.
    const mapUnit = crs && crs.MapUnit ? metresPerUnit(api, model, api.GetLine(model, crs.MapUnit.value)) : null;
    const perMapUnit = mapUnit || unitScale;
    Object.assign(g, {has_map_conversion: true, crs_name: crs ? text(crs.Name) : '',
                      eastings: number(m.Eastings) * perMapUnit,
                      northings: number(m.Northings) * perMapUnit,
                      orthogonal_height: number(m.OrthogonalHeight) * perMapUnit,
                      x_axis_abscissa: a, x_axis_ordinate: b,
                      scale: (m.Scale ? number(m.Scale) : 1) * perMapUnit / unitScale});
  }
  return g.has_site_location || g.has_map_conversion ? g : null;
}

async function main() {
  const [inPath, outPath] = process.argv.slice(2);
  if (!inPath || !outPath) fail('usage: node ifc_export.js MODEL.ifc OUT.bin');
  let WebIFC;
  try {
    WebIFC = require('web-ifc');
  } catch (e) {
    fail('web-ifc is not installed (run `npm ci` in the covplan checkout): ' + e.message);
  }
  const webIfcVersion = JSON.parse(
      fs.readFileSync(path.join(path.dirname(require.resolve('web-ifc')), 'package.json'))).version;
  const bytes = new Uint8Array(fs.readFileSync(inPath));
  const head = Buffer.from(bytes.subarray(0, 64)).toString('latin1');
  if (!head.startsWith('ISO-10303-21')) {
    fail('not an IFC file: it does not start with ISO-10303-21 (an IFC STEP file)');
  }
  const api = new WebIFC.IfcAPI();
  await api.Init(undefined, true);
  let model;
  try {
    model = api.OpenModel(bytes, {COORDINATE_TO_ORIGIN: false, CIRCLE_SEGMENTS: 16});
  } catch (e) {
    fail('web-ifc could not open it: ' + e.message);
  }
  if (model < 0) fail('web-ifc could not open it (no readable STEP data)');
  const schema = api.GetModelSchema(model) || '';
  if (!/^IFC(2X3|4|4X\d.*)$/i.test(schema)) {
    fail(`schema '${schema}' is not read (supported: IFC2X3, IFC4, IFC4X3)`);
  }

  // Storeys, and the storey of every element: spatial containment, climbed up through
  // aggregation (a flight is part of a stair, a space part of a storey).
  const storeys = [];
  const storeyIndex = new Map();
  const ids = api.GetLineIDsWithType(model, WebIFC.IFCBUILDINGSTOREY);
  for (let i = 0; i < ids.size(); i++) {
    const s = api.GetLine(model, ids.get(i));
    storeyIndex.set(s.expressID, storeys.length);
    storeys.push({global_id: text(s.GlobalId), name: text(s.Name), elevation_m: 0,
                  elevation_file: number(s.Elevation)});
  }
  const containedIn = new Map();
  const rels = api.GetLineIDsWithType(model, WebIFC.IFCRELCONTAINEDINSPATIALSTRUCTURE);
  for (let i = 0; i < rels.size(); i++) {
    const r = api.GetLine(model, rels.get(i));
    for (const e of r.RelatedElements || []) containedIn.set(e.value, r.RelatingStructure.value);
  }
  const partOf = new Map();
  const aggs = api.GetLineIDsWithType(model, WebIFC.IFCRELAGGREGATES);
  for (let i = 0; i < aggs.size(); i++) {
    const r = api.GetLine(model, aggs.get(i));
    for (const e of r.RelatedObjects || []) partOf.set(e.value, r.RelatingObject.value);
  }
  const storeyOf = (id) => {
    for (let cur = id, guard = 0; cur !== undefined && guard < 64; guard++) {
      if (storeyIndex.has(cur)) return storeyIndex.get(cur);
      cur = containedIn.has(cur) ? containedIn.get(cur) : partOf.get(cur);
    }
    return -1;
  };

  // Geometry. web-ifc leaves IfcSpace and IfcOpeningElement out of StreamAllMeshes; spaces are
  // asked for separately (their floors are the only floor some architectural models have).
  const verts = [];
  const tris = [];
  const triElement = [];
  const elements = [];
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const take = (mesh) => {
    const id = mesh.expressID;
    const first = tris.length;
    for (let g = 0; g < mesh.geometries.size(); g++) {
      const placed = mesh.geometries.get(g);
      const geom = api.GetGeometry(model, placed.geometryExpressID);
      const v = api.GetVertexArray(geom.GetVertexData(), geom.GetVertexDataSize());
      const ix = api.GetIndexArray(geom.GetIndexData(), geom.GetIndexDataSize());
      const m = placed.flatTransformation;
      const base = verts.length / 3;
      for (let k = 0; k + 5 < v.length; k += 6) {  // x y z nx ny nz
        const x = v[k], y = v[k + 1], z = v[k + 2];
        const X = m[0] * x + m[4] * y + m[8] * z + m[12];
        const Y = m[1] * x + m[5] * y + m[9] * z + m[13];
        const Z = m[2] * x + m[6] * y + m[10] * z + m[14];
        const p = [X, -Z, Y];  // Y up -> Z up, a rotation: windings keep their sense
        for (let a = 0; a < 3; a++) {
          if (p[a] < lo[a]) lo[a] = p[a];
          if (p[a] > hi[a]) hi[a] = p[a];
        }
        verts.push(p[0], p[1], p[2]);
      }
      for (let k = 0; k + 2 < ix.length; k += 3) tris.push([base + ix[k], base + ix[k + 1], base + ix[k + 2]]);
      geom.delete();
    }
    if (tris.length === first) return;
    const line = api.GetLine(model, id);
    const index = elements.length;
    elements.push({
      express_id: id,
      global_id: text(line.GlobalId),
      ifc_class: api.GetNameFromTypeCode(api.GetLineType(model, id)),
      name: text(line.Name),
      predefined_type: text(line.PredefinedType),
      storey: storeyOf(id),
    });
    for (let t = first; t < tris.length; t++) triElement.push(index);
  };
  api.StreamAllMeshes(model, take);
  api.StreamAllMeshesWithTypes(model, [WebIFC.IFCSPACE], take);
  if (tris.length === 0) fail('the IFC file has no element with geometry web-ifc can triangulate');

  // Storey elevations in metres: IfcBuildingStorey.Elevation is in the project's length unit
  // (web-ifc scales the geometry by it): an IfcSIUnit with its prefix, or a conversion-based
  // unit (foot, inch) with its factor.
  const unitScale = lengthUnitScale(api, model, WebIFC);
  for (const s of storeys) {
    s.elevation_m = s.elevation_file * unitScale;
    delete s.elevation_file;
  }

  const offset = [0, 0, 0];
  for (let a = 0; a < 3; a++) {
    const centre = 0.5 * (lo[a] + hi[a]);
    if (Math.max(Math.abs(lo[a]), Math.abs(hi[a])) > kFarFromOrigin_m) offset[a] = Math.round(centre);
  }
  for (const s of storeys) s.elevation_m -= offset[2];

  const header = {
    schema,
    web_ifc_version: webIfcVersion,
    origin_offset_m: {x: offset[0], y: offset[1], z: offset[2]},
    storeys,
    elements,
  };
  const geo = georeference(api, model, WebIFC, unitScale);
  if (geo) header.georeference = geo;
  const json = Buffer.from(JSON.stringify(header), 'utf8');
  const nv = verts.length / 3, nt = tris.length;
  const out = Buffer.alloc(8 + 8 + json.length + 8 + nv * 12 + 8 + nt * 12 + 8 + nt * 4);
  let o = out.write('CPIFC001', 0, 'latin1');
  o = out.writeBigUInt64LE(BigInt(json.length), o);
  o += json.copy(out, o);
  o = out.writeBigUInt64LE(BigInt(nv), o);
  for (let i = 0; i < verts.length; i++) o = out.writeFloatLE(verts[i] - offset[i % 3], o);
  o = out.writeBigUInt64LE(BigInt(nt), o);
  for (const t of tris) {
    o = out.writeUInt32LE(t[0], o);
    o = out.writeUInt32LE(t[1], o);
    o = out.writeUInt32LE(t[2], o);
  }
  o = out.writeBigUInt64LE(BigInt(nt), o);
  for (const e of triElement) o = out.writeUInt32LE(e, o);
  fs.writeFileSync(outPath, out);
  api.CloseModel(model);
}

main().catch((e) => fail(e && e.message ? e.message : String(e)));
