#!/usr/bin/env node
// Builds the single-file viewer template: bundles src/main.js with three.js (esbuild, one ES module,
// minified), inlines it and src/style.css into src/index.html. The result contains the placeholder line
// `/*DUET_VIEWER_DATA*/null` exactly once; filling it with a data JSON object gives a self-contained page.
//
// Usage: node build.mjs [output.html]     (default: dist/viewer_template.html)
import { build } from 'esbuild';
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

/** The placeholder that run-time code replaces with the data JSON (docs/viewer.md). */
export const kDataPlaceholder = '/*DUET_VIEWER_DATA*/null';

function countOccurrences(haystack, needle) {
  let n = 0;
  for (let i = haystack.indexOf(needle); i >= 0; i = haystack.indexOf(needle, i + needle.length)) ++n;
  return n;
}

/** Returns the template HTML text. */
export async function buildTemplateText() {
  const result = await build({
    entryPoints: [path.join(here, 'src', 'main.js')],
    bundle: true,
    format: 'esm',
    platform: 'browser',
    target: ['es2020'],
    minify: true,
    legalComments: 'none',
    write: false,
    logLevel: 'silent',
    absWorkingDir: here,
  });
  for (const w of result.warnings) console.warn(`esbuild: ${w.text}`);
  const js = result.outputFiles[0].text;
  const css = await readFile(path.join(here, 'src', 'style.css'), 'utf8');
  const html = await readFile(path.join(here, 'src', 'index.html'), 'utf8');
  // esbuild escapes "</script" inside string literals; double-check, because such a sequence would end
  // the inline <script> element early.
  if (/<\/script/i.test(js)) throw new Error('bundled JS contains "</script"; cannot inline it');
  if (/<\/style/i.test(css)) throw new Error('CSS contains "</style"');
  if (js.includes(kDataPlaceholder) || css.includes(kDataPlaceholder)) throw new Error('placeholder occurs in the bundle');
  const out = html
    .replace('/*DUET_VIEWER_CSS*/', () => css.trim())
    .replace('/*DUET_VIEWER_JS*/', () => js.trim());
  if (countOccurrences(out, kDataPlaceholder) !== 1) throw new Error('template must contain the data placeholder exactly once');
  if (!out.split('\n').includes(kDataPlaceholder)) throw new Error('the data placeholder must be a line of its own');
  return out;
}

/** Builds the template and writes it to outPath (directories created). */
export async function buildTemplate(outPath) {
  const text = await buildTemplateText();
  await mkdir(path.dirname(path.resolve(outPath)), { recursive: true });
  await writeFile(outPath, text);
  return text;
}

/**
 * Fills the template with the data JSON text, exactly as the C++ side does: every "<" becomes the JSON
 * escape "\u003c" (in JSON a "<" can only occur inside a string, so the value is unchanged) so that no
 * string in the data can end the <script> element or open an HTML comment, then the placeholder is
 * replaced by the JSON text.
 */
export function fillTemplate(templateText, jsonText) {
  const i = templateText.indexOf(kDataPlaceholder);
  if (i < 0) throw new Error('template has no data placeholder');
  const safe = jsonText.trim().replaceAll('<', '\\u003c');
  return templateText.slice(0, i) + safe + templateText.slice(i + kDataPlaceholder.length);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const out = process.argv[2] || path.join(here, 'dist', 'viewer_template.html');
  try {
    const text = await buildTemplate(out);
    console.log(`duet viewer: wrote ${out} (${(text.length / 1024).toFixed(0)} KiB)`);
  } catch (e) {
    console.error(`duet viewer: build failed: ${e.message}`);
    process.exit(1);
  }
}
