// Prints the Khronos glTF validator's report (JSON) of a .glb/.gltf: node validate_gltf.js FILE.
// Exit 0 with the report, 3 when the gltf-validator package is not installed, 2 on other errors.
// The package is looked up as usual and in the project's npm folder (packaging/setup-deps.sh).
const fs = require('fs');
const path = require('path');
const os = require('os');
let validator;
for (const where of ['gltf-validator',
                     path.join(process.env.XDG_CACHE_HOME || path.join(os.homedir(), '.cache'), 'pointdrape/npm/node_modules/gltf-validator')]) {
  try { validator = require(where); break; } catch (e) { /* next */ }
}
if (!validator) { console.error('gltf-validator is not installed'); process.exit(3); }
const file = process.argv[2];
if (!file) { console.error('usage: node validate_gltf.js FILE'); process.exit(2); }
validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {maxIssues: 50})
  .then((report) => { console.log(JSON.stringify(report)); })
  .catch((error) => { console.error('validation failed: ' + error); process.exit(2); });
