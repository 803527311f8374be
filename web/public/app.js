// The vrl view page: live runs streamed over Server-Sent Events (/api/stream), or one run
// folder read back (/api/info, /api/motion/N) with a scrubber over its trials.
'use strict';

(() => {
  const DEG = 180 / Math.PI;
  const HAND_WINDOW_S = 10;
  // whole trials on the trial axes
  const TRIAL_INCRS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000];
  // what the browser tests read: what was drawn, not what was received
  const view = (window.vrlView = { mode: null, frames: 0, panels: {} });

  const $ = (id) => document.getElementById(id);
  const fmt = (v, d = 2) => (v === null || v === undefined || !isFinite(v) ? '–' : Number(v).toFixed(d));

  function setStatus(text, cls) {
    const s = $('status');
    s.textContent = text;
    s.className = 'status ' + (cls || '');
  }

  // a vertical marker at a value of the x scale (the selected trial, the replay time)
  function markerPlugin(get) {
    return {
      hooks: {
        draw: (u) => {
          const x = get();
          if (x === null || x === undefined) return;
          const px = u.valToPos(x, 'x', true);
          const { top, height } = u.bbox;
          const ctx = u.ctx;
          ctx.save();
          ctx.strokeStyle = '#d9480f';
          ctx.lineWidth = 1.5 * devicePixelRatio;
          ctx.beginPath();
          ctx.moveTo(px, top);
          ctx.lineTo(px, top + height);
          ctx.stroke();
          ctx.restore();
        },
      },
    };
  }

  // A study names its panels "condition/seedN/stage": the panels of one chain (the part
  // before the last '/') share a row, so its simulation or virtual stage sits beside its real one.
  function splitName(name) {
    const i = name.lastIndexOf('/');
    return i < 0 ? { chain: '', stage: name } : { chain: name.slice(0, i), stage: name.slice(i + 1) };
  }
  const chainLabel = (chain) => chain.replace(/\/seed(\d+)$/, ' · seed $1').replace(/_/g, ' ');

  const groups = new Map();  // chain -> { name, node, body, panels }
  function group(chain) {
    if (!groups.has(chain)) {
      const node = document.createElement('section');
      node.className = 'group';
      node.dataset.chain = chain;
      if (chain) {
        const h = document.createElement('h2');
        h.className = 'chain';
        h.textContent = chainLabel(chain);
        node.appendChild(h);
      }
      const body = document.createElement('div');
      body.className = 'group-panels';
      node.appendChild(body);
      $('panels').appendChild(node);
      groups.set(chain, { name: chain, node, body, panels: [], shown: true });
      view.groups = [...groups.keys()];
    }
    return groups.get(chain);
  }

  class PanelView {
    constructor(name, scene) {
      this.name = name;
      this.scene = scene;
      const { chain, stage } = splitName(name);
      this.group = group(chain);
      this.group.panels.push(this);
      const node = $('panel-template').content.firstElementChild.cloneNode(true);
      node.dataset.panel = name;
      node.querySelector('.name').textContent = stage;
      this.badge = node.querySelector('.badge');
      this.group.body.appendChild(node);
      this.node = node;
      this.note = null;
      this.canvas = node.querySelector('canvas.scene');
      this.ctx = this.canvas.getContext('2d');
      this.readout = node.querySelector('.readout');
      this.hand = { trial: null, t: [], xc: [], xm: [] };
      this.trials = { gen: null, x: [], hold: [], units: [], sigma: [], td: [] };
      this.latest = null;
      this.decision = null;
      this.progress = null;
      this.done = false;
      this.marker = null;      // replay: selected trial
      this.handMarker = null;  // replay: playback time
      this.dirtyScene = true;
      this.dirtyHand = false;
      this.dirtyTrials = false;
      this.stats = view.panels[name] = { theta_drawn: null, moves: 0, draws: 0, trials_plotted: 0, hand_points: 0, trial: null,
        state: 'waiting', states: ['waiting'], note: null, visible: true };
      this.makeCharts();
      if (typeof ResizeObserver !== 'undefined') {
        new ResizeObserver((es) => this.resize(es[es.length - 1].contentRect.width + 24)).observe(node);
      }
    }

    // waiting (not started), running, finished, or not run (the study ended first)
    state() {
      const started = this.progress !== null || this.latest !== null;
      if (this.done) return started ? 'finished' : 'not run';
      return started ? 'running' : 'waiting';
    }

    // the badge beside the stage's name and the panel's outline say how far it is
    markState() {
      const st = this.state();
      if (st === this.stats.state && this.badgeTrial === (this.progress && this.progress.trials)) return;
      if (st !== this.stats.state) this.stats.states.push(st);
      this.stats.state = st;
      this.badgeTrial = this.progress && this.progress.trials;
      this.node.classList.remove('state-waiting', 'state-running', 'state-finished', 'state-not-run');
      this.node.classList.add('state-' + st.replace(' ', '-'));
      const trials = this.progress ? this.progress.trials : 0;
      this.badge.textContent = st === 'running' ? `running · ${trials} trials done`
        : st === 'finished' ? `finished · ${this.note || `${trials} trials`}` : st;
    }

    // the charts follow the panel's width: panels join a chain's row, and hidden ones are shown
    resize(panelWidth) {
      if (!this.handChart || panelWidth <= 0) return;
      const width = Math.max(360, Math.floor(panelWidth) - 24);
      if (width === this.chartWidth) return;
      this.chartWidth = width;
      for (const c of [this.handChart, this.holdChart, this.learnChart]) c.setSize({ width, height: 190 });
      this.dirtyScene = this.dirtyHand = true;
      this.dirtyTrials = this.trials.x.length > 0;
      this.lastTrialsDraw = 0;
    }

    makeCharts() {
      if (typeof uPlot === 'undefined') {
        this.node.querySelector('.chart.hand').textContent = 'charts unavailable: uPlot is missing (run scripts/setup.sh)';
        return;
      }
      const width = Math.max(360, this.node.clientWidth - 24);
      const base = { width, height: 190, legend: { live: false }, cursor: { drag: { x: false, y: false } } };
      this.handChart = new uPlot(
        {
          ...base,
          title: 'hand position, current trial: commanded vs measured',
          scales: { x: { time: false } },
          axes: [{ label: 'time in trial (s)' }, { label: 'x (mm)' }],
          series: [
            {},
            { label: 'commanded', stroke: '#e8590c', width: 1.5, dash: [6, 4] },
            { label: 'measured', stroke: '#1c7ed6', width: 1.5 },
          ],
          plugins: [markerPlugin(() => this.handMarker)],
        },
        [[], [], []],
        this.node.querySelector('.chart.hand'),
      );
      this.holdChart = new uPlot(
        {
          ...base,
          title: 'hold time per trial',
          scales: { x: { time: false }, u: {} },
          axes: [
            { label: 'trial', incrs: TRIAL_INCRS },
            { label: 'hold time (s)' },
            { side: 1, scale: 'u', label: 'units', grid: { show: false } },
          ],
          series: [
            {},
            { label: 'hold (s)', stroke: '#2b8a3e', width: 1.2, points: { show: false } },
            { label: 'units', scale: 'u', stroke: '#868e96', width: 1 },
          ],
          plugins: [markerPlugin(() => this.marker)],
        },
        [[], [], []],
        this.node.querySelector('.chart.hold'),
      );
      this.learnChart = new uPlot(
        {
          ...base,
          title: 'exploration σ and |TD error|, per-trial means',
          scales: { x: { time: false }, td: {} },
          axes: [
            { label: 'trial', incrs: TRIAL_INCRS },
            { label: 'σ' },
            { side: 1, scale: 'td', label: '|TD error|', grid: { show: false } },
          ],
          series: [
            {},
            { label: 'σ', stroke: '#7048e8', width: 1.2 },
            { label: '|TD error|', scale: 'td', stroke: '#c2255c', width: 1 },
          ],
          plugins: [markerPlugin(() => this.marker)],
        },
        [[], [], []],
        this.node.querySelector('.chart.learn'),
      );
    }

    // one frame of the live stream
    onFrame(p) {
      if (p.progress) this.progress = p.progress;
      this.done = p.done;
      if (p.note) this.note = this.stats.note = p.note;
      const h = this.hand;
      let gap = p.skipped > 0;
      for (const [trial, t, xc, xm, th] of p.samples) {
        if (trial !== h.trial) {
          h.trial = trial;
          h.t = [];
          h.xc = [];
          h.xm = [];
          gap = false;
        }
        // frames this page missed leave a gap, not a straight line
        if (gap && h.t.length) {
          h.t.push(h.t[h.t.length - 1]);
          h.xc.push(null);
          h.xm.push(null);
        }
        gap = false;
        h.t.push(t);
        h.xc.push(xc * 1000);
        h.xm.push(xm * 1000);
        this.latest = { trial, t, xc, xm, thDeg: th * DEG };
      }
      if (p.samples.length) {
        const tEnd = h.t[h.t.length - 1];
        let cut = 0;
        while (cut < h.t.length && tEnd - h.t[cut] > HAND_WINDOW_S) cut++;
        if (cut > 0) {
          h.t.splice(0, cut);
          h.xc.splice(0, cut);
          h.xm.splice(0, cut);
        }
        this.dirtyHand = this.dirtyScene = true;
      }
      if (p.decisions.length) {
        const [trial, t, sigma, td, value] = p.decisions[p.decisions.length - 1];
        this.decision = { trial, t, sigma, td, value };
      }
      this.dirtyScene = true;
    }

    // rows of the trial history: [trial, steps, hold_s, units_critic, units_actor, success, sigma, td, value]
    onTrials(msg) {
      const tr = this.trials;
      if (msg.gen !== tr.gen || msg.from < tr.x.length) {
        const keep = msg.gen === tr.gen ? msg.from : 0;
        for (const k of ['x', 'hold', 'units', 'sigma', 'td']) tr[k].length = keep;
        tr.gen = msg.gen;
      }
      if (msg.from > tr.x.length) return;  // out of order; the server sends it again
      for (const r of msg.rows) {
        tr.x.push(r[0]);
        tr.hold.push(r[2]);
        tr.units.push(r[3]);
        tr.sigma.push(r[6]);
        tr.td.push(r[7]);
      }
      this.dirtyTrials = true;
    }

    drawScene() {
      const { ctx, canvas, scene } = this;
      const W = canvas.width;
      const H = canvas.height;
      ctx.clearRect(0, 0, W, H);
      const s = this.latest || { t: 0, xc: 0, xm: 0, thDeg: 0 };
      const L = scene.pole_length_m;
      const baseY = H - 70;
      const k = (baseY - 20) / L;  // pixels per metre, true to scale
      const cx = W / 2;
      const xmax = scene.x_max_m;

      // the rail and the hand's failure limits
      ctx.strokeStyle = '#adb5bd';
      ctx.lineWidth = 3;
      ctx.beginPath();
      ctx.moveTo(cx - (xmax * 1.6) * k, baseY);
      ctx.lineTo(cx + (xmax * 1.6) * k, baseY);
      ctx.stroke();
      ctx.setLineDash([4, 4]);
      ctx.strokeStyle = '#e03131';
      ctx.lineWidth = 1;
      for (const side of [-1, 1]) {
        ctx.beginPath();
        ctx.moveTo(cx + side * xmax * k, baseY - 18);
        ctx.lineTo(cx + side * xmax * k, baseY + 10);
        ctx.stroke();
      }

      // the pole's failure wedge around the hand
      const hx = cx + s.xm * k;
      const tmax = (scene.theta_max_deg / 180) * Math.PI;
      ctx.strokeStyle = 'rgba(224,49,49,.35)';
      for (const side of [-1, 1]) {
        ctx.beginPath();
        ctx.moveTo(hx, baseY);
        ctx.lineTo(hx + side * Math.sin(tmax) * L * k, baseY - Math.cos(tmax) * L * k);
        ctx.stroke();
      }
      ctx.setLineDash([]);

      // commanded hand: hollow marker; measured hand: the cart that carries the pole
      const cxCmd = cx + s.xc * k;
      ctx.strokeStyle = '#e8590c';
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(cxCmd, baseY + 6);
      ctx.lineTo(cxCmd - 7, baseY + 18);
      ctx.lineTo(cxCmd + 7, baseY + 18);
      ctx.closePath();
      ctx.stroke();
      ctx.fillStyle = '#1c7ed6';
      ctx.fillRect(hx - 22, baseY - 9, 44, 18);

      // the pole, from the hand, theta from upright
      const th = (s.thDeg / 180) * Math.PI;
      const tipX = hx + Math.sin(th) * L * k;
      const tipY = baseY - Math.cos(th) * L * k;
      ctx.strokeStyle = '#343a40';
      ctx.lineWidth = 4;
      ctx.beginPath();
      ctx.moveTo(hx, baseY);
      ctx.lineTo(tipX, tipY);
      ctx.stroke();
      ctx.fillStyle = '#343a40';
      ctx.beginPath();
      ctx.arc(tipX, tipY, 7, 0, 2 * Math.PI);
      ctx.fill();
      ctx.fillStyle = '#fff';
      ctx.beginPath();
      ctx.arc(hx, baseY, 3, 0, 2 * Math.PI);
      ctx.fill();

      // the hand magnified: +-x_max across the canvas, commanded against measured
      const zy = H - 22;
      const zk = (W / 2 - 30) / xmax;
      ctx.strokeStyle = '#ced4da';
      ctx.lineWidth = 1;
      ctx.beginPath();
      ctx.moveTo(30, zy);
      ctx.lineTo(W - 30, zy);
      ctx.stroke();
      ctx.fillStyle = '#868e96';
      ctx.font = '11px system-ui, sans-serif';
      ctx.textAlign = 'center';
      ctx.fillText(`−${xmax * 100} cm`, 30, zy + 14);
      ctx.fillText('0', cx, zy + 14);
      ctx.fillText(`+${xmax * 100} cm`, W - 30, zy + 14);
      ctx.fillStyle = '#e8590c';
      ctx.fillRect(cx + s.xc * zk - 1.5, zy - 8, 3, 16);
      ctx.fillStyle = '#1c7ed6';
      ctx.beginPath();
      ctx.arc(cx + s.xm * zk, zy, 5, 0, 2 * Math.PI);
      ctx.fill();

      ctx.textAlign = 'left';
      ctx.fillStyle = '#495057';
      ctx.font = '12px system-ui, sans-serif';
      ctx.fillText(`trial ${s.trial ?? '–'}   t = ${fmt(s.t, 2)} s   θ = ${fmt(s.thDeg, 2)}°`, 10, 18);
      ctx.fillStyle = '#e8590c';
      ctx.fillText('▲ commanded', W - 190, 18);
      ctx.fillStyle = '#1c7ed6';
      ctx.fillText('■ measured', W - 95, 18);

      // how often the pendulum was drawn at a new angle, for tests that must not sample it in time
      if (this.stats.theta_drawn !== null && s.thDeg !== this.stats.theta_drawn) this.stats.moves++;
      this.stats.theta_drawn = s.thDeg;
      this.stats.trial = s.trial ?? null;
      this.stats.draws++;
    }

    drawReadout() {
      const p = this.progress || {};
      const d = this.decision || {};
      const s = this.latest || {};
      const rows = [
        ['trial', s.trial ?? '–'],
        ['time in trial', `${fmt(s.t, 2)} s`],
        ['θ', `${fmt(s.thDeg, 2)}°`],
        ['hand cmd', `${fmt((s.xc ?? NaN) * 1000, 1)} mm`],
        ['hand meas', `${fmt((s.xm ?? NaN) * 1000, 1)} mm`],
        [this.means ? 'σ, trial mean' : 'σ', fmt(d.sigma, 3)],
        [this.means ? '|TD error|, trial mean' : 'TD error', fmt(d.td, 4)],
        [this.means ? 'V, trial mean' : 'V', fmt(d.value, 3)],
        ['units', p.units ?? this.trials.units[this.trials.units.length - 1] ?? '–'],
        ['trials done', p.trials ?? this.trials.x.length],
        ['best hold', `${fmt(p.best_hold_s, 2)} s`],
        ['first success', p.first_success ? p.first_success : 'none'],
      ];
      if (this.extraRows) rows.push(...this.extraRows);
      this.readout.innerHTML = rows.map(([k, v]) => `<dt>${k}</dt><dd>${v}</dd>`).join('');
    }

    render(now) {
      if (this.dirtyScene) {
        this.drawScene();
        this.drawReadout();
        this.dirtyScene = false;
      }
      if (this.dirtyHand && this.handChart) {
        this.handChart.setData([this.hand.t, this.hand.xc, this.hand.xm]);
        this.stats.hand_points = this.hand.t.length;
        this.dirtyHand = false;
      }
      // the trial curves are redrawn at most 5 times a second: they may hold 100k points
      if (this.dirtyTrials && this.holdChart && (!this.lastTrialsDraw || now - this.lastTrialsDraw > 200)) {
        const t = this.trials;
        this.holdChart.setData([t.x, t.hold, t.units]);
        this.learnChart.setData([t.x, t.sigma, t.td]);
        this.stats.trials_plotted = t.x.length;
        this.lastTrialsDraw = now;
        this.dirtyTrials = false;
      }
    }
  }

  const panels = new Map();
  let scene = { x_max_m: 0.15, theta_max_deg: 12, pole_length_m: 0.9 };
  function panel(name) {
    if (!panels.has(name)) panels.set(name, new PanelView(name, scene));
    return panels.get(name);
  }

  // which chains are shown: 'running' (those under way: a stage started, one not finished;
  // the last ones when none is), 'all', or one chain by name. With many chains in parallel this keeps the page to
  // the few that move; the overview above lists every stage with its state.
  let showMode = 'running';
  let lastRunning = null;
  function applyFilter() {
    const list = [...groups.values()];
    let shown;
    if (list.length <= 1 || showMode === 'all') {
      shown = new Set(list.map((g) => g.name));
    } else if (showMode === 'running') {
      const underWay = (g) => {
        const st = g.panels.map((p) => p.state());
        return st.some((x) => x !== 'waiting') && st.some((x) => x === 'waiting' || x === 'running');
      };
      const running = list.filter(underWay).map((g) => g.name);
      if (running.length) lastRunning = running;
      shown = new Set(lastRunning || list.map((g) => g.name));
    } else {
      shown = new Set([showMode]);
    }
    for (const g of list) {
      const on = shown.has(g.name);
      if (on === g.shown) continue;
      g.shown = on;
      g.node.hidden = !on;
      for (const p of g.panels) {
        p.stats.visible = on;
        // redrawn when shown (the resize observer sizes the charts)
        if (on) p.dirtyScene = p.dirtyHand = p.dirtyTrials = true;
      }
    }
    view.show = showMode;
  }

  // the overview: every chain with a chip per stage; a click on a chain shows it alone
  function updateOverview() {
    const list = [...groups.values()];
    for (const p of panels.values()) p.markState();
    if (list.length <= 1) return;
    const ov = $('overview');
    ov.hidden = false;
    const sel = $('show');
    for (const g of list) {
      if (!sel.querySelector(`option[value="${CSS.escape(g.name)}"]`)) {
        const o = document.createElement('option');
        o.value = g.name;
        o.textContent = chainLabel(g.name);
        sel.appendChild(o);
      }
      let row = ov.querySelector(`.chain-row[data-chain="${CSS.escape(g.name)}"]`);
      if (!row) {
        row = document.createElement('div');
        row.className = 'chain-row';
        row.dataset.chain = g.name;
        const b = document.createElement('button');
        b.type = 'button';
        b.textContent = chainLabel(g.name);
        b.addEventListener('click', () => { sel.value = showMode = g.name; applyFilter(); });
        row.appendChild(b);
        $('chains').appendChild(row);
      }
      const chips = g.panels.map((p) => {
        const st = p.state();
        const n = p.progress ? p.progress.trials : 0;
        const what = st === 'running' ? `trial ${n + 1}` : st === 'finished' ? `${n} trials${p.progress && p.progress.reached ? ' ✓' : ''}` : st;
        return `<span class="chip state-${st.replace(' ', '-')}" title="${(p.note || st).replace(/[&"<]/g, (c) => `&#${c.charCodeAt(0)};`)}">${splitName(p.name).stage}: ${what}</span>`;
      }).join('');
      if (row.dataset.chips !== chips) {
        row.dataset.chips = chips;
        row.querySelectorAll('.chip').forEach((c) => c.remove());
        row.insertAdjacentHTML('beforeend', chips);
      }
    }
    applyFilter();
  }

  let lastOverview = 0;
  function loop(now) {
    if (now - lastOverview > 250) {
      updateOverview();
      lastOverview = now;
    }
    // hidden panels keep their data but are not drawn
    for (const p of panels.values()) if (p.group.shown) p.render(now);
    requestAnimationFrame(loop);
  }

  function startLive(info) {
    let received = 0;
    let lastCount = 0;
    let lastTime = performance.now();
    const es = new EventSource('/api/stream');
    es.addEventListener('open', () => setStatus('live', 'live'));
    es.addEventListener('frame', (ev) => {
      const f = JSON.parse(ev.data);
      view.frames++;
      received++;
      const known = panels.size;
      for (const p of f.panels) panel(p.name).onFrame(p);
      // new panels get their chains into the overview now, not at its next quarter-second
      // refresh: a page that had its first frames could still show no overview
      if (panels.size !== known) updateOverview();
      const all = [...panels.values()];
      if (all.length && all.every((p) => p.done)) setStatus('run finished', 'done');
    });
    es.addEventListener('trials', (ev) => panel(JSON.parse(ev.data).name).onTrials(JSON.parse(ev.data)));
    es.addEventListener('error', () => {
      const all = [...panels.values()];
      if (all.length && all.every((p) => p.done)) {
        setStatus('run finished', 'done');
        es.close();
      } else {
        setStatus('disconnected, retrying…', 'lost');
      }
    });
    setInterval(() => {
      const now = performance.now();
      $('rate').textContent = `${((received - lastCount) / ((now - lastTime) / 1000)).toFixed(0)} frames/s (server ${info.frame_hz} Hz)`;
      lastCount = received;
      lastTime = now;
    }, 1000);
  }

  async function startReplay(info) {
    const name = (info.summary && info.summary.env) || 'run';
    const p = panel(name);
    p.onTrials({ gen: 0, from: 0, rows: info.trials });
    p.done = true;
    if (info.summary) p.progress = { trials: info.summary.trials, best_hold_s: info.summary.best_hold_s,
      first_success: info.summary.first_success, units: info.summary.units_critic };
    setStatus(info.summary && info.summary.interrupted ? 'replay (run interrupted)' : 'replay', 'done');
    $('scrubber').hidden = false;
    const slider = $('trial');
    const trials = info.trials;
    const recorded = info.recorded;
    slider.max = String(Math.max(1, trials.length));
    slider.value = slider.max;
    const cache = new Map();
    let motion = null;
    let playing = true;
    let t0 = performance.now();
    view.replay = { recorded, selected: null, motion_trial: null, playing: true };

    async function select(index) {
      const row = trials[index - 1];
      if (!row) return;
      const trial = row[0];
      p.marker = trial;
      p.extraRows = [['selected hold', `${fmt(row[2], 2)} s`], ['selected success', row[5] ? 'yes' : 'no']];
      p.progress = { ...p.progress, units: row[3] };
      p.means = true;
      p.decision = { sigma: row[6], td: row[7], value: row[8] };
      $('trial-out').textContent = `${trial} of ${trials.length}: held ${fmt(row[2], 2)} s, ${row[3]} units${row[5] ? ', success' : ''}`;
      // the motion shown is the recorded trial nearest the one selected
      let near = null;
      for (const r of recorded) if (near === null || Math.abs(r - trial) < Math.abs(near - trial)) near = r;
      view.replay.selected = trial;
      if (near === null) {
        $('motion-note').textContent = 'no motion recorded in this folder';
        motion = null;
      } else {
        $('motion-note').textContent = near === trial ? 'motion of this trial'
          : `motion of trial ${near}, the nearest recorded (learn with --record for more)`;
        if (!cache.has(near)) cache.set(near, fetch(`/api/motion/${near}`).then((r) => r.json()));
        const m = await cache.get(near);
        if (view.replay.selected !== trial) return;
        motion = m;
        view.replay.motion_trial = near;
        const title = p.node.querySelector('.chart.hand .u-title');
        if (title) title.textContent = `hand position, trial ${near}: commanded vs measured`;
        p.hand = { trial: near, t: m.samples.map((s) => s[0]), xc: m.samples.map((s) => s[1] * 1000),
          xm: m.samples.map((s) => s[2] * 1000) };
        p.dirtyHand = true;
        t0 = performance.now();
      }
      p.dirtyTrials = p.dirtyScene = true;
      if (p.holdChart) { p.holdChart.redraw(false); p.learnChart.redraw(false); }
    }

    // playback of the selected motion, looping, in real time
    function play(now) {
      if (motion && motion.samples.length && playing) {
        const s = motion.samples;
        const dur = s[s.length - 1][0];
        const t = ((now - t0) / 1000) % Math.max(dur, 0.02);
        let i = 0;
        let lo = 0;
        let hi = s.length - 1;
        while (lo <= hi) { const mid = (lo + hi) >> 1; if (s[mid][0] <= t) { i = mid; lo = mid + 1; } else hi = mid - 1; }
        const [ts, xc, xm, thDeg] = s[i];
        p.latest = { trial: motion.trial, t: ts, xc, xm, thDeg };
        p.handMarker = ts;
        p.dirtyScene = true;
        if (p.handChart) p.handChart.redraw(false);
      }
      requestAnimationFrame(play);
    }
    slider.addEventListener('input', () => select(Number(slider.value)));
    $('play').addEventListener('click', () => {
      playing = !playing;
      view.replay.playing = playing;
      $('play').textContent = playing ? '❚❚ pause' : '▶ play';
      t0 = performance.now();
    });
    $('play').textContent = '❚❚ pause';
    await select(Number(slider.value));
    requestAnimationFrame(play);
  }

  async function main() {
    const info = await (await fetch('/api/info')).json();
    view.mode = info.mode;
    if (info.scene) scene = info.scene;
    $('title').textContent = info.title || 'vrl';
    document.title = info.title || 'vrl view';
    $('show').addEventListener('change', (e) => { showMode = e.target.value; applyFilter(); });
    requestAnimationFrame(loop);
    if (info.mode === 'replay') await startReplay(info);
    else startLive(info);
  }

  main().catch((e) => {
    setStatus('error: ' + e.message, 'lost');
    view.error = String(e);
  });
})();
