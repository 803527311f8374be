// The study's view in a real browser (Debian's chromium through playwright-core): a short
// `vrl study table1 --view` with one seed on two workers, where a panel per stage must be
// there from the start, the pendulum must move in more than one stage (a chain's first stage
// and then its real stage, beside it), finished stages must be marked, and the chain
// selector must show what it says. Keeps a screenshot.
// Run as: node study.test.mjs --vrl build/bin/vrl --out DIR --screenshot FILE.png
import fs from 'node:fs';
import path from 'node:path';
import { args, launchBrowser, startVrl, tally, waitUntil } from './common.mjs';

const a = args();
const t = tally('browser-study');
const shot = a.screenshot || path.join(a.out, 'viewer-study-screenshot.png');
fs.rmSync(a.out, { recursive: true, force: true });
fs.mkdirSync(a.out, { recursive: true });
const studyDir = path.join(a.out, 'study');

const { context, stopAll, fail, close } = await launchBrowser({ width: 1400, height: 1000 });

const PANELS = ['real_only/seed1/real', 'sim_then_real/seed1/sim', 'sim_then_real/seed1/real',
  'virtual_then_real/seed1/virtual', 'virtual_then_real/seed1/real'];

try {
  // 20 trials a stage (about 24 s simulated) at 4x real time: about 6 s a stage, 20 s in all;
  // the two-stage chains start first, one on each worker
  const run = await startVrl(a.vrl, ['study', 'table1', '--seeds', '1', '--jobs', '2', '--max-trials', '20',
    '--quiet', '--view', '--view-port', '0', '--view-speed', '4', '--out', studyDir]);
  stopAll.push(() => run.child.kill('SIGKILL'));
  t.check(/^http:\/\/127\.0\.0\.1:\d+\/$/.test(run.url), `the URL is printed on its own line (${run.url})`);

  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(run.url);
  await page.waitForFunction(() => window.vrlView && window.vrlView.frames > 3, null, { timeout: 30000 });
  const stats = () => page.evaluate(() => JSON.parse(JSON.stringify(window.vrlView.panels)));

  let s = await stats();
  t.check(PANELS.every((n) => n in s) && Object.keys(s).length === PANELS.length,
    `a panel per condition and stage from the start (${Object.keys(s).join(', ')})`);
  t.check(await page.locator('#overview').isVisible(), 'the overview of every chain is shown');
  t.check((await page.locator('#chains .chain-row').count()) === 3, 'the overview lists the three chains');

  // a chain's stages share a row: its virtual stage beside its real stage. The page shows the
  // chains under way, so wait (bounded) for that chain's first stage to start: on a loaded
  // machine the other chain could be the only one started yet, and this one hidden
  await page.waitForFunction(() => window.vrlView.panels['virtual_then_real/seed1/virtual'].visible
    && window.vrlView.panels['virtual_then_real/seed1/virtual'].state !== 'waiting', null, { timeout: 30000 }).catch(() => {});
  const box = async (n) => page.locator(`.panel[data-panel="${n}"]`).boundingBox();
  const v = await box('virtual_then_real/seed1/virtual');
  const r = await box('virtual_then_real/seed1/real');
  t.check(v && r && Math.abs(v.y - r.y) < 2 && r.x > v.x + v.width - 2,
    `virtual and real side by side (virtual at x ${v && v.x}, real at x ${r && r.x}, same row)`);

  // the two chains that start first run at once: both pendulums move
  await page.waitForFunction(() => Object.values(window.vrlView.panels).filter((p) => p.state === 'running').length >= 2,
    null, { timeout: 30000 });
  // the stages the page has drawn at 5 new angles or more, as it counts them itself, waited
  // for until `enough` of them or the deadline: sampled by the test instead, a stage's few
  // seconds could pass unseen on a loaded machine
  const moving = async (enough, timeoutMs = 30000) => {
    const names = async () => Object.entries(await stats()).filter(([, p]) => p.moves >= 5).map(([n]) => n);
    return (await waitUntil(async () => { const n = await names(); return enough(n) && n; }, { timeoutMs })).value
      || await names();
  };
  const firstMoving = await moving((n) => n.length >= 2);
  t.check(firstMoving.length >= 2, `the pendulum moves in two running stages at once (${firstMoving.join(', ')})`);

  // a first stage ends: it is marked finished, and its chain's real stage runs beside it. What
  // the page shows then is read at that moment: the real stage ends a few seconds later
  const ended = await (await page.waitForFunction(() => {
    const p = window.vrlView.panels;
    const c = ['virtual_then_real', 'sim_then_real'].find((x) => p[`${x}/seed1/real`].state === 'running'
      && p[`${x}/seed1/${x.split('_')[0]}`].state === 'finished');
    if (!c) return null;
    const first = `${c}/seed1/${c.split('_')[0]}`;
    const node = document.querySelector(`.panel[data-panel="${first}"]`);
    return { chain: c, first, badge: node.querySelector('.badge').innerText, firstShown: node.offsetParent !== null,
      chips: [...document.querySelectorAll(`#chains .chain-row[data-chain="${c}/seed1"] .chip`)].map((e) => e.innerText) };
  }, null, { timeout: 60000 })).jsonValue();
  // the moment worth keeping: finished and running stages of the running chains side by side
  await page.waitForFunction(() => document.querySelectorAll('.group:not([hidden])').length >= 2, null, { timeout: 3000 })
    .catch(() => {});
  await page.screenshot({ path: shot, fullPage: true });
  t.check(fs.statSync(shot).size > 10000, `screenshot saved: ${shot}`);
  const { chain, first, badge, chips } = ended;
  t.check(/^finished · trial cap: 20 trials/.test(badge), `the finished stage says how it ended ('${badge}')`);
  t.check(ended.firstShown, 'the finished stage stays beside the running one');
  const realMoving = await moving((n) => n.includes(`${chain}/seed1/real`));
  t.check(realMoving.includes(`${chain}/seed1/real`), `the pendulum moves in the real stage after ${first} (${realMoving.join(', ')})`);
  // the real stage may already have run its 20 trials by then: running or finished, it is shown
  t.check(chips.length === 2 && chips[0].includes('20 trials') && /real: (trial \d+|20 trials)/.test(chips[1]),
    `the overview shows the chain's stages (${chips.join(' | ')})`);


  // the selector: every chain, then one chain alone
  await page.selectOption('#show', 'all');
  await page.waitForFunction(() => Object.values(window.vrlView.panels).every((p) => p.visible), null, { timeout: 5000 })
    .then(() => t.check(true, "'all chains' shows every panel"), () => t.check(false, "'all chains' shows every panel"));
  t.check((await page.locator('.panel:visible').count()) === 5, 'five panels are visible');
  await page.selectOption('#show', 'real_only/seed1');
  const alone = await waitUntil(async () => Object.entries(await stats()).every(([n, p]) => p.visible === n.startsWith('real_only/')));
  t.check(alone.ok, 'one chain alone shows only its panel');
  await page.selectOption('#show', 'running');

  // the study ends by itself; every panel says finished
  const end = await run.exited;
  t.check(end.code === 0, `the study ends with 0 (${end.code})`);
  t.check(fs.existsSync(path.join(studyDir, 'table1.json')), 'table1.json is written');
  await page.waitForFunction(() => document.getElementById('status').textContent === 'run finished', null, { timeout: 15000 })
    .then(() => t.check(true, 'the page says the run finished'), () => t.check(false, 'the page says the run finished'));
  // the page marks states 4 times a second: wait for every panel's mark
  s = (await waitUntil(async () => {
    const now = await stats();
    return Object.values(now).every((p) => p.state === 'finished') && now;
  })).value || await stats();
  // what each panel went through, as marked on the page four times a second
  for (const n of ['sim_then_real/seed1/real', 'virtual_then_real/seed1/real']) {
    t.check(s[n].states.join(' > ') === 'waiting > running > finished', `${n} was marked ${s[n].states.join(' > ')}`);
  }
  t.check(Object.values(s).every((p) => p.state === 'finished' && /trial cap: 20 trials/.test(p.note || '')),
    `every stage is marked finished (${Object.values(s).map((p) => p.state).join(', ')})`);
  t.check(errors.length === 0, `no script errors in the page (${errors.join('; ')})`);
} catch (e) {
  await fail(e);
}
await close();
t.finish();
