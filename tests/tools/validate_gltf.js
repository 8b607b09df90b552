// Run by `node` (not Python): the Khronos glTF validator on one .glb or .gltf.
// `node validate_gltf.js VALIDATOR_DIR FILE` prints the validator's report as JSON.
"use strict";
const fs = require("fs");
const path = require("path");
const validator = require(process.argv[2]);
const file = process.argv[3];
const folder = path.dirname(file);

validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
        fs.readFile(path.join(folder, decodeURIComponent(uri)), (err, data) => {
            if (err) { reject(err.toString()); return; }
            resolve(new Uint8Array(data));
        });
    }),
}).then((report) => {
    process.stdout.write(JSON.stringify(report));
}, (error) => {
    process.stderr.write(String(error) + "\n");
    process.exit(2);
});
