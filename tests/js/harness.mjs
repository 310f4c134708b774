// Shared by the browser tests (page, embed, site): the static server (scripts/serve.mjs on a
// free port) and headless Chromium with the flags this machine needs (no sandbox as root,
// no background networking: the closed network refuses it).
import fs from 'node:fs';
import path from 'node:path';
import { spawn } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');

/**
 * Starts scripts/serve.mjs with `args` (e.g. `['--root', dir, '--base', '/cloe-drone/']`) on
 * a free port. Resolves to `{ server, port }` once it listens.
 */
export async function startServer(args = []) {
  const server = spawn(process.execPath, [path.join(root, 'scripts/serve.mjs'), '--port', '0', ...args], {
    stdio: ['ignore', 'pipe', 'inherit'],
  });
  const port = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error('server did not start')), 10000);
    server.stdout.on('data', (d) => {
      const m = /http:\/\/127\.0\.0\.1:(\d+)/.exec(String(d));
      if (m) {
        clearTimeout(timer);
        resolve(Number(m[1]));
      }
    });
  });
  return { server, port };
}

/** Headless Chromium (Debian's, or `$CHROMIUM`). */
export function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
  });
}

/** Proportional set size (MB) of the browser's renderer processes (Linux /proc). */
export async function rendererMemory(cdp) {
  const { processInfo } = await cdp.send('SystemInfo.getProcessInfo');
  let kb = 0;
  for (const p of processInfo.filter((x) => x.type === 'renderer')) {
    try {
      kb += Number(/Pss:\s+(\d+)/.exec(fs.readFileSync(`/proc/${p.id}/smaps_rollup`, 'utf8'))[1]);
    } catch {
      // The process ended meanwhile.
    }
  }
  return kb / 1024;
}
