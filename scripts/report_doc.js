#!/usr/bin/env node
// Writes docs/report.md from docs/schema/*.schema.json: the field tables are
// the schemas' descriptions, so the page and the schemas cannot disagree.
// node scripts/report_doc.js           rewrites docs/report.md
// node scripts/report_doc.js --check   exits 1 when docs/report.md is stale
'use strict';
const fs = require('fs');
const path = require('path');
const root = path.join(__dirname, '..');
const dir = path.join(root, 'docs', 'schema');
const load = (f) => JSON.parse(fs.readFileSync(path.join(dir, f), 'utf8'));

function typeOf(s) {
  if (s.$ref) return `see ${s.$ref.replace('.schema.json', '')}`;
  if (s.const !== undefined) return JSON.stringify(s.const);
  let t = Array.isArray(s.type) ? s.type.join(' or ') : s.type || 'any';
  if (s.enum) t += `: ${s.enum.map((e) => '`' + e + '`').join(', ')}`;
  if (s.type === 'array' && s.minItems && s.minItems === s.maxItems) t = `${s.minItems} × ${typeOf(s.items)}`;
  if (s.minimum !== undefined) t += ` ≥ ${s.minimum}`;
  return t;
}

function rows(s, prefix, out) {
  const props = s.properties || {};
  const req = new Set(s.required || []);
  for (const [k, v] of Object.entries(props)) {
    const name = prefix + k;
    const desc = (v.description || '').replace(/\|/g, '\\|');
    out.push(`| \`${name}\` | ${typeOf(v).replace(/\|/g, '\\|')} | ${req.has(k) ? '' : 'optional; '}${desc} |`);
    if (v.properties) rows(v, name + '.', out);
    if (v.items && v.items.properties) rows(v.items, name + '[].', out);
  }
  return out;
}

function table(s) {
  return ['| field | type | meaning and unit |', '|---|---|---|', ...rows(s, '', [])].join('\n');
}

const estimate = load('estimate.schema.json');
const compare = load('compare.schema.json');
const experiment = load('experiment.schema.json');
const page = `# The JSON reports

<!-- Written by scripts/report_doc.js from docs/schema/*.schema.json; edit those, then run it.
     report::doc fails when this page is stale. -->

Every JSON file texres writes has a JSON Schema (draft-07) in \`docs/schema/\`, and the test
\`report::schemas\` validates the outputs of real runs against them with ajv
(\`tests/report_schemas.sh\`). The schemas refuse fields they do not describe, so a new
field is added here, in the schema, and in the code together; fields are added, never
renamed (pipelines read them).

Units: sizes in texels or pixels, memory in bytes as a GPU renderer holds a texture
without mips (width × height × 4 channels × bytes per channel: 1 for 8-bit images,
2 for 16-bit, 4 for float, whatever the file stores), densities in texels per UV unit,
MSE on the 8-bit scale (0–255 per channel, averaged over pixels and RGB), times in
milliseconds of wall clock.

## \`texres estimate --json OUT.json\` (\`estimate.schema.json\`)

${estimate.description || ''}${table(estimate)}

## A bake's \`OUTDIR/report.json\` (\`bake.schema.json\`)

The estimate's report for the sizes written (an image texres cannot decode is written at its
original size, and the report says so), with \`textures[].bake\` required on every texture:
what the bake did with it (the \`textures[].bake.*\` rows above).

## \`texres compare --json OUT.json\` (\`compare.schema.json\`)

${table(compare)}

## \`DIR/experiment.json\` of \`texres experiment\` (\`experiment.schema.json\`)

\`runs[].compare\` is a compare result (above), of the render with the new textures against
the render with the original ones.

${table(experiment)}
`;

const target = path.join(root, 'docs', 'report.md');
if (process.argv.includes('--check')) {
  const now = fs.existsSync(target) ? fs.readFileSync(target, 'utf8') : '';
  if (now !== page) {
    console.error('docs/report.md is stale: run node scripts/report_doc.js');
    process.exit(1);
  }
} else {
  fs.writeFileSync(target, page);
}
