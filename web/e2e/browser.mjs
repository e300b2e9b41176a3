// Debian's headless Chromium through playwright-core (no browser is downloaded), with
// software WebGL: what the end-to-end run and the frame-rate profile both launch.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

/** Launches Chromium (`BOMI_CHROMIUM`, default /usr/bin/chromium); `close()` ends it. */
export async function launch(extraArgs = []) {
  const userDataDir = mkdtempSync(join(tmpdir(), 'bomi-e2e-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.BOMI_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    viewport: { width: 1280, height: 900 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', ...extraArgs],
  });
  const close = async () => {
    await context.close();
    rmSync(userDataDir, { recursive: true, force: true });
  };
  return { context, close };
}

/** Frames the page drew in `seconds` (window.__bomiStats.frames), per second. */
export async function fps(page, seconds) {
  return page.evaluate(async (s) => {
    const f0 = window.__bomiStats.frames;
    const t0 = performance.now();
    await new Promise((r) => setTimeout(r, s * 1000));
    return (window.__bomiStats.frames - f0) / ((performance.now() - t0) / 1000);
  }, seconds);
}
