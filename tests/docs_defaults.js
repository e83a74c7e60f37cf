// docs::defaults: every default README.md and docs/*.md state for an option
// ("`--name ...` (default 0.25)", "`--name`, default 8", "`--name` (8)") is the one the
// command's --help prints, which is the library's (cli::defaults checks
// that). Only numbers are compared; words ("the whole clip") are not.
// Usage: node tests/docs_defaults.js TEXRES_BINARY SOURCE_DIR
'use strict';
const fs = require('fs');
const path = require('path');
const { execFileSync } = require('child_process');

const [texres, src] = process.argv.slice(2);
const help = (args) => execFileSync(texres, args, { encoding: 'utf8' });

// option name -> the numbers its --help gives as defaults (one per command that has it)
const defaults = new Map();
const top = help(['--help']);
const commands = [...top.split('commands:\n')[1].matchAll(/^ {2}([a-z][a-z-]*)/gm)].map((m) => m[1]);
const number = /^\d[\d.:]*(?:,\d[\d.]*)*/;
for (const cmd of commands) {
    // each option with its continuation lines (indented deeper, no option)
    const lines = help([cmd, '--help']).split('\n');
    for (let i = 0; i < lines.length; i++) {
        const m = /^ {2}(?:-[a-z], )?(--[a-z0-9-]+)/.exec(lines[i]);
        if (!m)
            continue;
        let text = lines[i];
        while (i + 1 < lines.length && /^ {5,}\S/.test(lines[i + 1]))
            text += ' ' + lines[++i].trim();
        const d = /\(default:? ([^;)]*)/.exec(text);
        const v = d && number.exec(d[1]);
        if (!v)
            continue;
        if (!defaults.has(m[1]))
            defaults.set(m[1], new Set());
        defaults.get(m[1]).add(v[0]);
    }
}

const docs = ['README.md', ...fs.readdirSync(path.join(src, 'docs')).filter((f) => f.endsWith('.md')).map((f) => 'docs/' + f)];
let checked = 0, failed = 0;
for (const doc of docs) {
    const text = fs.readFileSync(path.join(src, doc), 'utf8');
    const compare = (opt, value, at) => {
        const want = defaults.get(opt);
        if (!want)
            return;
        checked++;
        if (!want.has(value.replace(/[.:,]$/, ''))) {
            const line = text.slice(0, at).split('\n').length;
            console.error(`${doc}:${line}: ${opt} default ${value}, but --help says ${[...want].join(' / ')}`);
            failed++;
        }
    };
    // "`--name ...` (N)": the value alone in parentheses after the option
    for (const p of text.matchAll(/`(--[a-z0-9-]+)[^`]*`\s+\((\d[\d.,:]*)\)/g))
        compare(p[1], p[2], p.index);
    const re = /default:?\s+/g;
    let m;
    while ((m = re.exec(text))) {
        const before = text.slice(Math.max(0, m.index - 120), m.index);
        const opts = [...before.matchAll(/`(--[a-z0-9-]+)/g)];
        const v = number.exec(text.slice(m.index + m[0].length));
        if (!opts.length || !v)
            continue;
        compare(opts[opts.length - 1][1], v[0], m.index);
    }
}
if (checked < 5) {
    console.error(`docs::defaults: only ${checked} stated defaults found; the pattern no longer matches the docs`);
    process.exit(1);
}
console.log(`docs::defaults: ${checked} defaults stated in the docs, ${failed} differ from --help`);
process.exit(failed ? 1 : 0);
