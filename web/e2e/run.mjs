// End-to-end run of bomi studio in headless Chromium (Debian's, driven by
// playwright-core; no browser is downloaded).
//
//   node web/e2e/run.mjs URL OUT_DIR
//
// Opens the console, starts a session with the synthetic participant, runs an
// accelerated imitation, fits, runs a BoMI trial and a gamepad (remote) trial with a
// simulated gamepad, checks that metrics appear, fills the NASA-TLX form (with the
// pairwise comparisons) and the preference, checks that the participant page can
// neither arm nor answer, screenshots every page into OUT_DIR, and prints one line
// `E2E-RESULT {json}` with the measured state rate, delay and the participant page's
// frame rate. Exits non-zero on any failure.
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { launch } from './browser.mjs';

const [url, outDir] = process.argv.slice(2);
if (!url || !outDir) {
  console.error('usage: node web/e2e/run.mjs URL OUT_DIR');
  process.exit(2);
}
mkdirSync(outDir, { recursive: true });
const log = (...a) => console.log('[e2e]', ...a);

// A gamepad for the remote condition: navigator.getGamepads() returns one pad whose
// axes the test sets through window.__fakeAxes.
const fakeGamepad = () => {
  window.__fakeAxes = [0, 0, 0, 0];
  const buttons = Array.from({ length: 17 }, () => ({ pressed: false, touched: false, value: 0 }));
  navigator.getGamepads = () => [{ id: 'bomi e2e pad', connected: true, axes: window.__fakeAxes, buttons, index: 0, mapping: 'standard', timestamp: performance.now() }];
};

async function measure(page, seconds) {
  return page.evaluate(async (s) => {
    const st = window.__bomiStats;
    const n0 = st.states;
    const l0 = st.latencies.length;
    const f0 = st.frames || 0;
    const t0 = performance.now();
    await new Promise((r) => setTimeout(r, s * 1000));
    const dt = (performance.now() - t0) / 1000;
    const lat = st.latencies.slice(-(st.states - n0)).sort((a, b) => a - b);
    const pick = (q) => lat[Math.min(lat.length - 1, Math.floor(q * lat.length))];
    return {
      rate_hz: (st.states - n0) / dt,
      latency_ms_mean: lat.reduce((a, b) => a + b, 0) / Math.max(1, lat.length),
      latency_ms_p50: pick(0.5),
      latency_ms_p95: pick(0.95),
      latency_ms_max: lat[lat.length - 1],
      fps: ((st.frames || 0) - f0) / dt,
      pixel_ratio: st.pixelRatio ?? null,
      samples: lat.length,
      _unused: l0,
    };
  }, seconds);
}

async function waitForLog(page, text, timeout) {
  await page.waitForFunction((t) => document.getElementById('log').textContent.includes(t), text, { timeout });
}

let chromium;
let browser;
let consolePage;
let failed = false;
try {
  chromium = await launch();
  browser = chromium.context;
  await browser.addInitScript(fakeGamepad);
  consolePage = browser.pages()[0] || (await browser.newPage());
  consolePage.on('pageerror', (e) => { log('console page error:', e.message); failed = true; });
  await consolePage.goto(url);
  await consolePage.waitForFunction(() => document.getElementById('conn').textContent === 'connected', null, { timeout: 15000 });
  await consolePage.screenshot({ path: join(outDir, 'console-start.png'), fullPage: true });

  // 1. Session.
  await consolePage.fill('#participant', '1');
  await consolePage.selectOption('#robot', 'quadrotor');
  await consolePage.fill('#source', 'synthetic://1');
  await consolePage.click('#setup-btn');
  await consolePage.waitForFunction(() => document.getElementById('session-info').textContent.includes('sub-01'), null, { timeout: 10000 });
  log('session started');

  // The participant display, in a second tab.
  const participantUrl = new URL(url);
  participantUrl.pathname = '/participant';
  const participant = await browser.newPage();
  participant.on('pageerror', (e) => { log('participant page error:', e.message); failed = true; });
  await participant.setViewportSize({ width: 1280, height: 720 });
  await participant.goto(participantUrl.href);

  // 2. Accelerated imitation.
  await consolePage.fill('#im-speed', '12');
  await consolePage.click('#imitate-btn');
  await consolePage.waitForFunction(() => document.getElementById('im-phase').textContent.includes('frames'), null, { timeout: 10000 });
  const during = await measure(consolePage, 3);
  log('console during imitation:', JSON.stringify(during));
  await consolePage.screenshot({ path: join(outDir, 'console-imitation.png'), fullPage: true });
  await participant.bringToFront();
  await participant.waitForTimeout(1500);
  await participant.screenshot({ path: join(outDir, 'participant-imitation.png') });
  await consolePage.bringToFront();
  await waitForLog(consolePage, 'imitation recorded', 120000);
  log('imitation recorded');

  // 3. Fit and review.
  await consolePage.click('#fit-btn');
  await consolePage.waitForSelector('#r2-table', { timeout: 180000 });
  const methods = await consolePage.$$eval('#r2-table tbody tr', (rows) => rows.length);
  if (methods < 7) throw new Error(`the R² table lists ${methods} methods, expected 7`);
  const bars = await consolePage.$$eval('.bars .bar', (b) => b.length);
  if (bars === 0) throw new Error('no synergy bars');
  await consolePage.screenshot({ path: join(outDir, 'console-review.png'), fullPage: true });
  log(`review: ${methods} methods, ${bars} bars`);

  // 4. A BoMI trial (the virtual participant flies the gates, time-lapsed).
  await consolePage.selectOption('#condition', 'bomi');
  await consolePage.fill('#trial-speed', '3');
  await consolePage.click('#trial-btn');
  await consolePage.waitForFunction(() => /t = /.test(document.getElementById('metrics').textContent), null, { timeout: 15000 });
  await participant.bringToFront();
  await participant.waitForTimeout(6000); // past the third-person introduction
  const render = await measure(participant, 4);
  log('participant during trial:', JSON.stringify(render));
  await participant.screenshot({ path: join(outDir, 'participant-trial.png') });
  await consolePage.bringToFront();
  await consolePage.screenshot({ path: join(outDir, 'console-trial.png'), fullPage: true });
  await consolePage.waitForFunction(() => document.querySelectorAll('#trial-table tbody tr').length >= 1, null, { timeout: 120000 });
  const metrics = await consolePage.textContent('#metrics');
  if (!/\d+\/\d+/.test(metrics)) throw new Error(`no live metrics shown: ${metrics}`);
  log('BoMI trial saved:', (await consolePage.textContent('#trial-table tbody tr')).trim());

  // 5. A gamepad (remote) trial, stopped by the operator.
  await consolePage.evaluate(() => { window.__fakeAxes[3] = -0.8; });
  await consolePage.selectOption('#condition', 'gamepad');
  await consolePage.fill('#trial-speed', '1');
  await consolePage.click('#trial-btn');
  await consolePage.waitForFunction(() => /remote/.test(document.getElementById('metrics').textContent), null, { timeout: 15000 });
  await consolePage.waitForTimeout(2000);
  const moved = await consolePage.evaluate(() => document.getElementById('shaper').textContent);
  log('gamepad trial shaper state:', moved);
  await consolePage.click('#trial-stop-btn');
  await consolePage.waitForFunction(() => document.querySelectorAll('#trial-table tbody tr').length >= 2, null, { timeout: 15000 });
  await consolePage.screenshot({ path: join(outDir, 'console-trials.png'), fullPage: true });

  // 6. Questionnaires: a NASA-TLX about the BoMI condition, with the 15 pairwise
  // comparisons (the first subscale of each pair wins: weights 5,4,3,2,1,0), then the
  // preference. The server scores it: raw 39.2, weighted 42.0.
  await consolePage.selectOption('#tlx-condition', 'synergy-reduced');
  const ratings = { mental: 60, physical: 20, temporal: 45, performance: 30, effort: 55, frustration: 25 };
  for (const [name, value] of Object.entries(ratings)) await consolePage.fill(`#tlx-${name}`, String(value));
  await consolePage.check('#tlx-weighted');
  const pairs = await consolePage.$$eval('#tlx-pairs > div', (d) => d.length);
  if (pairs !== 15) throw new Error(`the form has ${pairs} pairwise comparisons, expected 15`);
  for (let k = 0; k < pairs; k++) await consolePage.locator(`input[name=pair-${k}]`).first().check();
  await consolePage.click('#tlx-btn');
  await consolePage.waitForFunction(() => document.querySelectorAll('#q-table tbody tr').length >= 1, null, { timeout: 10000 });
  const tlxRow = (await consolePage.textContent('#q-table tbody tr')).trim();
  if (!/39\.2/.test(tlxRow) || !/42\.0/.test(tlxRow)) throw new Error(`unexpected NASA-TLX scores: ${tlxRow}`);
  await consolePage.selectOption('#pref-condition', 'synergy-reduced');
  await consolePage.click('#pref-btn');
  await consolePage.waitForFunction(() => document.querySelectorAll('#q-table tbody tr').length >= 2, null, { timeout: 10000 });
  await consolePage.screenshot({ path: join(outDir, 'console-questionnaires.png'), fullPage: true });
  log('questionnaires stored:', tlxRow);

  // 7. The participant page can neither arm nor answer a questionnaire.
  const refused = await participant.evaluate(() => new Promise((resolve) => {
    const ws = new WebSocket(`ws://${location.host}/ws?role=participant`);
    ws.onmessage = (ev) => {
      const m = JSON.parse(ev.data);
      if (m.type === 'session') ws.send(JSON.stringify({ action: 'arm' }));
      if (m.type === 'error' || m.type === 'ok') resolve(m);
    };
  }));
  if (refused.type !== 'error') throw new Error(`the participant page could arm: ${JSON.stringify(refused)}`);
  log('participant arm refused:', refused.message);
  const tlxRefused = await participant.evaluate(() => new Promise((resolve) => {
    const ws = new WebSocket(`ws://${location.host}/ws?role=participant`);
    ws.onmessage = (ev) => {
      const m = JSON.parse(ev.data);
      if (m.type === 'session') ws.send(JSON.stringify({ action: 'tlx', condition: 'remote', ratings: [0, 0, 0, 0, 0, 0] }));
      if (m.type === 'error' || m.type === 'ok') resolve(m);
    };
  }));
  if (tlxRefused.type !== 'error') throw new Error(`the participant page could answer: ${JSON.stringify(tlxRefused)}`);
  log('participant questionnaire refused:', tlxRefused.message);

  const result = {
    state_rate_hz: during.rate_hz,
    latency_ms_mean: during.latency_ms_mean,
    latency_ms_p95: during.latency_ms_p95,
    latency_ms_max: during.latency_ms_max,
    participant_state_rate_hz: render.rate_hz,
    participant_fps: render.fps,
    participant_pixel_ratio: render.pixel_ratio,
  };
  console.log(`E2E-RESULT ${JSON.stringify(result)}`);
} catch (e) {
  console.error('[e2e] FAILED:', e.message);
  failed = true;
  if (consolePage) {
    await consolePage.screenshot({ path: join(outDir, 'failure-console.png'), fullPage: true }).catch(() => {});
    const text = await consolePage.textContent('#log').catch(() => '');
    console.error('[e2e] console log:', text);
  }
} finally {
  if (chromium) await chromium.close();
}
process.exit(failed ? 1 : 0);
