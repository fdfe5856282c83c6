// AeroPTAM ground station: the browser side of docs/station-protocol.md.
//
// Responsible for: showing the live state streamed by `aeroptam run --serve` (camera image with
// tracked points and obstacle boxes, 3D map, warning banner, obstacle list, tracking status,
// FAST corners per level, timing) and sending pause/step/speed to /api/control.
// Not responsible for: any computation of the tracker or of perception; the page only draws
// what the server sends, so that a slow or closed page can never slow the tracking.
//
// Rates: the server publishes at most 10 states/s; the page fetches the camera image at most
// every FRAME_MIN_INTERVAL_MS and the map at most every MAP_MIN_INTERVAL_MS, one request of each
// kind in flight at a time, so a slow link drops images instead of queueing them.
//
// window.__station exposes counters for the browser test (tests/web/station_test.mjs) and for
// debugging from the console. It is read-only for them; nothing in the page reads it back.

import * as THREE from 'three';

const FRAME_MIN_INTERVAL_MS = 100;   // camera image: at most ~10/s
const FRAME_RETRY_MS = 1000;         // after a failed image request
const MAP_MIN_INTERVAL_MS = 500;     // map: at most 2/s
const MAP_RETRY_MS = 2000;           // after a failed map request
const PLOT_FRAMES = 300;             // FAST corner history
const PLOT_REDRAW_MS = 200;
const RECONNECT_MIN_MS = 1000;
const RECONNECT_MAX_MS = 10000;
const BEEP_PERIOD_MS = 700;

// Pyramid levels 0..3 (PTAM's red, yellow, green, blue); kept in step with style.css.
const LEVEL_COLOURS = ['#ff4d4d', '#ffd23f', '#3ddc5a', '#3d9bff'];
const BOX_COLOUR = '#ffb347';
const WARN_COLOUR = '#ff2020';
const SCENE_BACKGROUND = 0x05070a;

const $ = (id) => document.getElementById(id);

const station = {
  connected: false,
  state: null,
  statesReceived: 0,
  recent: [],           // [seq, frame, paused] of the last 50 states
  parseErrors: 0,
  mapPointCount: 0,     // points in the three.js scene (from the last /api/map)
  mapKeyframeCount: 0,  // keyframe frustums in the scene
  mapVersion: null,     // version of the map in the scene
  mapFetches: 0,
  trajectoryLength: 0,  // vertices of the trajectory line
  obstacleBoxes: 0,     // obstacle boxes in the scene
  dronePose: false,     // the drone marker shows a pose
  frameImagesLoaded: 0,
  cameraPointsDrawn: 0,
  cameraBoxesDrawn: 0,
  warningActive: false,
  bannerShown: false,   // active or ended warnings on the banner
  bannerChanges: 0,     // times the warning banner went on or off
  bannerChangedAt: 0,   // performance.now() of the last change
  endedBanner: null,    // the last banner text that showed only ended warnings
  webgl: false,
  renders: 0,
  controlReplies: 0,
  countScenePixels: () => countScenePixels(),
};
window.__station = station;

// ---------------------------------------------------------------------------------------------
// Formatting

function isNum(x) {
  return typeof x === 'number' && Number.isFinite(x);
}

function fmt(x, digits = 2) {
  return isNum(x) ? x.toFixed(digits) : '–';
}

function setText(id, text) {
  const el = $(id);
  if (el && el.textContent !== text) el.textContent = text;
}

function unitsOf(s) {
  return s && typeof s.units === 'string' && s.units ? s.units : 'map units';
}

function shortUnits(units) {
  return units === 'm' ? 'm' : 'mu';
}

function byTtc(a, b) {
  const ta = isNum(a.ttc) ? a.ttc : Infinity;
  const tb = isNum(b.ttc) ? b.ttc : Infinity;
  return ta - tb;
}

// ---------------------------------------------------------------------------------------------
// Connection: EventSource on api/events, api/state as the first answer.

let eventSource = null;
let reconnectTimer = null;
let reconnectDelay = RECONNECT_MIN_MS;
let lastSeq = -Infinity;

function setConnection(state) {
  const el = $('connection');
  const text = { connecting: 'connecting…', connected: 'connected', disconnected: 'disconnected' }[state];
  el.textContent = text;
  el.className = `conn conn-${state}`;
  el.dataset.state = state;
  station.connected = state === 'connected';
  updateControls();
}

function connect() {
  if (reconnectTimer) {
    clearTimeout(reconnectTimer);
    reconnectTimer = null;
  }
  if (eventSource) eventSource.close();
  const es = new EventSource('api/events');
  eventSource = es;
  es.addEventListener('open', () => {
    reconnectDelay = RECONNECT_MIN_MS;
    // A restarted server counts from 0 again and has a new map: take everything afresh.
    lastSeq = -Infinity;
    mapReq.loadedVersion = null;
    frameReq.loadedFrame = null;
    setConnection('connected');
    fetchState();
  });
  es.addEventListener('state', (ev) => onMessage(ev.data));
  es.addEventListener('message', (ev) => onMessage(ev.data));  // unnamed events, if any
  es.addEventListener('error', () => {
    if (eventSource !== es) return;
    setConnection('disconnected');
    if (es.readyState === EventSource.CLOSED) {
      // The browser gave up (e.g. a non-200 answer): retry ourselves with a back-off.
      es.close();
      eventSource = null;
      scheduleReconnect();
    }
    // Otherwise the browser is reconnecting by itself.
  });
}

function scheduleReconnect() {
  if (reconnectTimer) return;
  reconnectTimer = setTimeout(() => {
    reconnectTimer = null;
    connect();
  }, reconnectDelay);
  reconnectDelay = Math.min(RECONNECT_MAX_MS, reconnectDelay * 2);
}

async function fetchState() {
  try {
    const res = await fetch('api/state', { cache: 'no-store' });
    if (!res.ok) return;
    onState(await res.json());
  } catch {
    // Unreachable server: the connection indicator says so.
  }
}

function onMessage(data) {
  let s;
  try {
    s = JSON.parse(data);
  } catch {
    station.parseErrors += 1;
    console.warn('station: an event was not valid JSON');
    return;
  }
  onState(s);
}

function onState(s) {
  if (!s || typeof s !== 'object') return;
  if (isNum(s.seq)) {
    if (s.seq < lastSeq) return;  // an older answer (api/state racing the stream)
    lastSeq = s.seq;
  }
  station.state = s;
  station.statesReceived += 1;
  station.recent.push([s.seq, s.frame, s.paused]);  // for the test's diagnostics
  if (station.recent.length > 50) station.recent.shift();
  updateHeader(s);
  updateControls();
  updateBanner(s);
  updateObstacleTable(s);
  updateLevels(s);
  updateCounts(s);
  pushPlot(s);
  scheduleFrame();
  drawCamera();
  updateSceneFromState(s);
  scheduleMap();
}

// ---------------------------------------------------------------------------------------------
// Header, counts, tables

function updateHeader(s) {
  const status = typeof s.status === 'string' ? s.status : 'unknown';
  const el = $('status');
  el.textContent = status;
  el.className = `status status-${['initialising', 'good', 'dodgy', 'lost'].includes(status) ? status : 'unknown'}`;
  el.dataset.status = status;
  setText('message', typeof s.message === 'string' ? s.message : '');
  setText('frame', isNum(s.frame) ? String(s.frame) : '–');
  setText('time', fmt(s.t, 2));
  setText('fps', fmt(s.fps, 1));
  setText('latency', fmt(s.latency_ms, 1));
  setText('tracking-ms', fmt(s.tracking_ms, 1));
}

function updateCounts(s) {
  const units = unitsOf(s);
  setText('keyframes', isNum(s.keyframes) ? String(s.keyframes) : '–');
  setText('map-points', isNum(s.map_points) ? String(s.map_points) : '–');
  setText('map-version', isNum(s.map_version) ? String(s.map_version) : '–');
  setText('units', units);
  setText('warning-thresh', isNum(s.warning_thresh) ? `${fmt(s.warning_thresh, 2)} ${units}` : '–');
  setText('horizontal-speed', isNum(s.horizontal_speed) ? `${fmt(s.horizontal_speed, 2)} ${units}/s` : '–');
  let input = 'running';
  if (s.finished) input = 'finished';
  else if (s.live) input = 'live';
  else if (s.paused) input = 'paused';
  setText('input-state', input);
  const note = $('finished');
  note.hidden = !s.finished;
  note.dataset.finished = s.finished ? 'true' : 'false';
}

function updateObstacleTable(s) {
  const tbody = $('obstacles').tBodies[0];
  const list = Array.isArray(s.obstacles) ? s.obstacles.slice().sort(byTtc) : [];
  const units = shortUnits(unitsOf(s));
  const endedIds = new Set(endedWarnings(s).map((w) => w.obstacle_id));
  const rows = [];
  for (const o of list) {
    const tr = document.createElement('tr');
    if (o.warning) tr.className = 'warn';
    else if (endedIds.has(o.id)) tr.className = 'warn-ended';
    tr.dataset.id = String(o.id);
    const cells = [
      String(o.id),
      `${fmt(o.distance_nearest)} ${units}`,
      `${fmt(o.distance_centre)} ${units}`,
      fmt(o.ttc, 1),
      `${fmt(o.closing_speed)} ${units}/s`,
      `${fmt(o.azimuth_deg, 0)}°`,
      `${fmt(o.elevation_deg, 0)}°`,
      isNum(o.points) ? String(o.points) : '–',
    ];
    for (const c of cells) {
      const td = document.createElement('td');
      td.textContent = c;
      tr.appendChild(td);
    }
    rows.push(tr);
  }
  if (rows.length === 0) {
    const tr = document.createElement('tr');
    tr.className = 'empty';
    const td = document.createElement('td');
    td.colSpan = 8;
    td.textContent = 'no obstacles';
    tr.appendChild(td);
    rows.push(tr);
  }
  tbody.replaceChildren(...rows);
}

function updateLevels(s) {
  const tbody = $('levels').tBodies[0];
  const rows = [];
  for (let l = 0; l < 4; ++l) {
    const tr = document.createElement('tr');
    const values = [
      `L${l}`,
      Array.isArray(s.corners) ? fmt(s.corners[l], 0) : '–',
      Array.isArray(s.thresholds) ? fmt(s.thresholds[l], 0) : '–',
      Array.isArray(s.attempted) ? fmt(s.attempted[l], 0) : '–',
      Array.isArray(s.found) ? fmt(s.found[l], 0) : '–',
    ];
    values.forEach((v, i) => {
      const td = document.createElement('td');
      td.textContent = v;
      if (i === 0) td.style.color = LEVEL_COLOURS[l];
      tr.appendChild(td);
    });
    rows.push(tr);
  }
  tbody.replaceChildren(...rows);
}

// ---------------------------------------------------------------------------------------------
// Warning banner and the optional beep

// The banner shows the active warnings; when none is active, the warnings that ended in the last
// seconds of input time (the state's recent_warnings, held by the station) stay on it, marked as
// ended, so a warning shorter than this page's update interval is still seen.
const END_REASONS = {
  clear: 'cleared', lost: 'obstacle left the map', 'tracking-lost': 'tracking lost', 'new-map': 'new map',
  finish: 'input ended',
};

function endedWarnings(s) {
  if (!Array.isArray(s.recent_warnings)) return [];
  return s.recent_warnings.filter((w) => w && w.active === false && isNum(w.t_end));
}

function updateBanner(s) {
  const banner = $('warning-banner');
  const warnings = Array.isArray(s.warnings) ? s.warnings.slice().sort(byTtc) : [];
  const units = unitsOf(s);
  const active = warnings.length > 0;
  const ended = active ? [] : endedWarnings(s).sort((a, b) => b.t_end - a.t_end);
  const shown = active || ended.length > 0;
  if (active) {
    const lines = warnings.map((w) => {
      const span = document.createElement('span');
      span.className = 'warning-line';
      span.dataset.obstacleId = String(w.obstacle_id);
      span.textContent = `OBSTACLE ${w.obstacle_id}: ${fmt(w.distance, 2)} ${units}, TTC ${fmt(w.ttc, 1)} s`;
      return span;
    });
    banner.replaceChildren(...lines);
  } else if (ended.length > 0) {
    const lines = ended.map((w) => {
      const span = document.createElement('span');
      span.className = 'warning-line ended';
      span.dataset.obstacleId = String(w.obstacle_id);
      const ago = isNum(s.t) ? Math.max(0, s.t - w.t_end) : null;
      const why = END_REASONS[w.reason] ? ` (${END_REASONS[w.reason]})` : '';
      span.textContent = `OBSTACLE ${w.obstacle_id}: ${fmt(w.distance, 2)} ${unitsOf(w)}, TTC ${fmt(w.ttc, 1)} s`
        + ` · ended ${fmt(ago, 1)} s ago${why}, closest ${fmt(w.min_distance, 2)} ${unitsOf(w)}`;
      return span;
    });
    banner.replaceChildren(...lines);
  } else if (banner.childElementCount > 0) {
    banner.replaceChildren();
  }
  banner.hidden = !shown;
  banner.dataset.active = shown ? 'true' : 'false';
  banner.dataset.ended = !active && shown ? 'true' : 'false';
  if (!active && shown) station.endedBanner = banner.textContent;
  if (shown !== station.bannerShown) {
    station.bannerChanges += 1;
    station.bannerChangedAt = performance.now();
  }
  station.bannerShown = shown;
  station.warningActive = active;  // the beep is for active warnings only

  // Without tracking there is no obstacle information: say so, the red banner cannot.
  const lost = $('lost-banner');
  const isLost = s.status === 'lost' && !s.finished;
  lost.hidden = !isLost;
  lost.dataset.active = isLost ? 'true' : 'false';
  document.title = active ? `⚠ WARNING · AeroPTAM ground station`
    : shown ? 'warning ended · AeroPTAM ground station' : 'AeroPTAM ground station';
  updateBeep(active);
}

let audioContext = null;
let soundOn = false;
let beepTimer = null;

function toggleSound() {
  // Created on the user's click only: no autoplay-policy complaints.
  if (!audioContext) {
    const Ctx = window.AudioContext || window.webkitAudioContext;
    if (!Ctx) {
      setText('control-msg', 'no WebAudio in this browser');
      return;
    }
    audioContext = new Ctx();
  }
  soundOn = !soundOn;
  if (soundOn && audioContext.state === 'suspended') audioContext.resume().catch(() => {});
  const btn = $('sound');
  btn.textContent = soundOn ? 'Sound on' : 'Sound off';
  btn.setAttribute('aria-pressed', soundOn ? 'true' : 'false');
  updateBeep(station.warningActive);
}

function beep() {
  if (!audioContext || !soundOn || audioContext.state !== 'running') return;
  const t0 = audioContext.currentTime;
  const osc = audioContext.createOscillator();
  const gain = audioContext.createGain();
  osc.type = 'square';
  osc.frequency.value = 880;
  gain.gain.setValueAtTime(0.0001, t0);
  gain.gain.exponentialRampToValueAtTime(0.2, t0 + 0.01);
  gain.gain.exponentialRampToValueAtTime(0.0001, t0 + 0.18);
  osc.connect(gain).connect(audioContext.destination);
  osc.start(t0);
  osc.stop(t0 + 0.2);
}

function updateBeep(active) {
  const want = active && soundOn;
  if (want && !beepTimer) {
    beep();
    beepTimer = setInterval(beep, BEEP_PERIOD_MS);
  } else if (!want && beepTimer) {
    clearInterval(beepTimer);
    beepTimer = null;
  }
}

// ---------------------------------------------------------------------------------------------
// Controls: pause / resume / step / speed (recorded input only)

let controlBusy = false;

function updateControls() {
  const s = station.state;
  const usable = station.connected && s && !s.live && !s.finished;
  const pause = $('pause');
  const paused = !!(s && s.paused);
  pause.disabled = !usable || controlBusy;
  pause.textContent = paused ? 'Resume' : 'Pause';
  pause.dataset.paused = paused ? 'true' : 'false';
  $('step').disabled = !usable || !paused || controlBusy;
  const speed = $('speed');
  speed.disabled = !usable;
  if (s && isNum(s.speed) && document.activeElement !== speed) selectSpeed(s.speed);
  let title = '';
  if (s && s.live) title = 'live input: pause, step and speed are not available';
  else if (s && s.finished) title = 'input finished';
  for (const id of ['pause', 'step', 'speed']) $(id).title = title;
}

function selectSpeed(value) {
  const speed = $('speed');
  const text = String(value);
  let option = Array.from(speed.options).find((o) => Number(o.value) === value);
  if (!option) {
    option = document.createElement('option');
    option.value = text;
    option.textContent = `${text}×`;
    speed.appendChild(option);
  }
  if (speed.value !== option.value) speed.value = option.value;
}

async function sendControl(body) {
  controlBusy = true;
  updateControls();
  try {
    const res = await fetch('api/control', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(body),
    });
    let reply = null;
    try {
      reply = await res.json();
    } catch {
      reply = null;
    }
    if (!res.ok) {
      setText('control-msg', reply && reply.error ? String(reply.error) : `refused (HTTP ${res.status})`);
      return;
    }
    setText('control-msg', '');
    station.controlReplies += 1;
    if (reply && station.state) {
      // Show the answer at once; the next state confirms it.
      if (typeof reply.paused === 'boolean') station.state.paused = reply.paused;
      if (isNum(reply.speed)) station.state.speed = reply.speed;
    }
  } catch {
    setText('control-msg', 'server unreachable');
  } finally {
    controlBusy = false;
    updateControls();
  }
}

function initControls() {
  $('pause').addEventListener('click', () => {
    const paused = !!(station.state && station.state.paused);
    sendControl({ action: paused ? 'resume' : 'pause' });
  });
  $('step').addEventListener('click', () => sendControl({ action: 'step' }));
  $('speed').addEventListener('change', (ev) => {
    const value = Number(ev.target.value);
    if (Number.isFinite(value) && value >= 0) sendControl({ action: 'speed', value });
    ev.target.blur();
  });
  $('sound').addEventListener('click', toggleSound);
  $('fit-view').addEventListener('click', () => {
    orbit.userMoved = false;
    fitView();
  });
}

// ---------------------------------------------------------------------------------------------
// Camera image with tracked points and obstacle boxes

const frameReq = { inFlight: false, timer: null, lastStart: -Infinity, loadedFrame: null, notBefore: 0 };
let cameraImage = null;  // ImageBitmap of the last image

function scheduleFrame() {
  const s = station.state;
  if (!s || !isNum(s.frame) || s.frame < 0 || !station.connected) return;
  if (s.frame === frameReq.loadedFrame || frameReq.inFlight || frameReq.timer) return;
  const now = performance.now();
  const wait = Math.max(0, frameReq.lastStart + FRAME_MIN_INTERVAL_MS - now, frameReq.notBefore - now);
  frameReq.timer = setTimeout(loadFrame, wait);
}

async function loadFrame() {
  frameReq.timer = null;
  const s = station.state;
  if (!s || !isNum(s.frame)) return;
  const frame = s.frame;
  frameReq.inFlight = true;
  frameReq.lastStart = performance.now();
  try {
    const res = await fetch(`api/frame.jpg?i=${frame}`, { cache: 'no-store' });
    if (res.ok && res.status !== 204) {
      const bitmap = await createImageBitmap(await res.blob());
      if (cameraImage && cameraImage.close) cameraImage.close();
      cameraImage = bitmap;
      frameReq.loadedFrame = frame;
      station.frameImagesLoaded += 1;
      $('camera-empty').hidden = true;
      drawCamera();
    } else {
      frameReq.notBefore = performance.now() + FRAME_RETRY_MS;
    }
  } catch {
    frameReq.notBefore = performance.now() + FRAME_RETRY_MS;
  } finally {
    frameReq.inFlight = false;
    scheduleFrame();
  }
}

function drawCamera() {
  const canvas = $('camera');
  const s = station.state;
  const width = (s && s.image && isNum(s.image.width) && s.image.width) || (cameraImage && cameraImage.width) || 640;
  const height = (s && s.image && isNum(s.image.height) && s.image.height) || (cameraImage && cameraImage.height) || 360;
  if (canvas.width !== width) canvas.width = width;
  if (canvas.height !== height) canvas.height = height;
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, width, height);
  if (cameraImage) ctx.drawImage(cameraImage, 0, 0, width, height);
  if (!s) return;

  // Pixel centres: (0, 0) is the centre of the top-left pixel, hence the +0.5.
  let drawn = 0;
  if (Array.isArray(s.points)) {
    const byLevel = [[], [], [], []];
    for (const p of s.points) {
      if (!Array.isArray(p) || !isNum(p[0]) || !isNum(p[1])) continue;
      const level = Math.min(3, Math.max(0, Math.round(isNum(p[2]) ? p[2] : 0)));
      byLevel[level].push(p);
    }
    // Coarse levels first so the fine (most numerous) points stay on top.
    for (let level = 3; level >= 0; --level) {
      ctx.fillStyle = LEVEL_COLOURS[level];
      const r = 1.5 + 0.75 * level;
      for (const p of byLevel[level]) {
        ctx.fillRect(p[0] + 0.5 - r, p[1] + 0.5 - r, 2 * r, 2 * r);
        drawn += 1;
      }
    }
  }
  station.cameraPointsDrawn = drawn;

  let boxes = 0;
  const units = shortUnits(unitsOf(s));
  ctx.font = 'bold 14px system-ui, sans-serif';
  ctx.textBaseline = 'bottom';
  for (const o of Array.isArray(s.obstacles) ? s.obstacles : []) {
    const b = o.box_uv;
    if (!Array.isArray(b) || b.length !== 4 || !b.every(isNum)) continue;
    const colour = o.warning ? WARN_COLOUR : BOX_COLOUR;
    const x0 = Math.min(b[0], b[2]) + 0.5;
    const y0 = Math.min(b[1], b[3]) + 0.5;
    const w = Math.abs(b[2] - b[0]);
    const h = Math.abs(b[3] - b[1]);
    ctx.lineWidth = o.warning ? 4 : 2;
    ctx.strokeStyle = colour;
    ctx.strokeRect(x0, y0, w, h);
    const label = `#${o.id} ${fmt(o.distance_nearest)} ${units}`;
    const tw = ctx.measureText(label).width;
    const ly = Math.max(18, y0);
    const lx = Math.min(Math.max(0, x0), width - tw - 6);
    ctx.fillStyle = colour;
    ctx.fillRect(lx, ly - 18, tw + 6, 18);
    ctx.fillStyle = o.warning ? '#fff' : '#000';
    ctx.fillText(label, lx + 3, ly - 2);
    boxes += 1;
  }
  station.cameraBoxesDrawn = boxes;
}

// ---------------------------------------------------------------------------------------------
// FAST corners per level over the last PLOT_FRAMES frames (uPlot)

const plotData = [[], [], [], [], [], [], [], [], []];  // t, corners L0..L3, thresholds L0..L3
let plot = null;
const plotFrames = [];  // frame index of each sample
let plotLastFrame = null;
let plotRedrawTimer = null;

function initPlot() {
  const el = $('corners-plot');
  if (typeof window.uPlot !== 'function') {
    el.textContent = 'plot library missing (vendor/uPlot.iife.min.js)';
    return;
  }
  const series = [{ label: 't (s)', value: (u, v) => (v == null ? '–' : v.toFixed(2)) }];
  for (let l = 0; l < 4; ++l) {
    series.push({ label: `corners L${l}`, stroke: LEVEL_COLOURS[l], width: 1.5, scale: 'corners', points: { show: false } });
  }
  for (let l = 0; l < 4; ++l) {
    series.push({ label: `thr L${l}`, stroke: LEVEL_COLOURS[l], width: 1, dash: [4, 4], scale: 'thr', show: l === 0, points: { show: false } });
  }
  const axisStyle = { stroke: '#8d98a7', grid: { stroke: '#2d3540', width: 1 }, ticks: { stroke: '#2d3540' } };
  plot = new window.uPlot({
    width: Math.max(300, el.clientWidth || 600),
    height: 200,
    scales: { x: { time: false }, corners: { auto: true }, thr: { auto: true } },
    series,
    axes: [
      { ...axisStyle, label: 't (s)' },
      { ...axisStyle, scale: 'corners', label: 'FAST corners' },
      { ...axisStyle, scale: 'thr', side: 1, label: 'threshold', grid: { show: false } },
    ],
    legend: { live: true },
    cursor: { drag: { x: false, y: false } },
  }, plotData, el);
  new ResizeObserver(() => {
    const w = el.clientWidth;
    if (plot && w > 0 && Math.abs(w - plot.width) > 2) plot.setSize({ width: w, height: 200 });
  }).observe(el);
}

function pushPlot(s) {
  if (!isNum(s.frame) || !isNum(s.t) || !Array.isArray(s.corners)) return;
  if (plotLastFrame !== null && s.frame < plotLastFrame) {
    for (const a of plotData) a.length = 0;  // a new run
    plotFrames.length = 0;
  } else if (s.frame === plotLastFrame) {
    return;
  }
  plotLastFrame = s.frame;
  plotFrames.push(s.frame);
  plotData[0].push(s.t);
  for (let l = 0; l < 4; ++l) {
    plotData[1 + l].push(isNum(s.corners[l]) ? s.corners[l] : null);
    const thr = Array.isArray(s.thresholds) ? s.thresholds[l] : null;
    plotData[5 + l].push(isNum(thr) ? thr : null);
  }
  // The server skips frames (10 states/s at most): keep the samples of the last PLOT_FRAMES frames.
  while (plotFrames.length > 1 && s.frame - plotFrames[0] >= PLOT_FRAMES) {
    plotFrames.shift();
    for (const a of plotData) a.shift();
  }
  if (plot && !plotRedrawTimer) {
    plotRedrawTimer = setTimeout(() => {
      plotRedrawTimer = null;
      plot.setData(plotData);
    }, PLOT_REDRAW_MS);
  }
}

// ---------------------------------------------------------------------------------------------
// 3D view (three.js): map points, keyframes, trajectory, drone, obstacles

const view = {
  renderer: null,
  scene: new THREE.Scene(),
  camera: new THREE.PerspectiveCamera(55, 16 / 9, 0.001, 1000),
  up: new THREE.Vector3(0, -1, 0),  // world "up": minus the mean camera y axis (y points down)
  scale: 0.05,                      // size of a keyframe frustum, map units
  dirty: false,  // a render is queued
};
const orbit = { target: new THREE.Vector3(), radius: 2, theta: 0, phi: 1.0, userMoved: false };

const pointsGeometry = new THREE.BufferGeometry();
const pointsObject = new THREE.Points(
  pointsGeometry,
  new THREE.PointsMaterial({ size: 3, sizeAttenuation: false, vertexColors: true }),
);
const keyframesGeometry = new THREE.BufferGeometry();
const keyframesObject = new THREE.LineSegments(keyframesGeometry, new THREE.LineBasicMaterial({ color: 0x9fb4ff }));
const trajectory = { data: new Float32Array(3 * 1024), count: 0, lastT: -Infinity };
const trajectoryGeometry = new THREE.BufferGeometry();
const trajectoryObject = new THREE.Line(trajectoryGeometry, new THREE.LineBasicMaterial({ color: 0x00e5ff }));
const drone = new THREE.Group();
const obstacleObjects = [];  // pool of {box: LineSegments, fill: Mesh, label: div}
const unitBoxEdges = new THREE.EdgesGeometry(new THREE.BoxGeometry(1, 1, 1));
const unitBox = new THREE.BoxGeometry(1, 1, 1);

function frustumSegments(size) {
  // Camera frame: x right, y down, z forward. Image aspect about 16:9.
  const w = size * 0.8;
  const h = size * 0.45;
  const d = size;
  const c = [0, 0, 0];
  const corners = [[-w, -h, d], [w, -h, d], [w, h, d], [-w, h, d]];
  const seg = [];
  for (const k of corners) seg.push(c, k);
  for (let i = 0; i < 4; ++i) seg.push(corners[i], corners[(i + 1) % 4]);
  seg.push([-w * 0.3, -h, d], [0, -h * 1.6, d], [0, -h * 1.6, d], [w * 0.3, -h, d]);  // "up" tick
  return seg;
}

function matrixFromRowMajor(m) {
  if (!Array.isArray(m) || m.length !== 16 || !m.every(isNum)) return null;
  const M = new THREE.Matrix4();
  M.set(...m);  // Matrix4.set takes row-major arguments
  return M;
}

function initScene() {
  const container = $('scene');
  view.scene.background = new THREE.Color(SCENE_BACKGROUND);
  pointsObject.frustumCulled = false;
  keyframesObject.frustumCulled = false;
  trajectoryObject.frustumCulled = false;
  trajectoryGeometry.setAttribute('position', new THREE.BufferAttribute(trajectory.data, 3));
  trajectoryGeometry.setDrawRange(0, 0);
  view.scene.add(pointsObject, keyframesObject, trajectoryObject, drone);
  drone.matrixAutoUpdate = false;
  drone.visible = false;
  rebuildDrone();

  try {
    view.renderer = new THREE.WebGLRenderer({ antialias: true });
  } catch {
    view.renderer = null;
  }
  if (!view.renderer) {
    $('scene-note').textContent = '3D view unavailable: WebGL could not start in this browser';
    return;
  }
  station.webgl = true;
  view.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
  container.prepend(view.renderer.domElement);
  const resize = () => {
    const w = container.clientWidth;
    const h = container.clientHeight;
    if (w <= 0 || h <= 0) return;
    view.renderer.setSize(w, h, false);
    view.camera.aspect = w / h;
    view.camera.updateProjectionMatrix();
    requestRender();
  };
  new ResizeObserver(resize).observe(container);
  resize();
  initOrbit(view.renderer.domElement);
  applyOrbit();
}

function rebuildDrone() {
  for (const c of drone.children.slice()) {
    drone.remove(c);
    if (c.geometry) c.geometry.dispose();
  }
  const size = view.scale * 1.6;
  const geo = new THREE.BufferGeometry().setFromPoints(frustumSegments(size).map((p) => new THREE.Vector3(...p)));
  const lines = new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ color: 0xffffff }));
  const body = new THREE.Mesh(new THREE.SphereGeometry(size * 0.18, 12, 8), new THREE.MeshBasicMaterial({ color: 0xffffff }));
  drone.add(lines, body);
}

function requestRender() {
  if (view.dirty) return;
  view.dirty = true;
  requestAnimationFrame(render);
}

function render() {
  view.dirty = false;
  if (!view.renderer) return;
  view.renderer.render(view.scene, view.camera);
  station.renders += 1;
  updateLabels();
}

// World up from the keyframes: cameras fly roughly level, so minus their mean y axis is up.
function upFromKeyframes(keyframes) {
  const up = new THREE.Vector3();
  for (const k of keyframes) {
    const m = k.T_w_c;
    up.x -= m[1];
    up.y -= m[5];
    up.z -= m[9];
  }
  if (up.lengthSq() < 1e-12) return new THREE.Vector3(0, -1, 0);
  return up.normalize();
}

function median(values) {
  if (values.length === 0) return 0;
  const a = Float64Array.from(values).sort();
  return a[Math.floor(a.length / 2)];
}

function applyMap(map) {
  const pts = Array.isArray(map.points) ? map.points : [];
  const positions = new Float32Array(pts.length * 3);
  const colours = new Float32Array(pts.length * 3);
  const colour = new THREE.Color();
  const levelColours = LEVEL_COLOURS.map((c) => new THREE.Color(c));
  let n = 0;
  const xs = [];
  const ys = [];
  const zs = [];
  for (const p of pts) {
    if (!Array.isArray(p) || !isNum(p[0]) || !isNum(p[1]) || !isNum(p[2])) continue;
    positions[3 * n] = p[0];
    positions[3 * n + 1] = p[1];
    positions[3 * n + 2] = p[2];
    colour.copy(levelColours[Math.min(3, Math.max(0, Math.round(isNum(p[3]) ? p[3] : 0)))]);
    colours[3 * n] = colour.r;
    colours[3 * n + 1] = colour.g;
    colours[3 * n + 2] = colour.b;
    xs.push(p[0]);
    ys.push(p[1]);
    zs.push(p[2]);
    n += 1;
  }
  pointsGeometry.setAttribute('position', new THREE.BufferAttribute(positions.subarray(0, 3 * n), 3));
  pointsGeometry.setAttribute('color', new THREE.BufferAttribute(colours.subarray(0, 3 * n), 3));
  pointsGeometry.computeBoundingSphere();
  station.mapPointCount = n;

  // Scene scale: median distance of the points from their median, for frustum sizes and the view.
  const centre = new THREE.Vector3(median(xs), median(ys), median(zs));
  const dists = [];
  for (let i = 0; i < n; ++i) {
    dists.push(Math.hypot(positions[3 * i] - centre.x, positions[3 * i + 1] - centre.y, positions[3 * i + 2] - centre.z));
  }
  const extent = n > 0 ? Math.max(median(dists), 1e-3) : 1;
  const newScale = Math.max(1e-3, 0.06 * extent);
  if (Math.abs(newScale - view.scale) > 0.25 * view.scale) {
    view.scale = newScale;
    rebuildDrone();
  }
  view.extent = extent;
  view.centre = centre;

  const kfs = (Array.isArray(map.keyframes) ? map.keyframes : []).filter(
    (k) => k && Array.isArray(k.T_w_c) && k.T_w_c.length === 16 && k.T_w_c.every(isNum),
  );
  const seg = frustumSegments(view.scale);
  const kfPositions = new Float32Array(kfs.length * seg.length * 3);
  const v = new THREE.Vector3();
  let j = 0;
  for (const k of kfs) {
    const M = matrixFromRowMajor(k.T_w_c);
    for (const p of seg) {
      v.set(p[0], p[1], p[2]).applyMatrix4(M);
      kfPositions[j++] = v.x;
      kfPositions[j++] = v.y;
      kfPositions[j++] = v.z;
    }
  }
  keyframesGeometry.setAttribute('position', new THREE.BufferAttribute(kfPositions, 3));
  keyframesGeometry.computeBoundingSphere();
  station.mapKeyframeCount = kfs.length;
  if (kfs.length > 0) view.up = upFromKeyframes(kfs);
  if (kfs.length > 0) view.firstForward = new THREE.Vector3(kfs[0].T_w_c[2], kfs[0].T_w_c[6], kfs[0].T_w_c[10]);

  // The map's trajectory replaces ours; poses streamed after it are appended by the states.
  if (Array.isArray(map.trajectory)) {
    trajectory.count = 0;
    trajectory.lastT = -Infinity;
    for (const row of map.trajectory) {
      if (Array.isArray(row) && row.length >= 4 && row.every(isNum)) appendTrajectory(row[0], row[1], row[2], row[3]);
    }
    const s = station.state;
    if (s && s.pose) appendPose(s);
    finishTrajectory();
  }

  station.mapVersion = isNum(map.version) ? map.version : station.mapVersion;
  $('scene-note').hidden = n > 0 || kfs.length > 0;
  if (!orbit.userMoved) fitView();
  requestRender();
}

function appendTrajectory(t, x, y, z) {
  if (t <= trajectory.lastT) return;
  if (3 * (trajectory.count + 1) > trajectory.data.length) {
    const bigger = new Float32Array(trajectory.data.length * 2);
    bigger.set(trajectory.data);
    trajectory.data = bigger;
    trajectoryGeometry.setAttribute('position', new THREE.BufferAttribute(trajectory.data, 3));
  }
  trajectory.data[3 * trajectory.count] = x;
  trajectory.data[3 * trajectory.count + 1] = y;
  trajectory.data[3 * trajectory.count + 2] = z;
  trajectory.count += 1;
  trajectory.lastT = t;
}

function finishTrajectory() {
  const attr = trajectoryGeometry.getAttribute('position');
  attr.needsUpdate = true;
  trajectoryGeometry.setDrawRange(0, trajectory.count);
  trajectoryGeometry.computeBoundingSphere();
  station.trajectoryLength = trajectory.count;
}

function appendPose(s) {
  const m = s.pose && s.pose.T_w_c;
  if (!Array.isArray(m) || m.length !== 16 || !m.every(isNum) || !isNum(s.t)) return;
  appendTrajectory(s.t, m[3], m[7], m[11]);
}

function updateSceneFromState(s) {
  // Drone at the current pose.
  const M = s.pose ? matrixFromRowMajor(s.pose.T_w_c) : null;
  if (M) {
    drone.matrix.copy(M);
    drone.matrixWorldNeedsUpdate = true;
    drone.visible = true;
    const before = trajectory.count;
    appendPose(s);
    if (trajectory.count !== before) finishTrajectory();
  } else {
    drone.visible = false;
  }
  station.dronePose = !!M;

  // Obstacles: boxes from box_min/box_max, red when warning, labelled with their distance.
  const list = Array.isArray(s.obstacles) ? s.obstacles : [];
  const units = shortUnits(unitsOf(s));
  let used = 0;
  for (const o of list) {
    if (!Array.isArray(o.box_min) || !Array.isArray(o.box_max)) continue;
    if (!o.box_min.every(isNum) || !o.box_max.every(isNum)) continue;
    const obj = obstacleObject(used);
    const lo = new THREE.Vector3(...o.box_min);
    const hi = new THREE.Vector3(...o.box_max);
    const size = hi.clone().sub(lo).max(new THREE.Vector3(1e-4, 1e-4, 1e-4));
    const mid = lo.clone().add(hi).multiplyScalar(0.5);
    for (const m of [obj.box, obj.fill]) {
      m.position.copy(mid);
      m.scale.copy(size);
      m.visible = true;
    }
    const colour = o.warning ? WARN_COLOUR : BOX_COLOUR;
    obj.box.material.color.set(colour);
    obj.fill.material.color.set(colour);
    obj.fill.material.opacity = o.warning ? 0.28 : 0.08;
    // Label anchor: the top of the box along "up".
    const half = size.clone().multiplyScalar(0.5);
    const lift = Math.abs(half.x * view.up.x) + Math.abs(half.y * view.up.y) + Math.abs(half.z * view.up.z);
    obj.anchor.copy(mid).addScaledVector(view.up, lift);
    obj.label.textContent = `#${o.id} ${fmt(o.distance_nearest)} ${units}${o.warning ? ` · TTC ${fmt(o.ttc, 1)} s` : ''}`;
    obj.label.className = o.warning ? 'scene-label warn' : 'scene-label';
    obj.active = true;
    used += 1;
  }
  for (let i = used; i < obstacleObjects.length; ++i) {
    const obj = obstacleObjects[i];
    obj.box.visible = false;
    obj.fill.visible = false;
    obj.active = false;
    obj.label.hidden = true;
  }
  station.obstacleBoxes = used;
  requestRender();
}

function obstacleObject(i) {
  while (obstacleObjects.length <= i) {
    const box = new THREE.LineSegments(unitBoxEdges, new THREE.LineBasicMaterial({ color: BOX_COLOUR }));
    const fill = new THREE.Mesh(unitBox, new THREE.MeshBasicMaterial({
      color: BOX_COLOUR, transparent: true, opacity: 0.1, depthWrite: false,
    }));
    view.scene.add(box, fill);
    const label = document.createElement('div');
    label.className = 'scene-label';
    label.hidden = true;
    $('scene-labels').appendChild(label);
    obstacleObjects.push({ box, fill, label, anchor: new THREE.Vector3(), active: false });
  }
  return obstacleObjects[i];
}

function updateLabels() {
  const canvas = view.renderer.domElement;
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  const p = new THREE.Vector3();
  for (const obj of obstacleObjects) {
    if (!obj.active) continue;
    p.copy(obj.anchor).project(view.camera);
    const visible = p.z > -1 && p.z < 1 && Math.abs(p.x) < 1.2 && Math.abs(p.y) < 1.2;
    obj.label.hidden = !visible;
    if (visible) {
      obj.label.style.left = `${((p.x + 1) / 2) * w}px`;
      obj.label.style.top = `${((1 - p.y) / 2) * h}px`;
    }
  }
}

// Count of pixels that differ from the background in a fresh render (for the browser test).
function countScenePixels() {
  if (!view.renderer) return 0;
  view.renderer.render(view.scene, view.camera);
  const src = view.renderer.domElement;
  const c = document.createElement('canvas');
  c.width = src.width;
  c.height = src.height;
  const ctx = c.getContext('2d', { willReadFrequently: true });
  ctx.drawImage(src, 0, 0);
  const data = ctx.getImageData(0, 0, c.width, c.height).data;
  const bg = new THREE.Color(SCENE_BACKGROUND);
  const br = Math.round(bg.r * 255);
  const bgG = Math.round(bg.g * 255);
  const bb = Math.round(bg.b * 255);
  let count = 0;
  for (let i = 0; i < data.length; i += 4) {
    if (Math.abs(data[i] - br) + Math.abs(data[i + 1] - bgG) + Math.abs(data[i + 2] - bb) > 30) count += 1;
  }
  return count;
}

// ---------------------------------------------------------------------------------------------
// Orbit-style mouse control (hand-written): orbit around a target with "up" = view.up.

function orbitFrame() {
  // Rotation that takes the local +Y (spherical coordinates' pole) onto the world up.
  return new THREE.Quaternion().setFromUnitVectors(new THREE.Vector3(0, 1, 0), view.up);
}

function applyOrbit() {
  orbit.phi = Math.min(Math.PI - 0.05, Math.max(0.05, orbit.phi));
  orbit.radius = Math.max(1e-3, orbit.radius);
  const offset = new THREE.Vector3().setFromSphericalCoords(orbit.radius, orbit.phi, orbit.theta);
  offset.applyQuaternion(orbitFrame());
  view.camera.position.copy(orbit.target).add(offset);
  view.camera.up.copy(view.up);
  view.camera.lookAt(orbit.target);
  view.camera.near = orbit.radius / 500;
  view.camera.far = orbit.radius * 200;
  view.camera.updateProjectionMatrix();
  requestRender();
}

function fitView() {
  if (!view.centre) return;
  orbit.target.copy(view.centre);
  orbit.radius = 3.0 * (view.extent || 1);
  // Look from behind and above the first keyframe's viewing direction.
  const q = orbitFrame().invert();
  const f = (view.firstForward || new THREE.Vector3(0, 0, 1)).clone().applyQuaternion(q);
  orbit.theta = Math.atan2(-f.x, -f.z);
  orbit.phi = THREE.MathUtils.degToRad(55);
  applyOrbit();
}

function initOrbit(el) {
  let drag = null;
  el.addEventListener('contextmenu', (ev) => ev.preventDefault());
  el.addEventListener('pointerdown', (ev) => {
    drag = { x: ev.clientX, y: ev.clientY, pan: ev.button === 2 || ev.button === 1 || ev.shiftKey };
    el.setPointerCapture(ev.pointerId);
  });
  el.addEventListener('pointermove', (ev) => {
    if (!drag) return;
    const dx = ev.clientX - drag.x;
    const dy = ev.clientY - drag.y;
    drag.x = ev.clientX;
    drag.y = ev.clientY;
    if (dx === 0 && dy === 0) return;
    orbit.userMoved = true;
    const h = el.clientHeight || 1;
    if (drag.pan) {
      // Move the target in the view plane, one radius per viewport height (about).
      const k = (orbit.radius * 2 * Math.tan(THREE.MathUtils.degToRad(view.camera.fov / 2))) / h;
      const right = new THREE.Vector3().setFromMatrixColumn(view.camera.matrix, 0);
      const upv = new THREE.Vector3().setFromMatrixColumn(view.camera.matrix, 1);
      orbit.target.addScaledVector(right, -dx * k).addScaledVector(upv, dy * k);
    } else {
      orbit.theta -= (2 * Math.PI * dx) / h;
      orbit.phi -= (Math.PI * dy) / h;
    }
    applyOrbit();
  });
  const end = (ev) => {
    drag = null;
    if (el.hasPointerCapture(ev.pointerId)) el.releasePointerCapture(ev.pointerId);
  };
  el.addEventListener('pointerup', end);
  el.addEventListener('pointercancel', end);
  el.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    orbit.userMoved = true;
    orbit.radius *= Math.exp(ev.deltaY * 0.0015);
    applyOrbit();
  }, { passive: false });
  el.addEventListener('dblclick', () => {
    orbit.userMoved = false;
    fitView();
  });
}

// ---------------------------------------------------------------------------------------------
// Map fetching

const mapReq = { inFlight: false, timer: null, lastStart: -Infinity, notBefore: 0, loadedVersion: null };

function scheduleMap() {
  const s = station.state;
  if (!s || !isNum(s.map_version) || !station.connected) return;
  if (s.map_version === mapReq.loadedVersion || mapReq.inFlight || mapReq.timer) return;
  const now = performance.now();
  const wait = Math.max(0, mapReq.lastStart + MAP_MIN_INTERVAL_MS - now, mapReq.notBefore - now);
  mapReq.timer = setTimeout(loadMap, wait);
}

async function loadMap() {
  mapReq.timer = null;
  const wanted = station.state ? station.state.map_version : null;
  mapReq.inFlight = true;
  mapReq.lastStart = performance.now();
  try {
    const res = await fetch('api/map', { cache: 'no-store' });
    if (res.ok) {
      const map = await res.json();
      station.mapFetches += 1;
      applyMap(map);
      mapReq.loadedVersion = isNum(map.version) ? map.version : wanted;
    } else {
      mapReq.notBefore = performance.now() + MAP_RETRY_MS;
    }
  } catch {
    mapReq.notBefore = performance.now() + MAP_RETRY_MS;
  } finally {
    mapReq.inFlight = false;
    scheduleMap();
  }
}

// ---------------------------------------------------------------------------------------------

function main() {
  initControls();
  initPlot();
  initScene();
  updateLevels({});
  updateObstacleTable({});
  drawCamera();
  setConnection('connecting');
  connect();
}

main();
