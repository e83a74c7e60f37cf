// Runs the Khronos glTF validator (npm gltf-validator) on one .gltf/.glb and
// prints "errors N warnings M" then each error; exits 0 when N is 0, 1 when
// not, 2 when the validator is missing or cannot run (never a silent pass).
//   node tests/gltf_validate.js VALIDATOR_DIR FILE
"use strict";
const fs = require("fs");
const path = require("path");
const [dir, file] = process.argv.slice(2);
let validator;
try {
    validator = require(path.resolve(dir));
} catch (e) {
    console.error("gltf-validator not found in " + dir + " (make deps installs it): " + e.message);
    process.exit(2);
}
const full = path.resolve(file);
validator
    .validateBytes(new Uint8Array(fs.readFileSync(full)), {
        uri: path.basename(full),
        maxIssues: 1000,
        externalResourceFunction: (uri) =>
            new Promise((resolve, reject) => {
                fs.readFile(path.resolve(path.dirname(full), decodeURIComponent(uri)), (err, data) =>
                    err ? reject(err.toString()) : resolve(new Uint8Array(data)));
            }),
    })
    .then(
        (report) => {
            const n = report.issues.numErrors, w = report.issues.numWarnings;
            console.log("errors " + n + " warnings " + w);
            for (const m of report.issues.messages)
                if (m.severity === 0) console.log("  " + m.code + " " + m.pointer + ": " + m.message);
            process.exit(n === 0 ? 0 : 1);
        },
        (err) => {
            console.error("validator failed: " + err);
            process.exit(2);
        });
