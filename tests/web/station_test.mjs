#!/usr/bin/env node
// Real-browser test of the ground station (issue 7): `aeroptam run SEQ --serve` on a short
// simulated approach flight, driven by Debian's chromium through playwright-core.
//
// Usage: node station_test.mjs --aeroptam BIN --seq SEQ_DIR --out OUT_DIR --artifacts DIR
//
// Checks (each one reported on its own line, a summary line at the end):
//   - the page loads and connects, with no console error, no page error, no failed request;
//   - pause holds the frame, step advances exactly one frame, resume runs again (the buttons);
//   - map points appear: the `map-points` number and the three.js scene (window.__station),
//     keyframes and a trajectory, and the rendered 3D view is not blank;
//   - the camera image and the tracked points are drawn;
//   - the warning banner becomes active with an obstacle distance and TTC while the drone
//     approaches (screenshot), is full-width and red, and clears afterwards;
//   - speed "max" runs the input to its end; the page shows the input finished (screenshot);
//   - path traversal (raw requests, not normalised by a client) is refused, no file leaks;
//   - a malformed or unknown control request gets 400;
//   - SIGTERM: aeroptam exits 0 within 10 s with the page still connected, the page says
//     "disconnected", and OUT_DIR holds report.html and trajectory.txt.
// Exit: 0 all passed, 1 a check failed, 77 skipped (no /usr/bin/chromium).

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { parseArgs } from 'node:util';

const CHROMIUM = '/usr/bin/chromium';
const SKIP = 77;
const GLOBAL_TIMEOUT_MS = 150_000;
const APPROACH_START_S = 4.0;  // the approach-chairs flight leaves its hover at t = 4 s
const CLEAR_HOLD_MS = 1000;    // the banner must stay off this long to count as cleared

// ---------------------------------------------------------------------------------------------
// Arguments

let opts;
try {
  opts = parseArgs({
    options: {
      aeroptam: { type: 'string' },
      seq: { type: 'string' },
      out: { type: 'string' },
      artifacts: { type: 'string' },
    },
  }).values;
} catch (e) {
  console.error(`station_test: ${e.message}`);
  process.exit(2);
}
for (const k of ['aeroptam', 'seq', 'out', 'artifacts']) {
  if (!opts[k]) {
    console.error(`station_test: --${k} is required (usage: --aeroptam BIN --seq SEQ_DIR --out OUT_DIR --artifacts DIR)`);
    process.exit(2);
  }
}
if (!fs.existsSync(CHROMIUM)) {
  console.log(`SKIP: ${CHROMIUM} is missing (apt-get install chromium); the browser test needs it`);
  process.exit(SKIP);
}
const BIN = path.resolve(opts.aeroptam);
const SEQ = path.resolve(opts.seq);
const OUT = path.resolve(opts.out);
const ARTIFACTS = path.resolve(opts.artifacts);
fs.mkdirSync(ARTIFACTS, { recursive: true });
fs.mkdirSync(path.dirname(OUT), { recursive: true });

let chromium;
try {
  ({ chromium } = await import('playwright-core'));
} catch (e) {
  console.error(`station_test: playwright-core is not installed (run npm ci in tests/web): ${e.message}`);
  process.exit(1);
}

// ---------------------------------------------------------------------------------------------
// Results

const results = [];
const t0 = Date.now();
const elapsed = () => `${((Date.now() - t0) / 1000).toFixed(1)}s`;

function check(name, ok, detail = '') {
  results.push({ name, ok: !!ok, detail });
  console.log(`${ok ? 'PASS' : 'FAIL'} [${elapsed()}] ${name}${detail ? ` — ${detail}` : ''}`);
  return !!ok;
}

function log(msg) {
  console.log(`     [${elapsed()}] ${msg}`);
}

function summary() {
  const passed = results.filter((r) => r.ok).length;
  const failed = results.length - passed;
  if (failed) {
    console.log('failed checks:');
    for (const r of results.filter((x) => !x.ok)) console.log(`  - ${r.name}${r.detail ? `: ${r.detail}` : ''}`);
  }
  console.log(`station: ${passed} passed, ${failed} failed`);
  return failed;
}

// ---------------------------------------------------------------------------------------------
// Helpers

function freePort() {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.unref();
    srv.on('error', reject);
    srv.listen(0, '127.0.0.1', () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// One HTTP/1.1 request written as-is on a socket, so that nothing normalises the target.
function rawRequest(port, requestText, timeoutMs = 5000) {
  return new Promise((resolve) => {
    const chunks = [];
    const sock = net.connect(port, '127.0.0.1');
    const done = (error) => {
      sock.destroy();
      const text = Buffer.concat(chunks).toString('latin1');
      const m = /^HTTP\/1\.[01] (\d{3})/.exec(text);
      const sep = text.indexOf('\r\n\r\n');
      resolve({ status: m ? Number(m[1]) : null, body: sep >= 0 ? text.slice(sep + 4) : '', raw: text, error });
    };
    sock.setTimeout(timeoutMs, () => done('timeout'));
    sock.on('connect', () => sock.write(requestText));
    sock.on('data', (d) => chunks.push(d));
    sock.on('end', () => done(null));
    sock.on('error', (e) => done(e.message));
  });
}

function rawGet(port, target) {
  return rawRequest(port, `GET ${target} HTTP/1.1\r\nHost: 127.0.0.1:${port}\r\nConnection: close\r\n\r\n`);
}

async function getJson(base, p) {
  const res = await fetch(new URL(p, base), { signal: AbortSignal.timeout(3000) });
  const text = await res.text();
  let json = null;
  try {
    json = JSON.parse(text);
  } catch {
    json = null;
  }
  return { status: res.status, json, text };
}

// ---------------------------------------------------------------------------------------------
// The server

const port = await freePort();
const base = `http://127.0.0.1:${port}/`;
const serverLog = fs.createWriteStream(path.join(ARTIFACTS, 'aeroptam.log'));
// --pace: each frame waits for the mapper, so the map (and the warnings this test follows) is the
// one a machine fast enough for the input would build, whatever the load (sanitizer builds, other
// tests on the other core); without it a slow run's map can leave a warning up at the end.
// --paused: the flight starts when the page is ready (the Resume click below), not while a loaded
// machine still starts the browser.
const args = ['run', SEQ, '--out', OUT, '--serve', `127.0.0.1:${port}`, '--speed', '1', '--pace', '--paused'];
log(`starting ${BIN} ${args.join(' ')}`);
const server = spawn(BIN, args, { stdio: ['ignore', 'pipe', 'pipe'] });
let serverExit = null;  // {code, signal}
const serverExited = new Promise((resolve) => {
  server.on('exit', (code, signal) => {
    serverExit = { code, signal, at: Date.now() };
    resolve(serverExit);
  });
  server.on('error', (e) => {
    serverExit = { code: null, signal: null, error: e.message, at: Date.now() };
    resolve(serverExit);
  });
});
let serverTail = '';
for (const stream of [server.stdout, server.stderr]) {
  stream.on('data', (d) => {
    serverLog.write(d);
    serverTail = (serverTail + d.toString()).slice(-3000);
  });
}

let browser = null;
const globalTimer = setTimeout(async () => {
  check('the whole test finishes in time', false, `still running after ${GLOBAL_TIMEOUT_MS / 1000} s`);
  await finish();
}, GLOBAL_TIMEOUT_MS);

let finishing = false;
async function finish() {
  if (finishing) return;
  finishing = true;
  clearTimeout(globalTimer);
  if (browser) await browser.close().catch(() => {});
  if (!serverExit) {
    server.kill('SIGKILL');
    await serverExited;
  }
  serverLog.end();
  const failed = summary();
  if (failed) console.log(`server log: ${path.join(ARTIFACTS, 'aeroptam.log')}; artifacts in ${ARTIFACTS}`);
  process.exit(failed ? 1 : 0);
}

function serverDied() {
  if (!serverExit) return false;
  check('aeroptam keeps serving until it is stopped', false,
    `exited early (code ${serverExit.code}, signal ${serverExit.signal}${serverExit.error ? `, ${serverExit.error}` : ''}); log tail:\n${serverTail}`);
  return true;
}

async function waitForServer(timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    if (serverExit) return null;
    try {
      const r = await getJson(base, 'api/state');
      if (r.status === 200 && r.json) return r.json;
    } catch {
      // not listening yet
    }
    await sleep(100);
  }
  return null;
}

// ---------------------------------------------------------------------------------------------
// The browser

const consoleErrors = [];
const consoleWarnings = [];
const badResponses = [];
let collecting = true;  // page errors count until aeroptam is asked to stop

// chromium's software GL (no GPU here) reports its own read-backs; not the page's doing.
const isDriverNoise = (text) => /GL Driver Message|GPU stall due to ReadPixels/.test(text);

async function openPage() {
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  const context = await browser.newContext({ viewport: { width: 1400, height: 1000 } });
  const page = await context.newPage();
  page.on('console', (msg) => {
    if (!collecting) return;
    const text = msg.text();
    if (msg.type() === 'error') consoleErrors.push(text);
    else if (msg.type() === 'warning' && !isDriverNoise(text)) consoleWarnings.push(text);
  });
  page.on('pageerror', (err) => {
    if (collecting) consoleErrors.push(`pageerror: ${err.message}`);
  });
  page.on('response', (res) => {
    if (collecting && res.status() >= 400) badResponses.push(`${res.status()} ${res.url()}`);
  });
  page.on('requestfailed', (req) => {
    // api/events is an open stream: it is "aborted" when the page goes away.
    if (collecting && !req.url().includes('/api/events')) badResponses.push(`failed ${req.url()}: ${req.failure()?.errorText}`);
  });
  return page;
}

const snapshot = (page) => page.evaluate(() => {
  const st = window.__station || {};
  const s = st.state || {};
  const $ = (id) => document.getElementById(id);
  return {
    connection: $('connection')?.dataset.state,
    frame: s.frame, t: s.t, status: s.status, paused: s.paused, finished: s.finished, live: s.live,
    mapPointsText: $('map-points')?.textContent,
    mapPointCount: st.mapPointCount, keyframes: st.mapKeyframeCount, trajectory: st.trajectoryLength,
    images: st.frameImagesLoaded, cameraPoints: st.cameraPointsDrawn, boxes: st.obstacleBoxes,
    banner: $('warning-banner')?.dataset.active, bannerText: $('warning-banner')?.textContent,
    warnings: Array.isArray(s.warnings) ? s.warnings.length : null,
    obstacles: Array.isArray(s.obstacles) ? s.obstacles.length : null,
  };
});

// The first truthy value fn returns in the page (polled every 100 ms), or null after timeoutMs.
async function waitForValue(page, fn, arg, timeoutMs) {
  try {
    const handle = await page.waitForFunction(fn, arg, { timeout: timeoutMs, polling: 100 });
    return await handle.jsonValue();
  } catch {
    return null;
  }
}

async function waitUntil(page, fn, arg, timeoutMs) {
  return (await waitForValue(page, fn, arg, timeoutMs)) !== null;
}

const frameNow = (page) => page.evaluate(() => window.__station?.state?.frame ?? null);

// ---------------------------------------------------------------------------------------------

async function main() {
  const first = await waitForServer(20_000);
  if (!check('GET /api/state answers after start', first !== null,
    first === null ? (serverExit ? 'aeroptam exited' : 'no answer in 20 s') : `frame ${first.frame}, status ${first.status}`)) {
    serverDied();
    return;
  }
  check('/api/state has the protocol fields',
    ['seq', 'frame', 'status', 'finished', 'live', 'paused', 'speed', 'obstacles', 'warnings', 'map_version']
      .every((k) => k in first),
    `keys: ${Object.keys(first).join(',')}`);

  const page = await openPage();
  await browserChecks(page);
  if (serverDied()) return;
  await httpChecks();

  // No console errors, page errors or failed requests in normal operation.
  check('no console errors or page errors', consoleErrors.length === 0, consoleErrors.slice(0, 10).join(' | '));
  check('no console warnings from the page', consoleWarnings.length === 0, consoleWarnings.slice(0, 10).join(' | '));
  check('no failed requests from the page', badResponses.length === 0, badResponses.slice(0, 10).join(' | '));
  await shutdownChecks(page);
}

// The page in the browser; returns early when a basic step fails (the rest would only time out).
async function browserChecks(page) {
  const resp = await page.goto(base, { waitUntil: 'load', timeout: 15_000 });
  check('GET / serves the page', resp && resp.status() === 200, `status ${resp && resp.status()}`);
  check('page title', /AeroPTAM/.test(await page.title()), await page.title());
  const connected = await waitUntil(page, () => document.getElementById('connection')?.dataset.state === 'connected'
    && window.__station?.statesReceived > 0, null, 10_000);
  if (!check('page connects to /api/events and receives states', connected, JSON.stringify(await snapshot(page)))) return;
  const libs = await page.evaluate(() => ({ uplot: typeof window.uPlot, webgl: window.__station?.webgl }));
  check('vendor libraries load (three.js renders with WebGL, uPlot)', libs.webgl === true && libs.uplot === 'function', JSON.stringify(libs));
  if (serverDied()) return;

  // --paused: nothing is processed before the page resumes.
  const held0 = await page.evaluate(() => ({ paused: window.__station?.state?.paused, frame: window.__station?.state?.frame }));
  await sleep(500);
  const held1 = await frameNow(page);
  check('--paused: the run holds before the first frame', held0.paused === true && held0.frame === -1 && held1 === -1,
    `${JSON.stringify(held0)}, then frame ${held1}`);
  await page.click('#pause');  // labelled Resume while paused

  // Pause / step / resume through the page's buttons.
  const running = await waitUntil(page, (f) => (window.__station?.state?.frame ?? -1) > f, (await frameNow(page)) ?? -1, 10_000);
  if (!check('frames advance', running, JSON.stringify(await snapshot(page)))) return;
  const pauseEnabled = await page.isEnabled('#pause');
  check('pause button enabled for recorded input', pauseEnabled);
  if (running && pauseEnabled) {
    await page.click('#pause');
    const paused = await waitUntil(page, () => window.__station?.state?.paused === true, null, 5000);
    check('pause: the state says paused', paused);
    await sleep(600);  // a frame in flight when the pause arrived may still land
    const f0 = await frameNow(page);
    await sleep(700);
    const f1 = await frameNow(page);
    check('pause: the frame holds', paused && f0 !== null && f0 === f1, `frame ${f0} then ${f1}`);
    const stepEnabled = await page.isEnabled('#step');
    check('step button enabled while paused', stepEnabled);
    if (stepEnabled) {
      await page.click('#step');
      const stepped = await waitUntil(page, (f) => (window.__station?.state?.frame ?? f) !== f, f0, 5000);
      await sleep(500);
      const f2 = await frameNow(page);
      const recent = await page.evaluate(() => JSON.stringify(window.__station.recent.slice(-12)));
      check('step: exactly one frame', stepped && f2 === f0 + 1, `frame ${f0} -> ${f2}; last states [seq, frame, paused]: ${recent}`);
    }
    await page.click('#pause');  // now labelled Resume
    const resumed = await waitUntil(page, () => window.__station?.state?.paused === false, null, 5000);
    const f3 = await frameNow(page);
    const moving = resumed && await waitUntil(page, (f) => (window.__station?.state?.frame ?? -1) > f, f3 ?? -1, 5000);
    check('resume: frames advance again', moving, `paused=${!resumed}`);
  }

  // Map points in the page and in the three.js scene.
  const mapShown = await waitUntil(page, () => {
    const n = Number(document.getElementById('map-points')?.textContent);
    return n > 0 && window.__station?.mapPointCount > 0;
  }, null, 30_000);
  let snap = await snapshot(page);
  if (!check('map points appear (map-points number and three.js points)', mapShown,
    `map-points "${snap.mapPointsText}", scene points ${snap.mapPointCount}`)) return;
  {
    const more = await waitUntil(page, () => window.__station.mapKeyframeCount >= 2 && window.__station.trajectoryLength >= 2, null, 10_000);
    snap = await snapshot(page);
    check('keyframes and the trajectory are in the 3D view', more, `keyframes ${snap.keyframes}, trajectory ${snap.trajectory}`);
    const pixels = await page.evaluate(() => window.__station.countScenePixels());
    check('the 3D view draws something', pixels > 200, `${pixels} non-background pixels`);
  }
  const cameraShown = await waitUntil(page, () => window.__station.frameImagesLoaded > 0 && window.__station.cameraPointsDrawn > 0, null, 10_000);
  snap = await snapshot(page);
  check('camera image and tracked points are drawn', cameraShown, `images ${snap.images}, points ${snap.cameraPoints}`);
  if (serverDied()) return;

  // The warning banner while the drone approaches the chairs, then clears.
  // The approach starts at t = 4 s of the flight (run_station_test.sh renders it); a banner before
  // that (just after map initialisation, hovering) is not the one this check is about.
  // The banner is read in the same evaluation that sees it active: a warning may last less than a
  // second (the approach's warnings come and go as the obstacle's cluster changes), and a later
  // evaluation can find it cleared.
  const banner = await waitForValue(page, (tMin) => {
    const el = document.getElementById('warning-banner');
    if (el?.dataset.active !== 'true' || (window.__station?.state?.t ?? 0) < tMin) return false;
    const r = el.getBoundingClientRect();
    const cs = getComputedStyle(el);
    return {
      text: el.textContent, width: r.width, height: r.height, vw: window.innerWidth,
      bg: cs.backgroundColor, fontSize: parseFloat(cs.fontSize), hidden: el.hidden,
      ended: el.dataset.ended === 'true',
      warnRows: document.querySelectorAll(el.dataset.ended === 'true' ? '#obstacles tbody tr.warn-ended'
        : '#obstacles tbody tr.warn').length,
      recent: window.__station?.state?.recent_warnings ?? null,
    };
  }, APPROACH_START_S, 40_000);
  const warned = banner !== null;
  snap = await snapshot(page);
  check('warning banner becomes active during the approach', warned, JSON.stringify(snap));
  if (warned) {
    await page.screenshot({ path: path.join(ARTIFACTS, 'station_warning.png'), fullPage: true });
    log(`screenshot ${path.join(ARTIFACTS, 'station_warning.png')}`);
    check('banner text names the obstacle, its distance and TTC',
      /OBSTACLE \d+: \d+\.\d+ (map units|m), TTC (\d+\.\d|–) s/.test(banner.text), JSON.stringify(banner.text));
    const rgb = (/rgba?\((\d+), (\d+), (\d+)/.exec(banner.bg) || []).slice(1).map(Number);
    check('banner cannot be missed (visible, full width, red, large text)',
      !banner.hidden && banner.width >= 0.95 * banner.vw && banner.height >= 40 && banner.fontSize >= 24
        && rgb.length === 3 && rgb[0] > 180 && rgb[1] < 90 && rgb[2] < 110,
      `width ${banner.width}/${banner.vw}, height ${banner.height}, font ${banner.fontSize}px, bg ${banner.bg}`);
    // A loaded page may see the warning only after it ended: the station holds it for
    // warning_hold_s of input time in recent_warnings and the banner says it ended.
    log(`banner seen ${banner.ended ? 'after the warning ended' : 'while the warning was active'}: ${banner.text}`);
    check('banner names an ended warning as ended', !banner.ended || /ended \d+\.\d s ago/.test(banner.text),
      JSON.stringify(banner.text));
    check('state lists the warning in recent_warnings',
      Array.isArray(banner.recent) && banner.recent.some((w) => isFinite(w.t_start)
        && (banner.ended ? w.active === false && w.t_end >= w.t_start : w.active === true)),
      JSON.stringify(banner.recent));
    check('obstacle list highlights the warned obstacle', banner.warnRows > 0 || (banner.ended
      && banner.recent.some((w) => w.reason === 'lost')), `${banner.warnRows} rows`);
    // Once the last warning of the approach ended, the banner holds it as ended (the station's
    // warning_hold_s, 2 s of input time) before it clears.
    const endedText = banner.ended ? banner.text
      : await waitForValue(page, () => window.__station.endedBanner, null, 30_000);
    check('banner holds the ended warning, marked as ended, before it clears',
      endedText !== null && /OBSTACLE \d+: .* ended \d+\.\d s ago( \([a-z ]+\))?, closest \d+\.\d+ (map units|m)/.test(endedText),
      JSON.stringify(endedText));
    // Cleared means off for CLEAR_HOLD_MS in a row, not a one-state flicker. The banner's hidden
    // flag is read in the same evaluation: a later warning (another obstacle) may show it again
    // before a second evaluation runs.
    const cleared = await waitUntil(page, (hold) => {
      const el = document.getElementById('warning-banner');
      const off = el?.dataset.active === 'false' && performance.now() - window.__station.bannerChangedAt >= hold;
      if (off) window.__clearedBannerHidden = el.hidden;
      return off;
    }, CLEAR_HOLD_MS, 30_000);
    snap = await snapshot(page);
    check('warning banner clears after the approach', cleared,
      `${cleared ? `off since t ${snap.t} s or earlier, tracking ${snap.status}; ` : ''}${JSON.stringify(snap)}`);
    if (cleared) {
      const hidden = await page.evaluate(() => window.__clearedBannerHidden === true);
      check('cleared banner is hidden', hidden);
    }
  }
  if (serverDied()) return;

  // Speed "max": the input runs to its end; the final state stays served.
  if (await page.isEnabled('#speed')) {
    await page.selectOption('#speed', '0');
    const fast = await waitUntil(page, () => window.__station?.state?.speed === 0, null, 5000);
    check('speed control: max speed', fast, `speed ${await page.evaluate(() => window.__station?.state?.speed)}`);
  }
  const finished = await waitUntil(page, () => window.__station?.state?.finished === true
    && document.getElementById('finished')?.dataset.finished === 'true', null, 60_000);
  snap = await snapshot(page);
  check('page shows the input finished', finished, JSON.stringify(snap));
  if (finished) {
    const disabled = await page.evaluate(() => ['pause', 'step', 'speed'].every((id) => document.getElementById(id).disabled));
    check('controls are disabled once the input finished', disabled);
    const after = await getJson(base, 'api/state');
    check('the final state is still served', after.status === 200 && after.json && after.json.finished === true, `status ${after.status}`);
    const map = await getJson(base, 'api/map');
    check('/api/map serves the final map', map.status === 200 && map.json && Array.isArray(map.json.points) && map.json.points.length > 0,
      `status ${map.status}, points ${map.json && Array.isArray(map.json.points) ? map.json.points.length : 'none'}`);
  }
  await page.screenshot({ path: path.join(ARTIFACTS, 'station_final.png'), fullPage: true });
  log(`screenshot ${path.join(ARTIFACTS, 'station_final.png')}`);
}

// Requests the page never makes.
async function httpChecks() {
  const traversal = [
    '/../CMakeLists.txt',
    '/%2e%2e/%2e%2e/etc/passwd',
    '/vendor/../../../etc/passwd',
    '/..%2f..%2f..%2fetc%2fpasswd',
    '/vendor/%2e%2e%2f%2e%2e%2f%2e%2e%2fetc%2fpasswd',
    '/..\\..\\..\\etc\\passwd',
    '//etc/passwd',
  ];
  for (const target of traversal) {
    const r = await rawGet(port, target);
    const leaked = /root:|cmake_minimum_required/.test(r.body);
    check(`path traversal refused: GET ${target}`, (r.status === 400 || r.status === 404) && !leaked,
      `status ${r.status}${r.error ? `, ${r.error}` : ''}${leaked ? ', body leaks a file' : ''}`);
  }
  const ok = await rawGet(port, '/index.html');
  check('a plain file is still served (GET /index.html)', ok.status === 200 && /<html/i.test(ok.body), `status ${ok.status}`);

  const control = async (body, type = 'application/json') => {
    const res = await fetch(new URL('api/control', base), {
      method: 'POST', headers: { 'Content-Type': type }, body, signal: AbortSignal.timeout(3000),
    });
    const text = await res.text();
    let json = null;
    try {
      json = JSON.parse(text);
    } catch {
      json = null;
    }
    return { status: res.status, json, text };
  };
  for (const [what, body] of [['malformed JSON', '{"action": "pause"'], ['not an object', '[1,2'], ['unknown action', '{"action":"explode"}'],
    ['speed without a value', '{"action":"speed"}'], ['negative speed', '{"action":"speed","value":-1}']]) {
    const r = await control(body);
    check(`POST /api/control with ${what} gets 400`, r.status === 400 && r.json && typeof r.json.error === 'string',
      `status ${r.status}, body ${r.text.slice(0, 120)}`);
  }
}

// SIGTERM with the page still connected: a clean exit, the outputs, "disconnected".
async function shutdownChecks(page) {
  collecting = false;
  server.kill('SIGTERM');
  const stoppedAt = Date.now();
  const exit = await Promise.race([serverExited, sleep(10_000).then(() => null)]);
  check('SIGTERM: aeroptam exits with 0 within 10 s', exit && exit.code === 0,
    exit ? `code ${exit.code}, signal ${exit.signal}, after ${((exit.at - stoppedAt) / 1000).toFixed(1)} s` : 'still running after 10 s');
  const gone = await waitUntil(page, () => document.getElementById('connection')?.dataset.state === 'disconnected'
    && /disconnected/.test(document.getElementById('connection').textContent), null, 5000);
  check('page shows "disconnected" when the server goes away', gone);
  for (const f of ['report.html', 'trajectory.txt']) {
    const p = path.join(OUT, f);
    const size = fs.existsSync(p) ? fs.statSync(p).size : -1;
    check(`${f} written`, size > 0, size < 0 ? `${p} missing` : `${size} bytes`);
  }
}

try {
  await main();
} catch (e) {
  check('test ran without an exception', false, e && e.stack ? e.stack : String(e));
}
await finish();
