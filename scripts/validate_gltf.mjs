#!/usr/bin/env node
// Runs the Khronos glTF-Validator (npm package gltf-validator) on each file given and prints one
// line per file: "<file>: <errors> errors, <warnings> warnings, <infos> infos", followed by every
// error and warning message. Exits 1 if any file has an error, 2 on usage or load problems.
//
// The validator is looked up in $RELEXPORT_NODE_MODULES (set by scripts/setup.sh), else in the
// usual Node resolution path.
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import path from "node:path";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: validate_gltf.mjs FILE.glb [FILE.glb ...]");
  process.exit(2);
}
const base = process.env.RELEXPORT_NODE_MODULES
  ? path.join(process.env.RELEXPORT_NODE_MODULES, "noop.js")
  : import.meta.url;
const require = createRequire(base);
let validator;
try {
  validator = require("gltf-validator");
} catch (e) {
  console.error("gltf-validator is not installed (run scripts/setup.sh): " + e.message);
  process.exit(2);
}

let failed = false;
for (const file of files) {
  const data = new Uint8Array(readFileSync(file));
  const report = await validator.validateBytes(data, {
    uri: file,
    maxIssues: 200,
    externalResourceFunction: (uri) =>
      Promise.resolve(new Uint8Array(readFileSync(path.resolve(path.dirname(file), decodeURIComponent(uri))))),
  });
  const i = report.issues;
  console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
  for (const m of i.messages) {
    if (m.severity <= 1) {
      console.log(`  ${m.severity === 0 ? "error" : "warning"} ${m.code}: ${m.message} (${m.pointer ?? ""})`);
    }
  }
  if (i.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
