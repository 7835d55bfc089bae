// Opens a covplan viewer page in Debian's Chromium with Playwright (playwright-core, pinned in
// package-lock.json; no browser download) and prints what the page shows as one JSON line:
//   node viewer_check.js CHROMIUM URL [SCREENSHOT.png] [--wait-robots]
// {state, stopCount, storeyCount, robotCount, rows, robotsText, status}. It waits until the page
// leaves data-state="loading" (and, with --wait-robots, until it lists a robot), up to 60 s.
// Exit code 0 whatever the page shows (the caller judges it); 2 when the browser fails.
'use strict';
const { chromium } = require('playwright-core');

async function main() {
  const [executablePath, url, screenshot, flag] = process.argv.slice(2);
  const browser = await chromium.launch({
    executablePath,
    // As this machine kind starts Chromium: no GPU (WebGL on SwiftShader), no sandbox as root,
    // no background networking on a closed network.
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
    await page.goto(url);
    await page.waitForFunction(() => document.body.dataset.state !== 'loading', null,
      { timeout: 60000 });
    if (flag === '--wait-robots' || screenshot === '--wait-robots') {
      await page.waitForFunction(() => Number(document.body.dataset.robotCount || 0) > 0, null,
        { timeout: 60000 }).catch(() => {});
    }
    if (screenshot && screenshot !== '--wait-robots') await page.screenshot({ path: screenshot });
    const shown = await page.evaluate(() => ({
      state: document.body.dataset.state,
      stopCount: Number(document.body.dataset.stopCount || 0),
      storeyCount: Number(document.body.dataset.storeyCount || 0),
      robotCount: Number(document.body.dataset.robotCount || 0),
      rows: document.querySelectorAll('tr.stop').length,
      robotsText: document.getElementById('robots').textContent,
      status: document.getElementById('status').textContent,
    }));
    process.stdout.write(JSON.stringify(shown) + '\n');
  } finally {
    await browser.close();
  }
}

main().catch((e) => {
  process.stderr.write('viewer_check: ' + (e && e.message ? e.message : String(e)) + '\n');
  process.exit(2);
});
