// Validates a GLB with the Khronos glTF validator (npm gltf-validator, pinned in
// package-lock.json) and prints its report's issue counts as one JSON line:
//   node validate_glb.js FILE.glb
// {numErrors, numWarnings, messages: [first errors and warnings]}. Exit code 2 when it cannot
// read the file.
'use strict';
const fs = require('fs');
const validator = require('gltf-validator');

const file = process.argv[2];
let bytes;
try {
  bytes = new Uint8Array(fs.readFileSync(file));
} catch (e) {
  process.stderr.write('validate_glb: ' + e.message + '\n');
  process.exit(2);
}
validator.validateBytes(bytes, { maxIssues: 50 }).then((report) => {
  const issues = report.issues;
  process.stdout.write(JSON.stringify({
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    messages: issues.messages.filter((m) => m.severity <= 1)
      .slice(0, 10).map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`),
  }) + '\n');
}).catch((e) => {
  process.stderr.write('validate_glb: ' + (e && e.message ? e.message : String(e)) + '\n');
  process.exit(2);
});
