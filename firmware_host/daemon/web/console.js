// lscald's web console. Everything the page shows comes from the daemon's event stream
// (GET /api/watch: the status, then every event) and the query commands (GET /api/view, /api/result);
// the buttons send the control protocol's operate commands (POST /api/CMD), which the daemon runs
// through the same state table and handlers as lscalctl's. Commands come from GET /api/commands, so
// a command added to the daemon gets a button here without a change to this file.
'use strict';

const SVG = 'http://www.w3.org/2000/svg';
const KNOWN_BUTTONS = { 'capture': 'capture', 'discard-last': 'discard', 'calibrate': 'calibrate', 'scan': 'scan', 'new-session': 'new-session' };
const page = {
  role: 'read-only', csrf: '', state: '', session: null, poses: new Map(), sigmas: [], viewPose: null, commands: [],
};
// For the browser test and for the curious: when each event reached the page and was shown.
window.lscalTimings = [];

const $ = (id) => document.getElementById(id);
function el(tag, attrs = {}, text) {
  const e = document.createElementNS(tag === 'svg' || attrs.svg ? SVG : 'http://www.w3.org/1999/xhtml', tag);
  for (const [k, v] of Object.entries(attrs)) if (k !== 'svg') e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
const svg = (tag, attrs = {}, text) => el(tag, { ...attrs, svg: true }, text);
const fmt = (v, digits = 2) => (v === null || v === undefined || !isFinite(v) ? '–' : Number(v).toFixed(digits));

function say(text, error = false) {
  const m = $('message');
  m.textContent = text;
  m.className = 'message' + (error ? ' error' : '');
}

async function call(method, path, body) {
  const init = { method, credentials: 'same-origin', headers: {} };
  if (method !== 'GET') {
    init.headers['Content-Type'] = 'application/json';
    init.headers['X-CSRF-Token'] = page.csrf;
    init.body = JSON.stringify(body || {});
  }
  const response = await fetch(path, init);
  let reply;
  try { reply = await response.json(); } catch (e) { reply = { ok: false, error: { code: 'http', message: `HTTP ${response.status}` } }; }
  return reply;
}

async function operate(cmd, args) {
  const reply = await call('POST', '/api/' + cmd, args);
  if (!reply.ok) {
    say(`${cmd}: ${reply.error.message}`, true);
    if (reply.error.code === 'unauthorized') setRole('read-only', '');
  }
  return reply;
}

// --- roles -----------------------------------------------------------------------------------

function setRole(role, csrf) {
  page.role = role;
  page.csrf = csrf || '';
  const operator = role === 'operator';
  $('role').textContent = operator ? 'operator' : 'read-only';
  $('controls').hidden = !operator;
  $('login-card').hidden = operator;
  $('logout').hidden = !operator;
  updateButtons();
}

async function login(event) {
  event.preventDefault();
  const reply = await call('POST', '/api/login', { token: $('token').value.trim() });
  $('token').value = '';
  if (!reply.ok) return say(reply.error.message, true);
  setRole('operator', reply.result.csrf);
  say('Logged in as operator.');
}

async function logout() {
  await call('POST', '/api/logout');
  setRole('read-only', '');
}

// --- the daemon's state -------------------------------------------------------------------------

function setState(state) {
  page.state = state;
  $('state').textContent = state;
  $('state').dataset.state = state;
  updateButtons();
}

// A button is enabled in the states where the daemon's state table allows its command
// (GET /api/commands: allowed_in); the daemon refuses the rest anyway.
function allowedNow(name) {
  const c = page.commands.find((x) => x.name === name);
  return !!c && (c.allowed_in || []).includes(page.state);
}

function updateButtons() {
  $('capture').disabled = !allowedNow('capture');
  $('discard').disabled = !allowedNow('discard-last') || page.poses.size === 0;
  $('calibrate').disabled = !allowedNow('calibrate');
  $('scan').disabled = !allowedNow('scan');
  $('new-session').querySelector('button').disabled = !allowedNow('new-session');
  for (const b of $('more-commands').querySelectorAll('button')) b.disabled = !allowedNow(b.dataset.cmd);
}

function setSession(name) {
  page.session = name;
  $('session').textContent = name ? `session ${name}` : 'no session';
}

function showStatus(s) {
  setState(s.state);
  setSession(s.session);
  if (s.progress) showProgress(s.progress);
  if (s.last_pose) addPose(s.last_pose);
  if (s.result) showResult(s.result);
  if (s.last_scan) showScan(s.last_scan);
  if (s.last_pose) loadView();
}

// --- poses, progress, advice ---------------------------------------------------------------------

function addPose(q) {
  page.poses.set(q.pose, q);
  const body = $('poses').querySelector('tbody');
  let row = body.querySelector(`tr[data-pose="${CSS.escape(q.pose)}"]`);
  if (!row) {
    row = el('tr', { 'data-pose': q.pose });
    body.prepend(row);
  }
  row.replaceChildren(
    el('td', {}, q.pose),
    el('td', { class: q.accepted ? 'good' : 'bad' }, q.accepted ? 'good' : 'rejected'),
    el('td', {}, `${q.markers}/${q.markers_expected}`),
    el('td', {}, `${q.edges}/${q.edges_expected}`),
    el('td', {}, fmt(q.sync_skew_us, 0)),
    el('td', {}, (q.problems || []).join('; ')));
  updateButtons();
}

function showProgress(p) {
  const f = p.sigma_f_px, v0 = p.sigma_v0_px;
  $('sigmas').textContent = `σ(f) ${fmt(f)} px   σ(v0) ${fmt(v0)} px   ${p.accepted} good of ${p.poses}` + (p.enough ? '   — enough' : '');
  if (f !== undefined && f !== null) {
    const last = page.sigmas[page.sigmas.length - 1];
    if (!last || last.poses !== p.poses) page.sigmas.push({ poses: p.poses, f, v0 });
  }
  drawSigmas();
  $('advice').textContent = p.enough ? `Enough: ${p.advice || 'calibrate now'}` : (p.advice || '');
  drawAdvice(p.next || null);
}

function drawSigmas() {
  const chart = $('sigma-chart');
  chart.replaceChildren();
  const data = page.sigmas;
  if (!data.length) return chart.append(svg('text', { x: 300, y: 85, 'text-anchor': 'middle', class: 'label' }, 'σ after three good poses'));
  const W = 600, H = 160, L = 50, R = 10, T = 10, B = 30;
  const all = data.flatMap((d) => [d.f, d.v0]).filter((v) => v > 0);
  const lo = Math.log10(Math.min(...all)) - 0.1, hi = Math.log10(Math.max(...all)) + 0.1;
  const x = (i) => L + (data.length === 1 ? (W - L - R) / 2 : (i * (W - L - R)) / (data.length - 1));
  const y = (v) => T + ((hi - Math.log10(v)) * (H - T - B)) / Math.max(hi - lo, 1e-6);
  for (const key of ['f', 'v0']) {
    const pts = data.map((d, i) => `${x(i)},${y(d[key])}`).join(' ');
    chart.append(svg('polyline', { points: pts, class: key === 'f' ? 'sigma-f' : 'sigma-v0' }));
    data.forEach((d, i) => chart.append(svg('circle', { cx: x(i), cy: y(d[key]), r: 3, class: key === 'f' ? 'sigma-f' : 'sigma-v0' })));
  }
  data.forEach((d, i) => chart.append(svg('text', { x: x(i), y: H - 8, 'text-anchor': 'middle', class: 'label' }, `${d.poses}`)));
  chart.append(svg('text', { x: 4, y: 20, class: 'label' }, 'px (log)'));
  chart.append(svg('text', { x: W - R, y: 20, 'text-anchor': 'end', class: 'label' }, 'blue σ(f), orange σ(v0); x: poses'));
}

// The advised pose as a picture: seen from the side (tilt), from above (turn), at its distance,
// and where the scan line should cross the triangles (cut position).
function drawAdvice(next) {
  const d = $('advice-drawing');
  d.replaceChildren();
  if (!next) return;
  const view = (x0, title, angle) => {
    const g = svg('g', { transform: `translate(${x0},0)` });
    g.append(svg('text', { x: 10, y: 18, class: 'label' }, title));
    g.append(svg('rect', { x: 10, y: 88, width: 24, height: 24, rx: 3, class: 'camera' }));
    g.append(svg('line', { x1: 34, y1: 100, x2: 190, y2: 100, class: 'axis' }));
    const px = 34 + Math.min(150, Math.max(30, next.distance_m * 100));
    const r = 36, a = (angle * Math.PI) / 180;
    g.append(svg('line', { x1: px - r * Math.sin(a), y1: 100 - r * Math.cos(a), x2: px + r * Math.sin(a), y2: 100 + r * Math.cos(a), class: 'pattern' }));
    g.append(svg('text', { x: 10, y: 150, class: 'label' }, `${fmt(angle, 0)}° at ${fmt(next.distance_m, 2)} m`));
    return g;
  };
  d.append(view(0, 'from the side: tilt', next.tilt_deg));
  d.append(view(200, 'from above: turn', next.turn_deg));
  // The pattern's triangles and the scan line at the cut position.
  const g = svg('g', { transform: 'translate(410,30)' });
  g.append(svg('text', { x: 0, y: -12, class: 'label' }, 'where the scan line crosses'));
  const w = 170, h = 40;
  for (let k = 0; k < 3; k++) g.append(svg('polygon', { points: `0,${k * h} ${w},${k * h} 0,${(k + 1) * h}`, class: 'triangle' }));
  const cx = w * (next.cut_position ?? 0.5);
  g.append(svg('line', { x1: cx, y1: -4, x2: cx, y2: 3 * h + 4, class: 'cut' }));
  g.append(svg('text', { x: 0, y: 3 * h + 22, class: 'label' }, `at ${fmt((next.cut_position ?? 0.5) * 100, 0)} % of the width`));
  d.append(g);
}

// --- the last pose's view: frame image with overlay, line profile ---------------------------------

async function loadView() {
  const reply = await call('GET', '/api/view');
  if (reply.ok) showView(reply.result);
}

function clearView() {
  page.viewPose = null;
  $('frame-image').removeAttribute('src');
  $('frame-overlay').replaceChildren();
  $('profile').replaceChildren();
  $('frame-note').textContent = $('profile-note').textContent = 'no pose yet';
  $('advice').textContent = 'Capture a pose.';
  $('advice-drawing').replaceChildren();
}

function showView(v) {
  page.viewPose = v.pose;
  const f = v.frame;
  $('frame-note').textContent = `${v.pose}: ${f.markers.length} markers` + (f.cut ? ', cut found' : '');
  if (f.image) $('frame-image').src = 'data:image/jpeg;base64,' + f.image.jpeg_base64;
  const o = $('frame-overlay');
  o.setAttribute('viewBox', `0 0 ${f.width} ${f.height}`);
  o.replaceChildren();
  for (const t of f.triangles || []) o.append(svg('polygon', { points: t.map((p) => p.join(',')).join(' '), class: 'triangle' }));
  for (const m of f.markers) {
    o.append(svg('circle', { cx: m.x, cy: m.y, r: 14, class: 'marker' }));
    o.append(svg('text', { x: m.x + 18, y: m.y - 14, class: 'marker-id' }, `${m.id}`));
  }
  if (f.cut) {
    if (f.cut.line) o.append(svg('line', { x1: f.cut.line[0][0], y1: f.cut.line[0][1], x2: f.cut.line[1][0], y2: f.cut.line[1][1], class: 'cut' }));
    for (const p of f.cut.points) o.append(svg('circle', { cx: p[0], cy: p[1], r: 7, class: 'cut-point' }));
  }
  drawProfile(v.line);
}

function drawProfile(line) {
  const s = $('profile');
  s.replaceChildren();
  const prof = line.profile || [];
  $('profile-note').textContent = `${line.edges.length}/${line.edges_expected} edges, noise ${fmt(line.noise_dn, 1)} DN per line`;
  if (!prof.length) return;
  const W = 1000, H = 260, top = Math.max(...prof, 1), n = prof.length;
  for (let g = 0; g <= 4; g++) s.append(svg('line', { x1: 0, x2: W, y1: (g * H) / 4, y2: (g * H) / 4, class: 'grid' }));
  const pts = prof.map((v, i) => `${((i * W) / (n - 1)).toFixed(1)},${(H - (v / top) * (H - 10)).toFixed(1)}`).join(' ');
  s.append(svg('polyline', { points: pts, class: 'trace' }));
  for (const e of line.edges) {
    const x = (e.v * W) / (n - 1);
    s.append(svg('line', { x1: x, x2: x, y1: 0, y2: H, class: 'edge', 'data-line': e.line }));
  }
}

// --- result -----------------------------------------------------------------------------------

function showResult(r) {
  $('result-card').hidden = false;
  const box = $('result');
  const dl = el('dl');
  const row = (k, v) => {
    const dd = el('dd', {}, v);
    dl.append(el('dt', {}, k), dd);
    return dd;
  };
  row('session', r.session);
  row('f', `${fmt(r.f_px)} ± ${fmt(r.sigma_f_px)} px`);
  row('v0', `${fmt(r.v0_px)} ± ${fmt(r.sigma_v0_px)} px`);
  row('distortion', r.distortion_model);
  row('views', `${r.accepted_views} accepted, ${(r.rejected_views || []).length} rejected`);
  row('quality', r.quality_passed ? 'passed' : 'failed').classList.add(r.quality_passed ? 'passed' : 'failed');
  row('rig file', r.rig_message || (r.rig_updated ? 'updated' : 'not updated'));
  const checks = el('ul');
  for (const q of r.quality || []) checks.append(el('li', { class: q.passed ? 'passed' : 'failed' }, `${q.name}: ${q.detail}`));
  const link = el('a', { href: `/sessions/${encodeURIComponent(r.session)}/report.html`, target: '_blank', rel: 'noopener', id: 'report-link' }, 'report.html');
  box.replaceChildren(dl, checks, link);
}

// --- scans (lscalctl scan): what was recorded, and whether it is usable and how to move the target -----

function showScan(d) {
  $('scan-card').hidden = false;
  const m = d.motion || {};
  const usable = !!d.usable;
  $('scan-note').textContent = `${d.scan}: ${usable ? 'usable' : 'not usable'}`;
  $('scan-note').className = 'note ' + (usable ? 'passed' : 'failed');
  $('scan-advice').textContent = m.advice || (m.problems || []).join('; ');
  const dl = el('dl');
  const row = (k, v) => dl.append(el('dt', {}, k), el('dd', {}, v));
  row('status', d.status);
  row('lines', `${d.recorded_lines} of ${d.lines} recorded, ${d.lost_lines} lost`);
  row('frames', `${d.frames} (${d.frames_missing} missing), ${m.frames_used ?? 0} used`);
  if (m.velocity_mm_per_line) row('V', m.velocity_mm_per_line.map((q) => `${fmt(q.value, 5)} ± ${fmt(q.sigma, 5)}`).join(', ') + ' mm/line');
  if (m.along_track_mm_per_line) row('along-track pixel', `${fmt(m.along_track_mm_per_line.value, 5)} ± ${fmt(m.along_track_mm_per_line.sigma, 5)} mm`);
  if (m.along_track_mm_per_tick) row('along-track per encoder pulse', `${fmt(m.along_track_mm_per_tick.value, 6)} ± ${fmt(m.along_track_mm_per_tick.sigma, 6)} mm`);
  if (m.encoder_divider_for_square_pixels) row('encoder divider for square pixels', `${m.encoder_divider_for_square_pixels}`);
  if (m.square_pixel_line_rate_hz) row('line rate for square pixels', `${fmt(m.square_pixel_line_rate_hz.value, 1)} ± ${fmt(m.square_pixel_line_rate_hz.sigma, 1)} Hz`);
  for (const p of m.problems || []) row('problem', p);
  $('scan-result').replaceChildren(dl);
}

// --- commands added to the daemon: a button each ---------------------------------------------------

async function loadCommands() {
  const reply = await call('GET', '/api/commands');
  if (!reply.ok) return;
  page.commands = reply.result;
  const box = $('more-commands');
  box.replaceChildren();
  for (const c of page.commands) {
    if (c.access !== 'operate' || KNOWN_BUTTONS[c.name]) continue;
    const b = el('button', { 'data-cmd': c.name }, c.name);
    b.addEventListener('click', async () => {
      const args = {};
      for (const a of c.required || []) {
        const v = prompt(`${c.name}: ${a}`);
        if (v === null) return;
        args[a] = v;
      }
      const reply = await operate(c.name, args);
      if (reply.ok) say(`${c.name}: started`);
    });
    box.append(b);
  }
  updateButtons();
}

// --- the event stream -----------------------------------------------------------------------------

const handlers = {
  status: showStatus,
  state: (d) => setState(d.state),
  session: (d) => {
    setSession(d.session);
    page.poses.clear();
    page.sigmas = [];
    $('poses').querySelector('tbody').replaceChildren();
    $('result-card').hidden = true;
    $('scan-card').hidden = true;
    drawSigmas();
    clearView();
    say(`Session ${d.session} started` + (d.resumed ? ' (resumed)' : ''));
  },
  pose: (d) => {
    addPose(d.quality);
    if (d.progress) showProgress(d.progress);
    say(d.quality.accepted ? `Pose ${d.quality.pose}: good` : `Pose ${d.quality.pose} rejected: ${d.quality.problems.join('; ')}`, !d.quality.accepted);
    loadView();
  },
  discarded: (d) => {
    const row = $('poses').querySelector(`tr[data-pose="${CSS.escape(d.discarded)}"]`);
    if (row) row.classList.add('discarded');
    if (d.progress) showProgress(d.progress);
    say(`Pose ${d.discarded} discarded`);
  },
  result: (d) => {
    showResult(d);
    say(d.quality_passed ? 'Calibrated: quality checks passed' : 'Calibrated, but the quality checks failed', !d.quality_passed);
  },
  capture_failed: (d) => say(`Capture failed: ${d.message}`, true),
  scan_started: (d) => say(`Scanning ${d.scan}: ${d.lines} lines ${d.line_clock === 'encoder' ? 'triggered by the encoder' : `at ${d.line_rate_hz} lines/s`}, a frame every ${d.trigger_every} lines: move the target through the view now`),
  scan: (d) => {
    showScan(d);
    const advice = (d.motion && d.motion.advice) || '';
    say(`Scan ${d.scan} ${d.usable ? 'usable' : 'not usable'}` + (advice ? `: ${advice}` : ''), !d.usable);
  },
  scan_failed: (d) => say(`Scan ${d.scan} failed: ${d.error.message}`, true),
  calibration_failed: (d) => say(`Calibration failed: ${d.message}`, true),
  replay_failed: (d) => say(`Replay failed: ${d.message}`, true),
  button_ignored: (d) => say(`Button ignored: ${d.reason}`, true),
  fault: (d) => say(`Fault: ${d.message}` + (d.recovery ? ` (${d.recovery})` : ''), true),
  recovered: () => say('Devices are back'),
};

function logEvent(name, data) {
  const list = $('events');
  const text = data && typeof data === 'object' ? JSON.stringify(data).slice(0, 160) : String(data);
  list.prepend(el('li', {}, `${new Date().toLocaleTimeString()} ${name} ${text}`));
  while (list.children.length > 50) list.lastChild.remove();
}

function connect() {
  const source = new EventSource('/api/watch');
  source.onopen = () => $('link').classList.add('up');
  source.onerror = () => $('link').classList.remove('up');  // EventSource reconnects by itself
  source.onmessage = (message) => {
    const m = JSON.parse(message.data);
    const received = Date.now();
    (handlers[m.event] || (() => {}))(m.data);
    if (m.event !== 'status') logEvent(m.event, m.data);
    window.lscalTimings.push({ event: m.event, published_ms: m.published_ms, received_ms: received, shown_ms: Date.now() });
    if (window.lscalTimings.length > 500) window.lscalTimings.shift();
  };
}

async function start() {
  $('login').addEventListener('submit', login);
  $('logout').addEventListener('click', logout);
  $('capture').addEventListener('click', async () => { if ((await operate('capture', { wait: false })).ok) say('Capturing…'); });
  $('discard').addEventListener('click', () => operate('discard-last'));
  $('calibrate').addEventListener('click', async () => { if ((await operate('calibrate', { wait: false })).ok) say('Calibrating…'); });
  $('scan').addEventListener('click', async () => { if ((await operate('scan', { wait: false })).ok) say('Scanning…'); });
  $('new-session').addEventListener('submit', (e) => {
    e.preventDefault();
    operate('new-session', { name: $('session-name').value.trim() });
  });
  const me = await call('GET', '/api/whoami');
  setRole(me.ok ? me.result.role : 'read-only', me.ok ? me.result.csrf : '');
  await loadCommands();
  connect();
}

start();
