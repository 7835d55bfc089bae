// Validates Kubernetes manifests offline against the API schemas bundled in kubernetes-models
// (generated from Kubernetes' OpenAPI definitions): every object of every YAML document in the
// given files must validate, and must be a kind we know (a typo in `kind` is an error, not a
// skip). Kustomization files are skipped: kustomize checks those when it renders.
//   node validate.mjs FILE...
import { readFileSync } from "node:fs";
import { parseAllDocuments } from "yaml";

let failures = 0, checked = 0;
for (const file of process.argv.slice(2)) {
  for (const doc of parseAllDocuments(readFileSync(file, "utf8"))) {
    if (doc.errors.length) {
      console.error(`${file}: YAML error: ${doc.errors[0].message}`);
      failures++;
      continue;
    }
    const obj = doc.toJS();
    if (obj === null || obj.kind === "Kustomization") continue;
    const where = `${file}: ${obj.kind}/${obj.metadata?.name}`;
    const [group, version] = obj.apiVersion.includes("/") ? obj.apiVersion.split("/")
                                                           : [null, obj.apiVersion];
    const module = group ? `kubernetes-models/${group}/${version}` : `kubernetes-models/${version}`;
    let Model;
    try {
      Model = (await import(`${module}/${obj.kind}`))[obj.kind];
    } catch {
      console.error(`${where}: unknown apiVersion/kind ${obj.apiVersion} ${obj.kind}`);
      failures++;
      continue;
    }
    try {
      new Model(obj).validate();
      checked++;
    } catch (e) {
      console.error(`${where}: ${e.message}`);
      failures++;
    }
  }
}
console.log(`schema check: ${checked} objects valid, ${failures} failures`);
process.exit(failures ? 1 : 0);
