// The view in a real browser (Debian's chromium through playwright-core): a short run with
// --view, where the pendulum must move and the hold-time curve grow; tabs closed mid-run;
// then the same folder through `vrl view` with its scrubber. Keeps screenshots.
// Run as: node live.test.mjs --vrl build/bin/vrl --out DIR --screenshot FILE.png
import fs from 'node:fs';
import path from 'node:path';
import { args, launchBrowser, startVrl, tally, waitUntil } from './common.mjs';

const a = args();
const t = tally('browser');
const shot = a.screenshot || path.join(a.out, 'viewer-screenshot.png');
const replayShot = shot.replace(/\.png$/, '') + '-replay.png';
fs.rmSync(a.out, { recursive: true, force: true });
fs.mkdirSync(a.out, { recursive: true });
const runDir = path.join(a.out, 'run');

const { context, stopAll, fail, close } = await launchBrowser({ width: 1280, height: 1000 });

try {
  // the live run: paced at 5x real time so that it lasts while the page watches
  const run = await startVrl(a.vrl, ['learn', '--env', 'sim', '--max-trials', '300', '--view', '--view-port', '0',
    '--view-speed', '5', '--record', '--record-every', '2', '--out', runDir]);
  stopAll.push(() => run.child.kill('SIGKILL'));
  t.check(/^http:\/\/127\.0\.0\.1:\d+\/$/.test(run.url), `the URL is printed on its own line, on 127.0.0.1 (${run.url})`);

  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(run.url);
  await page.waitForFunction(() => window.vrlView && window.vrlView.frames > 5, null, { timeout: 15000 });
  const panel = () => page.evaluate(() => ({ ...Object.values(window.vrlView.panels)[0] }));

  // the pendulum as drawn, watched until it has shown 5 angles (a deadline, not a window: a
  // loaded machine draws fewer frames a second)
  const angles = new Set();
  const t0 = Date.now();
  await waitUntil(async () => {
    const p = await panel();
    if (p.theta_drawn !== null) angles.add(p.theta_drawn.toFixed(3));
    return angles.size >= 5;
  }, { timeoutMs: 20000 });
  t.check(angles.size >= 5, `the pendulum drawn moves (${angles.size} different angles in ${((Date.now() - t0) / 1000).toFixed(1)} s)`);
  let first;

  // the curve grows as trials end
  await page.waitForFunction(() => Object.values(window.vrlView.panels)[0].trials_plotted >= 3, null, { timeout: 20000 });
  first = await panel();
  await page.waitForFunction((n) => Object.values(window.vrlView.panels)[0].trials_plotted > n + 2,
    first.trials_plotted, { timeout: 30000 });
  const later = await panel();
  t.check(later.trials_plotted > first.trials_plotted, `the hold-time curve grows (${first.trials_plotted} -> ${later.trials_plotted} trials)`);
  // a trial that just ended resets the hand chart, so wait (bounded) for the next one to fill it
  const handFilled = await page.waitForFunction(() => Object.values(window.vrlView.panels)[0].hand_points > 10,
    null, { timeout: 10000 }).then(() => true, () => false);
  const hand = await panel();
  t.check(handFilled, `the hand chart has points (${hand.hand_points})`);
  t.check((await page.locator('.uplot').count()) === 3, 'three charts are drawn');
  const text = await page.locator('body').innerText();
  for (const label of ['hold time per trial', 'commanded', 'measured', 'trial', 'units', 'σ', 'TD error']) {
    t.check(text.includes(label), `the page shows '${label}'`);
  }
  t.check((await page.locator('#status').innerText()) === 'live', 'the status says live');

  // tabs closed mid-run leave the run and the first tab alone
  for (let i = 0; i < 5; i++) {
    const extra = await context.newPage();
    await extra.goto(run.url);
    await extra.waitForFunction(() => window.vrlView && window.vrlView.frames > 2, null, { timeout: 15000 });
    await extra.close();
  }
  const framesBefore = await page.evaluate(() => window.vrlView.frames);
  const after = await waitUntil(async () => {
    const n = await page.evaluate(() => window.vrlView.frames);
    return n > framesBefore + 10 && n;
  }, { timeoutMs: 15000 });
  t.check(after.ok, `frames keep coming after tabs close (${after.ok ? after.value - framesBefore : 'not 11'} frames)`);

  await page.screenshot({ path: shot, fullPage: true });
  t.check(fs.statSync(shot).size > 10000, `screenshot saved: ${shot}`);

  // Ctrl-C ends the run after the trial, with every file written; the page says it ended
  run.child.kill('SIGINT');
  const end = await run.exited;
  t.check(end.code === 130, `Ctrl-C ends the run with 130 (${end.code})`);
  const summary = JSON.parse(fs.readFileSync(path.join(runDir, 'summary.json'), 'utf8'));
  t.check(summary.interrupted === true, 'summary.json says interrupted');
  const finished = await page.waitForFunction(() => document.getElementById('status').textContent === 'run finished',
    null, { timeout: 15000 }).then(() => true, () => false);
  // what the page showed instead, for the log
  const shown = await page.evaluate(() => `status '${document.getElementById('status').textContent}', ` +
    `panel ${JSON.stringify(Object.values(window.vrlView.panels)[0].state)}, ${window.vrlView.frames} frames`);
  t.check(finished, `the page says the run finished (${shown})`);
  t.check(errors.length === 0, `no script errors in the page (${errors.join('; ')})`);
  await page.close();

  // the finished run through vrl view: a scrubber over its trials, recorded motion played back
  const view = await startVrl(a.vrl, ['view', runDir, '--view-port', '0']);
  stopAll.push(() => view.child.kill('SIGKILL'));
  const rp = await context.newPage();
  rp.on('pageerror', (e) => errors.push(String(e)));
  await rp.goto(view.url);
  await rp.waitForFunction(() => window.vrlView && window.vrlView.mode === 'replay' && window.vrlView.replay
    && window.vrlView.replay.motion_trial !== null, null, { timeout: 15000 });
  const trials = summary.trials;
  t.check(Number(await rp.locator('#trial').getAttribute('max')) === trials, `the scrubber spans the ${trials} trials`);
  // scrub to trial 2, a recorded one (--record-every 2)
  await rp.locator('#trial').evaluate((el) => { el.value = '2'; el.dispatchEvent(new Event('input')); });
  await rp.waitForFunction(() => window.vrlView.replay.motion_trial === 2, null, { timeout: 5000 });
  t.check((await rp.locator('#trial-out').innerText()).startsWith('2 of'), 'scrubbing shows the selected trial');
  const replayAngles = new Set();
  await waitUntil(async () => {
    replayAngles.add((await rp.evaluate(() => Object.values(window.vrlView.panels)[0].theta_drawn)).toFixed(3));
    return replayAngles.size >= 4;
  }, { timeoutMs: 15000 });
  t.check(replayAngles.size >= 4, `the recorded motion plays (${replayAngles.size} angles)`);
  const plotted = await rp.evaluate(() => Object.values(window.vrlView.panels)[0].trials_plotted);
  t.check(plotted === trials, `the replay plots every trial (${plotted})`);
  await rp.screenshot({ path: replayShot, fullPage: true });
  t.check(fs.statSync(replayShot).size > 10000, `replay screenshot saved: ${replayShot}`);
  view.child.kill('SIGTERM');
  const vend = await view.exited;
  t.check(vend.code === 0, `vrl view ends on SIGTERM with 0 (${vend.code})`);
  t.check(errors.length === 0, `no script errors in the replay page (${errors.join('; ')})`);
} catch (e) {
  await fail(e);
}
await close();
t.finish();
