// Checks texres bakes against their inputs, many at once (one node process,
// so the validator starts once):
//   node tests/gltf_roundtrip.js VALIDATOR_DIR WORKDIR
// WORKDIR is what tests/bake_conformance.sh made: numbered.txt (N<TAB>model),
// and per model N.rc, N.err, the bake N/ and N.back.json (the bake read
// back by texres estimate). Models must bake or be refused as REFUSED
// below lists; negative models must be refused with one clear line. For
// each bake:
//  - the Khronos validator finds no error code in the output more often
//    than in the input;
//  - the JSON is the input's outside the image entries: every value equal
//    (numbers as float64 bits, Object.is), every object's keys in the same
//    order; only bufferViews[].byteOffset/byteLength and buffers[].byteLength
//    /uri may differ;
//  - every buffer view no image uses holds the same bytes (accessor data);
//  - every image in report.json has, in the output, the size the report
//    chose (PNG/JPEG headers), and the report names the file it went to;
//  - texres reads the bake back with those sizes.
// Prints one line per problem and a summary; exits 0 when there is none,
// 1 when there are, 2 when the validator is missing.
"use strict";
const fs = require("fs");
const path = require("path");
const [vdir, list] = process.argv.slice(2);
let validator;
try {
    validator = require(path.resolve(vdir));
} catch (e) {
    console.error("gltf-validator not found in " + vdir + " (make deps installs it): " + e.message);
    process.exit(2);
}

function readGltf(file) {
    const bytes = fs.readFileSync(file);
    if (bytes.length >= 12 && bytes.readUInt32LE(0) === 0x46546c67) {
        const jlen = bytes.readUInt32LE(12);
        let json = bytes.subarray(20, 20 + jlen).toString("utf8").replace(/[\0\s]+$/, "");
        let bin = null;
        const p = 20 + jlen;
        if (p + 8 <= bytes.length && bytes.readUInt32LE(p + 4) === 0x004e4942)
            bin = bytes.subarray(p + 8, p + 8 + bytes.readUInt32LE(p));
        return { bytes, json: JSON.parse(json.replace(/^\uFEFF/, "")), bin };
    }
    return { bytes, json: JSON.parse(bytes.toString("utf8").replace(/^\uFEFF/, "")), bin: null };
}

function bufferBytes(doc, file, i) {
    const b = (doc.json.buffers || [])[i];
    if (!b) return null;
    if (b.uri === undefined) return doc.bin;
    const m = /^data:[^,]*;base64,(.*)$/s.exec(b.uri);
    if (m) return Buffer.from(m[1], "base64");
    if (b.uri.startsWith("data:")) return null;
    try {
        return fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(b.uri)));
    } catch (e) {
        return null;
    }
}

function viewBytes(doc, file, v, cache) {
    const bv = (doc.json.bufferViews || [])[v];
    if (!bv) return null;
    if (!(bv.buffer in cache)) cache[bv.buffer] = bufferBytes(doc, file, bv.buffer);
    const buf = cache[bv.buffer];
    if (!buf) return null;
    const off = bv.byteOffset || 0;
    return buf.subarray(off, off + bv.byteLength);
}

// Paths whose values may differ (image entries and where their bytes live).
function mayDiffer(p) {
    if (p.length >= 2 && p[0] === "images") return true;
    if (p.length === 3 && p[0] === "bufferViews" && (p[2] === "byteOffset" || p[2] === "byteLength")) return true;
    if (p.length === 3 && p[0] === "buffers" && (p[2] === "byteLength" || p[2] === "uri")) return true;
    return false;
}

function diff(a, b, p, out) {
    if (out.length > 5 || mayDiffer(p)) return;
    const where = "/" + p.join("/");
    if (typeof a !== typeof b || Array.isArray(a) !== Array.isArray(b) || (a === null) !== (b === null)) {
        out.push(where + ": type changed");
        return;
    }
    if (Array.isArray(a)) {
        if (a.length !== b.length) out.push(where + ": " + a.length + " entries, now " + b.length);
        for (let i = 0; i < Math.min(a.length, b.length); i++) diff(a[i], b[i], p.concat([i]), out);
    } else if (a !== null && typeof a === "object") {
        const ka = Object.keys(a), kb = Object.keys(b);
        const fa = ka.filter((k) => !mayDiffer(p.concat([k]))), fb = kb.filter((k) => !mayDiffer(p.concat([k])));
        if (fa.join("\0") !== fb.join("\0")) out.push(where + ": keys " + fa.join(",") + " now " + fb.join(","));
        for (const k of ka) if (k in b) diff(a[k], b[k], p.concat([k]), out);
    } else if (!Object.is(a, b)) {
        out.push(where + ": " + JSON.stringify(a) + " now " + JSON.stringify(b));
    }
}

function imageSize(d) {
    if (!d || d.length < 24) return null;
    if (d[0] === 0x89 && d[1] === 0x50) return [d.readUInt32BE(16), d.readUInt32BE(20)];
    if (d[0] === 0xff && d[1] === 0xd8) {
        let p = 2;
        while (p + 9 < d.length) {
            if (d[p] !== 0xff) return null;
            const m = d[p + 1], len = d.readUInt16BE(p + 2);
            if (m >= 0xc0 && m <= 0xcf && m !== 0xc4 && m !== 0xc8 && m !== 0xcc)
                return [d.readUInt16BE(p + 7), d.readUInt16BE(p + 5)];
            p += 2 + len;
        }
    }
    return null;
}

function imageBytes(doc, file, img, cache) {
    if (img.uri !== undefined) {
        const m = /^data:[^,]*;base64,(.*)$/s.exec(img.uri);
        if (m) return Buffer.from(m[1], "base64");
        try {
            return fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(img.uri)));
        } catch (e) {
            return null;
        }
    }
    return img.bufferView !== undefined ? viewBytes(doc, file, img.bufferView, cache) : null;
}

// The colour chunks of a PNG (type and bytes, hex), or null for no PNG. An ICC
// profile is left out when the colour type class changed (grey <-> colour).
function pngColour(d) {
    if (d.length < 33 || d[0] !== 0x89 || d[1] !== 0x50) return null;
    const out = [];
    for (let p = 8; p + 12 <= d.length; ) {
        const len = d.readUInt32BE(p), type = d.toString("latin1", p + 4, p + 8);
        if (type === "IDAT" || type === "IEND") break;
        if (["sRGB", "gAMA", "cHRM"].includes(type)) out.push(type + ":" + d.toString("hex", p + 8, p + 8 + len));
        if (type === "iCCP") out.push("iCCP");
        p += 12 + len;
    }
    return out.sort().join(",");
}

function errorCounts(report) {
    const c = {};
    for (const m of report.issues.messages) if (m.severity === 0) c[m.code] = (c[m.code] || 0) + 1;
    return c;
}

function validate(file) {
    const full = path.resolve(file);
    return validator.validateBytes(new Uint8Array(fs.readFileSync(full)), {
        uri: path.basename(full),
        maxIssues: 2000,
        externalResourceFunction: (uri) =>
            new Promise((resolve, reject) => {
                fs.readFile(path.resolve(path.dirname(full), decodeURIComponent(uri)), (err, data) =>
                    err ? reject(err.toString()) : resolve(new Uint8Array(data)));
            }),
    });
}

async function check(input, outdir, name) {
    const problems = [];
    const output = path.join(outdir, name);
    let a, b;
    try {
        a = readGltf(input);
        b = readGltf(output);
    } catch (e) {
        return ["cannot read: " + e.message];
    }
    const d = [];
    diff(a.json, b.json, [], d);
    for (const x of d) problems.push("changed " + x);
    const imageViews = new Set();
    for (const img of a.json.images || []) if (img.bufferView !== undefined) imageViews.add(img.bufferView);
    for (const img of b.json.images || []) if (img.bufferView !== undefined) imageViews.add(img.bufferView);
    const ca = {}, cb = {};
    const nv = (a.json.bufferViews || []).length;
    for (let v = 0; v < nv; v++) {
        if (imageViews.has(v)) continue;
        const x = viewBytes(a, input, v, ca), y = viewBytes(b, output, v, cb);
        if (x && (!y || !x.equals(y))) problems.push("bufferView " + v + ": bytes differ");
    }
    // embedded images stay embedded, files keep their names, PNGs their colour chunks
    const ia = a.json.images || [], ib = b.json.images || [];
    for (let i = 0; i < ia.length && i < ib.length; i++) {
        const place = (img) => (img.uri === undefined ? "bufferView" : img.uri.startsWith("data:") ? "data URI" : "file");
        if (place(ia[i]) !== place(ib[i])) problems.push("image " + i + ": was in a " + place(ia[i]) + ", now " + place(ib[i]));
        if (place(ia[i]) === "file" && place(ib[i]) === "file") {
            const was = path.basename(decodeURIComponent(ia[i].uri).replace(/\\/g, "/"))
                .replace(/[\x00-\x1f\x7f:*?"<>|]/g, "_").replace(/^[. ]+/, "");
            const now = decodeURIComponent(ib[i].uri), dot = was.lastIndexOf(".");
            const stem = dot > 0 ? was.slice(0, dot) : was, ext = dot > 0 ? was.slice(dot) : "";
            if (now !== was && !(now.startsWith(stem + "_") && now.endsWith(ext)) && was.length <= 96)
                problems.push("image " + i + ": file " + was + " renamed " + now);
        }
        const x = imageBytes(a, input, ia[i], ca), y = imageBytes(b, output, ib[i], cb);
        if (x && y && !x.equals(y)) {
            const cx = pngColour(x), cy = pngColour(y);
            if (cx !== null && cy !== null && cx !== cy) problems.push("image " + i + ": PNG colour chunks " + cx + " now " + cy);
        }
    }
    let rep;
    try {
        rep = JSON.parse(fs.readFileSync(path.join(outdir, "report.json"), "utf8"));
    } catch (e) {
        problems.push("report.json: " + e.message);
    }
    for (const t of (rep && rep.textures) || []) {
        const img = (b.json.images || [])[t.id];
        if (!img) {
            problems.push("report texture " + t.id + ": no such image");
            continue;
        }
        if (!t.bake || !t.bake.file || !t.bake.action) problems.push("report texture " + t.id + ": no bake record");
        const sz = imageSize(imageBytes(b, output, img, cb));
        if (sz && t.chosen && (sz[0] !== t.chosen[0] || sz[1] !== t.chosen[1]))
            problems.push("image " + t.id + ": written " + sz.join("x") + ", report says " + t.chosen.join("x"));
    }
    const [ra, rb] = await Promise.all([validate(input), validate(output)]);
    const ea = errorCounts(ra), eb = errorCounts(rb);
    for (const code of Object.keys(eb))
        if (eb[code] > (ea[code] || 0)) {
            const m = rb.issues.messages.find((x) => x.severity === 0 && x.code === code);
            problems.push("validator: " + code + " " + m.pointer + ": " + m.message);
        }
    return problems;
}

// Models that are refused today, each with the reason its error line must
// give and the exit code. Everything else under Positive/, samples/ and
// scenes/ must bake; everything under Negative/ must be refused with a
// "texres: <file>: ..." line.
const REFUSED = [
    [/Compatibility_04\.gltf$/, 1, "minVersion 2.1"],
    [/Compatibility_05\.gltf$/, 1, "required extension FAKE_materials_quantumRendering is not supported"],
    // the shared copy lacks Textures/MetallicRoughness_Nodes.png (and _Metallic...)
    [/Positive\/Node_(Attribute|NegativeScale)\//, 1, "No such file or directory"],
    // negative models: the reason is the one they break
    [/Negative\/Mesh_PrimitiveRestart\//, 1, "the primitive restart value glTF forbids"],
    [/Negative\/Mesh_NoPosition\//, 1, "no triangles"],
    // points and lines only (warned and skipped): nothing to estimate on
    [/Mesh_PrimitiveMode_(00|01|02|03|07|08|09|10)\.gltf$/, 1, "no triangles"],
];

function extensionsOf(file) {
    try {
        const j = readGltf(file).json;
        return (j.extensionsUsed || []).length ? j.extensionsUsed : ["(core)"];
    } catch (e) {
        return ["(unreadable)"];
    }
}

// The baked scene read back by texres: every image at the size the bake wrote.
function checkReadBack(work, n) {
    const p = [];
    let rep, back;
    try {
        rep = JSON.parse(fs.readFileSync(path.join(work, n, "report.json"), "utf8"));
        back = JSON.parse(fs.readFileSync(path.join(work, n + ".back.json"), "utf8"));
    } catch (e) {
        let why = "";
        try {
            why = fs.readFileSync(path.join(work, n + ".back.err"), "utf8").trim().split("\n").pop();
        } catch (e2) {}
        return ["read back: " + (why || e.message)];
    }
    const byId = {};
    for (const t of back.textures || []) byId[t.id] = t;
    for (const t of rep.textures || []) {
        const b = byId[t.id];
        if (!b) continue; /* not used by the baked scene's materials */
        if (t.chosen && b.original && (b.original[0] !== t.chosen[0] || b.original[1] !== t.chosen[1]))
            p.push("read back: image " + t.id + " is " + b.original.join("x") + ", the bake chose " + t.chosen.join("x"));
    }
    return p;
}

(async () => {
    const work = list;
    const models = fs.readFileSync(path.join(work, "numbered.txt"), "utf8").split("\n").filter((l) => l);
    let bad = 0;
    const queue = [];
    const perExt = {};
    const counts = { baked: 0, refused: 0, negative_refused: 0 };
    const rel = (m) => m.replace(/^.*?\/(conformance|scenes)\//, "$1/");
    for (const line of models) {
        const [n, model] = line.split("\t");
        let rc = -1, err = "";
        try {
            rc = parseInt(fs.readFileSync(path.join(work, n + ".rc"), "utf8"), 10);
            err = fs.readFileSync(path.join(work, n + ".err"), "utf8");
        } catch (e) {}
        const lines = err.split("\n").filter((l) => l && !l.startsWith("texres: warning:"));
        const negative = /\/Negative\//.test(model);
        const refusal = REFUSED.find((r) => r[0].test(model));
        for (const e of negative ? [] : extensionsOf(model)) {
            perExt[e] = perExt[e] || { read: 0, refused: 0 };
            perExt[e][rc === 0 ? "read" : "refused"]++;
        }
        const fail = (why) => {
            bad++;
            console.log("FAIL " + rel(model) + ": " + why);
        };
        if (negative || refusal) {
            const clear = lines.length === 1 && lines[0].startsWith("texres: ") && lines[0].includes(path.basename(model));
            if (rc === 0) fail("read, but it should be refused" + (refusal ? " (" + refusal[2] + ")" : ""));
            else if (!clear) fail("refused without one clear line: " + JSON.stringify(lines.slice(0, 3)));
            else if (rc < 0 || rc > 2) fail("exit code " + rc);
            else if (refusal && (rc !== refusal[1] || !lines[0].includes(refusal[2])))
                fail("refused with exit " + rc + " '" + lines[0] + "', listed as exit " + refusal[1] + " '" + refusal[2] + "'");
            else counts[negative ? "negative_refused" : "refused"]++;
            continue;
        }
        if (rc !== 0) {
            fail("exit " + rc + ": " + (lines[0] || "(no message)"));
            continue;
        }
        counts.baked++;
        const names = fs.readdirSync(path.join(work, n)).filter((f) => /\.(gltf|glb)$/.test(f));
        queue.push([model, path.join(work, n), names[0], n]);
    }
    let checked = 0;
    async function worker() {
        while (queue.length) {
            const [input, outdir, name, n] = queue.shift();
            let p;
            try {
                p = await check(input, outdir, name);
                p = p.concat(checkReadBack(work, n));
            } catch (e) {
                p = ["check failed: " + e];
            }
            checked++;
            if (p.length) {
                bad++;
                console.log("FAIL " + rel(input));
                for (const x of p.slice(0, 8)) console.log("  " + x);
            }
        }
    }
    await Promise.all([worker(), worker(), worker()]);
    console.log("models read, per extension used (Positive, samples, scenes):");
    for (const e of Object.keys(perExt).sort())
        console.log("  " + e.padEnd(40) + " read " + perExt[e].read + ", refused " + perExt[e].refused);
    console.log("baked " + counts.baked + " (round trip checked " + checked + "), refused as listed " + counts.refused +
        ", negative refused " + counts.negative_refused + "; " + bad + " problems");
    process.exit(bad ? 1 : 0);
})();
