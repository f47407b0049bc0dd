#!/usr/bin/env node
// Validate one .glb or .gltf with the Khronos glTF-Validator and print its JSON report.
//
//   node scripts/validate_gltf.mjs FILE
//
// Exit status: 0 if the report has no errors, 1 if it has some, 2 if the file or the
// validator cannot be read. The validator is the npm package gltf-validator, installed
// under an npm prefix (`npm install --prefix .venv gltf-validator`, as `make test` does):
// $GLTF_VALIDATOR_PREFIX, else the project's .venv.
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const prefix = process.env.GLTF_VALIDATOR_PREFIX || path.resolve(here, "..", ".venv");

class UsageError extends Error {}

async function main(args) {
    if (args.length !== 1) {
        throw new UsageError("usage: node scripts/validate_gltf.mjs FILE");
    }
    const file = args[0];
    let validator;
    try {
        // Resolved as if from a module inside the prefix: PREFIX/node_modules/gltf-validator.
        validator = createRequire(path.join(prefix, "noop.js"))("gltf-validator");
    } catch (error) {
        throw new UsageError(
            `cannot load gltf-validator from ${prefix}/node_modules (${error.code || error}); ` +
                `install it with: npm install --prefix ${prefix} gltf-validator`,
        );
    }
    let data;
    try {
        data = await readFile(file);
    } catch (error) {
        throw new UsageError(`cannot read ${file}: ${error.message}`);
    }
    const report = await validator.validateBytes(new Uint8Array(data), {
        uri: path.basename(file),
        format: file.toLowerCase().endsWith(".glb") ? "glb" : "gltf",
        maxIssues: 0, // report every issue
        // Everything a .glb needs is inside it; a .gltf may name files beside it.
        externalResourceFunction: (uri) =>
            readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))),
    });
    process.stdout.write(JSON.stringify(report, null, 2) + "\n");
    return report.issues.numErrors > 0 ? 1 : 0;
}

// Exit by setting process.exitCode, never by process.exit(): that would cut off output
// still queued for a pipe (a report is often larger than a pipe's 64 kB).
try {
    process.exitCode = await main(process.argv.slice(2));
} catch (error) {
    process.stderr.write(`validate_gltf: ${error instanceof UsageError ? error.message : error.stack}\n`);
    process.exitCode = 2;
}
