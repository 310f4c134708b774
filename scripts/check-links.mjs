#!/usr/bin/env node
// Checks the built book (default target/book): every internal link and resource of every
// HTML page resolves to a file, and every #anchor to an id in that file; no script, style,
// font, image or frame is loaded from another origin (HTML tags and CSS url()/@import).
// Links that leave the book folder go to the playground above it (the book is served under
// docs/ of the site, the page at its root): they are checked against www/ (`../` is
// www/index.html), and a ?preset=NAME against the presets of src/scenario/presets.rs.
// No dependency beyond Node. Exit 1 with the broken links listed.
//   node scripts/check-links.mjs [BOOK_DIR]
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const book = path.resolve(process.argv[2] || path.join(repo, 'target', 'book'));
const site = path.dirname(book); // the book's folder is docs/ of the site
const www = path.join(repo, 'www');

if (!fs.existsSync(path.join(book, 'index.html'))) {
  console.error(`check-links: no book at ${book} (run mdbook build docs first)`);
  process.exit(1);
}

function walk(dir, out = []) {
  for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
    const p = path.join(dir, e.name);
    if (e.isDirectory()) walk(p, out);
    else out.push(p);
  }
  return out;
}

function presetNames() {
  const file = path.join(repo, 'src', 'scenario', 'presets.rs');
  if (!fs.existsSync(file)) return null;
  const m = fs.readFileSync(file, 'utf8').match(/PRESETS:\s*\[[^\]]*\]\s*=\s*\[([^\]]*)\]/);
  return m ? [...m[1].matchAll(/"([^"]+)"/g)].map((x) => x[1]) : null;
}

const idCache = new Map();
function ids(file) {
  if (!idCache.has(file)) {
    const html = fs.readFileSync(file, 'utf8');
    idCache.set(file, new Set([...html.matchAll(/\s(?:id|name)="([^"]*)"/g)].map((m) => m[1])));
  }
  return idCache.get(file);
}

const decode = (s) => {
  try {
    return decodeURIComponent(s);
  } catch {
    return s;
  }
};
const asFile = (p) => (fs.existsSync(p) && fs.statSync(p).isDirectory() ? path.join(p, 'index.html') : p);
const external = (u) => /^(?:[a-z][a-z0-9+.-]*:|\/\/)/i.test(u);

const presets = presetNames();
const broken = [];
const foreign = [];
let checked = 0;
let playground = 0;

const files = walk(book);
for (const file of files.filter((f) => f.endsWith('.html'))) {
  const html = fs.readFileSync(file, 'utf8');
  const from = path.relative(book, file);
  // Tags that make the browser fetch something: those must stay on the origin.
  for (const m of html.matchAll(/<(script|link|img|iframe|source|video|audio|embed|object)\b[^>]*?\s(?:src|href|data)="([^"]*)"/gi)) {
    const [, tag, url] = m;
    if (external(url) && !/^(?:data|blob):/i.test(url)) foreign.push(`${from}: <${tag}> loads ${url}`);
  }
  // mdBook's Rust playground buttons fetch play.rust-lang.org (book.js, for `.playground`).
  if (/class="[^"]*\bplayground\b/.test(html)) foreign.push(`${from}: a Rust playground block (book.js fetches play.rust-lang.org)`);
  // A page with <base href="/…"> (mdBook's 404.html: site-url) resolves its links from the
  // folder the book is served at, which is the book's root here.
  // Its fragment-only links (the heading's own anchor) are checked against the page itself.
  const baseHref = (html.match(/<base\s+href="(\/[^"]*)"/) || [])[1];
  const based = baseHref !== undefined;
  for (const m of html.matchAll(/\s(href|src)="([^"]*)"/g)) {
    const url = m[2].replace(/&amp;/g, '&');
    if (url === '' || url === '#' || external(url)) continue;
    checked += 1;
    const [beforeHash, hash = ''] = url.split('#', 2);
    let [rel, query = ''] = beforeHash.split('?', 2);
    if (rel.startsWith('/') && !based) {
      broken.push(`${from}: ${url} (absolute path: use a relative link)`);
      continue;
    }
    if (based && rel.startsWith(baseHref)) rel = rel.slice(baseHref.length) || 'index.html';
    else if (based) rel = rel.replace(/^\/+/, '');
    const target = rel === '' ? file : path.resolve(based ? book : path.dirname(file), decode(rel));
    if (target === book || target.startsWith(book + path.sep)) {
      const f = asFile(target);
      if (!fs.existsSync(f)) broken.push(`${from}: ${url} (no file ${path.relative(repo, f)})`);
      else if (hash && f.endsWith('.html') && !ids(f).has(decode(hash)))
        broken.push(`${from}: ${url} (no id "${decode(hash)}" in ${path.relative(book, f)})`);
      continue;
    }
    // Outside the book: the playground at the site root, built from www/.
    playground += 1;
    const inSite = path.relative(site, target);
    if (inSite.startsWith('..')) {
      broken.push(`${from}: ${url} (leaves the site: the book sits one folder below the playground)`);
      continue;
    }
    const f = asFile(path.join(www, inSite));
    if (!fs.existsSync(f)) {
      broken.push(`${from}: ${url} (the playground has no ${path.relative(repo, f)})`);
      continue;
    }
    const preset = new URLSearchParams(query).get('preset');
    if (preset !== null && presets && !presets.includes(preset))
      broken.push(`${from}: ${url} (no preset "${preset}"; src/scenario/presets.rs has ${presets.join(', ')})`);
  }
}
for (const file of files.filter((f) => f.endsWith('.css'))) {
  const css = fs.readFileSync(file, 'utf8');
  for (const m of css.matchAll(/(?:url\(\s*['"]?|@import\s+['"])([^'")\s]+)/g)) {
    if (external(m[1]) && !/^data:/i.test(m[1])) foreign.push(`${path.relative(book, file)}: loads ${m[1]}`);
  }
}

const pages = files.filter((f) => f.endsWith('.html')).length;
if (broken.length || foreign.length) {
  if (broken.length) console.error(`check-links: ${broken.length} broken link(s):\n  ${broken.join('\n  ')}`);
  if (foreign.length) console.error(`check-links: ${foreign.length} request(s) outside the origin:\n  ${foreign.join('\n  ')}`);
  process.exit(1);
}
console.log(
  `check-links: ${pages} pages, ${checked} internal links and resources resolve ` +
    `(${playground} into the playground, checked against www/${presets ? ' and its presets' : ''}); ` +
    'nothing is loaded from another origin',
);
