// The participant page's frame rate in headless Chromium, and where its frames go.
//
//   node web/e2e/fps.mjs URL [--rounds N] [--seconds S] [DIST ...]
//
// Against a running studio at URL (e.g. `bomi studio`, demo mode): for the quadrotor
// and the arm in turn, the console starts a session and a gamepad trial, and the
// participant page (first person, past the introduction) is measured: frames per
// second, main-thread milliseconds per frame in the animation-frame callbacks (scene
// update and WebGL submission), its pixel ratio and draw calls; a blank page's frame
// rate gives the machine's ceiling. With DIST folders (built front ends, `web/dist`
// copies), the participant page's files come from each in turn — the studio still
// serves the socket — alternating for N rounds so that each variant meets the same
// load. Prints one line `FPS {json}` per measurement and the load average.
import { existsSync } from 'node:fs';
import { loadavg } from 'node:os';
import { join } from 'node:path';
import { launch, fps } from './browser.mjs';

const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  if (i < 0) return dflt;
  const [, v] = args.splice(i, 2);
  return Number(v);
};
const rounds = opt('--rounds', 2);
const seconds = opt('--seconds', 5);
const [url, ...dists] = args;
if (!url) {
  console.error('usage: node web/e2e/fps.mjs URL [--rounds N] [--seconds S] [DIST ...]');
  process.exit(2);
}
const variants = dists.length ? dists : [null];

// Times every animation-frame callback (three.js's loop goes through it).
const timeFrames = () => {
  const raf = window.requestAnimationFrame.bind(window);
  window.__frameMs = [];
  window.requestAnimationFrame = (cb) => raf((t) => {
    const t0 = performance.now();
    try { cb(t); } finally { window.__frameMs.push(performance.now() - t0); }
  });
};

async function participantPage(context, dist) {
  const page = await context.newPage();
  await page.setViewportSize({ width: 1280, height: 720 });
  await page.addInitScript(timeFrames);
  const base = new URL(url);
  if (dist) {
    await page.route('**/*', (route) => {
      const u = new URL(route.request().url());
      const path = u.pathname === '/participant' ? '/participant.html' : u.pathname;
      const file = join(dist, path);
      if (u.host === base.host && existsSync(file)) return route.fulfill({ path: file });
      return route.continue();
    });
  }
  const p = new URL(url);
  p.pathname = '/participant';
  await page.goto(p.href);
  return page;
}

async function measure(page) {
  await page.evaluate(() => { window.__frameMs = []; });
  const rate = await fps(page, seconds);
  const info = await page.evaluate(() => {
    const ms = window.__frameMs.slice().sort((a, b) => a - b);
    const st = window.__bomiStats;
    return {
      frame_ms_mean: ms.reduce((a, b) => a + b, 0) / Math.max(1, ms.length),
      frame_ms_p95: ms[Math.floor(0.95 * ms.length)] ?? null,
      pixel_ratio: st.pixelRatio ?? null,
      draw_calls: st.drawCalls ?? null,
      triangles: st.triangles ?? null,
    };
  });
  return { fps: rate, ...info, load: loadavg()[0] };
}

// Pages fulfilled from DIST count as non-local: let them reach the loopback studio.
const chromium = await launch(['--disable-features=LocalNetworkAccessChecks']);
let failed = false;
try {
  const blank = await chromium.context.newPage();
  await blank.setContent('<script>window.__bomiStats={frames:0};(function f(){__bomiStats.frames++;requestAnimationFrame(f)})()</script>');
  console.log(`FPS ${JSON.stringify({ page: 'blank', fps: await fps(blank, seconds), load: loadavg()[0] })}`);
  await blank.close();
  const consolePage = await chromium.context.newPage();
  await consolePage.goto(url);
  await consolePage.waitForFunction(() => document.body.dataset.activity, null, { timeout: 15000 });
  if (await consolePage.evaluate(() => ['trial', 'imitation'].includes(document.body.dataset.activity))) {
    await consolePage.click('#trial-stop-btn'); // what an earlier run left going
  }
  for (const robot of ['quadrotor', 'manipulator']) {
    await consolePage.waitForFunction(() => document.body.dataset.activity === 'idle', null, { timeout: 15000 });
    await consolePage.fill('#participant', '1');
    await consolePage.selectOption('#robot', robot);
    await consolePage.click('#setup-btn');
    await consolePage.waitForFunction((r) => document.getElementById('session-info').textContent.includes(r), robot, { timeout: 10000 });
    await consolePage.selectOption('#condition', 'gamepad');
    await consolePage.fill('#trial-speed', '1');
    await consolePage.click('#trial-btn');
    await consolePage.waitForFunction(() => document.body.dataset.activity === 'trial', null, { timeout: 10000 });
    for (let r = 0; r < rounds; r++) {
      for (const dist of variants) {
        const page = await participantPage(chromium.context, dist);
        await page.bringToFront();
        await page.waitForTimeout(6500); // past the five-second third-person introduction
        const m = await measure(page);
        console.log(`FPS ${JSON.stringify({ page: 'participant', robot, variant: dist || 'embedded', round: r, ...m })}`);
        await page.close();
      }
    }
    await consolePage.click('#trial-stop-btn');
  }
} catch (e) {
  console.error('[fps] FAILED:', e.message);
  failed = true;
} finally {
  await chromium.close();
}
process.exit(failed ? 1 : 0);
