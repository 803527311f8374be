// Helpers shared by the view's tests: argument parsing, starting vrl and reading its URL,
// and a small pass/fail tally that ends with the 'N passed, N failed' line.
import { spawn } from 'node:child_process';
import { once } from 'node:events';

export function args() {
  const out = {};
  const a = process.argv.slice(2);
  for (let i = 0; i < a.length; i += 2) out[a[i].replace(/^--/, '')] = a[i + 1];
  for (const k of ['vrl', 'out']) {
    if (!out[k]) {
      console.error(`usage: node ${process.argv[1]} --vrl PATH_TO_VRL --out DIR [--screenshot FILE]`);
      process.exit(2);
    }
  }
  return out;
}

// starts vrl; resolves with the child and the URL it printed as "view: URL"
export async function startVrl(vrl, argv, { timeoutMs = 30000 } = {}) {
  const child = spawn(vrl, argv, { stdio: ['ignore', 'pipe', 'pipe'] });
  let stdout = '';
  let stderr = '';
  child.stdout.setEncoding('utf8');
  child.stderr.setEncoding('utf8');
  child.stderr.on('data', (d) => { stderr += d; });
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no 'view:' line within ${timeoutMs} ms; stderr: ${stderr}`)), timeoutMs);
    child.stdout.on('data', (d) => {
      stdout += d;
      const m = /^view: (http:\/\/\S+)$/m.exec(stdout);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    child.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`vrl exited (${code}) before printing its URL; stderr: ${stderr}`));
    });
  });
  const exited = once(child, 'exit').then(([code, signal]) => ({ code, signal, stdout, stderr }));
  child.stdout.on('data', (d) => { stdout += d; });
  return { child, url, exited, output: () => ({ stdout, stderr }) };
}

// runs vrl to the end without reading a URL
export async function runVrl(vrl, argv) {
  const child = spawn(vrl, argv, { stdio: ['ignore', 'pipe', 'pipe'] });
  let stdout = '';
  let stderr = '';
  child.stdout.on('data', (d) => { stdout += d; });
  child.stderr.on('data', (d) => { stderr += d; });
  const [code] = await once(child, 'exit');
  return { code, stdout, stderr };
}

export function tally(name) {
  let passed = 0;
  let failed = 0;
  return {
    check(cond, what) {
      if (cond) {
        passed++;
        console.log(`ok: ${what}`);
      } else {
        failed++;
        console.log(`FAIL: ${what}`);
      }
      return cond;
    },
    finish() {
      console.log(`${name}: ${passed} passed, ${failed} failed`);
      process.exit(failed === 0 && passed > 0 ? 0 : 1);
    },
  };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// Polls `probe` (sync or async) every `everyMs` until it returns a truthy value or `timeoutMs`
// passes: a test waits on a condition with a deadline, never on a fixed sleep. Resolves with
// { ok, value }, value being the last thing probe returned.
export async function waitUntil(probe, { timeoutMs = 10000, everyMs = 100 } = {}) {
  const until = Date.now() + timeoutMs;
  for (;;) {
    const value = await probe();
    if (value) return { ok: true, value };
    if (Date.now() > until) return { ok: false, value };
    await sleep(everyMs);
  }
}

// Debian's chromium, headless through playwright-core, in a throwaway profile. Returns the
// browser context, a list of cleanups for what the test starts (stopAll), fail (runs them,
// closes the browser and exits 1; also taken on an unhandled rejection) and close.
export async function launchBrowser(viewport) {
  let chromium;
  try {
    ({ chromium } = await import('playwright-core'));
  } catch {
    console.error('playwright-core is missing from web/node_modules: run scripts/setup.sh (npm ci in web/)');
    process.exit(1);
  }
  const fs = await import('node:fs');
  const os = await import('node:os');
  const path = await import('node:path');
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'vrl-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.VRL_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    viewport,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  const stopAll = [];
  const close = async () => {
    await context.close().catch(() => {});
    fs.rmSync(userDataDir, { recursive: true, force: true });
  };
  const fail = async (e) => {
    console.error(e);
    for (const f of stopAll) {
      try { f(); } catch { /* already gone */ }
    }
    await close();
    process.exit(1);
  };
  process.on('unhandledRejection', fail);
  return { context, stopAll, fail, close };
}
