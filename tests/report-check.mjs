// Renders results/report/index.html in headless Chromium (playwright-core driving Debian's
// chromium) and fails on an image that did not load, a console error or page error, an
// empty table, an in-page link without its target, a heading without an anchor, missing
// contents, or a page wider than a phone's 390 px; saves a full-page screenshot and a
// phone-width one. Then the trial viewers, in the report and in a page of `reachgrasp view`:
// each must draw (the canvas's pixel variance over a threshold), its time slider and its
// trial picker must change the picture, and it must work at a phone's width; screenshots of
// each are saved beside the report's. Sizes: the report under 25 MB, a one-trial viewer page
// under 3 MB.
// Usage: node tests/report-check.mjs <index.html> <screenshot.png> [<view.html> <one-trial view.html>]
import { createRequire } from 'node:module';
import { statSync } from 'node:fs';
import { dirname, join } from 'node:path';
const require = createRequire(process.env.PLAYWRIGHT_DIR + '/');
const { chromium } = require('playwright-core');

const [page_path, shot, view_page, one_trial] = process.argv.slice(2);
const shots = dirname(shot);
const MB = 1e6;
// A blank canvas has variance 0; a drawn scene on white has hundreds.
const MIN_VARIANCE = 20;
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--no-sandbox'] });
const problems = [];
const watch = (page, where) => {
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`${where}: console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`${where}: page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`${where}: request failed: ${r.url().slice(0, 120)}`));
};

// Every viewer of the page: drawn, slider and picker change the picture; one screenshot each.
async function checkViewers(page, where, prefix) {
  const n = await page.locator('div.rgv').count();
  if (n === 0) { problems.push(`${where}: no trial viewer in the page`); return 0; }
  try {
    await page.waitForFunction(() => [...document.querySelectorAll('div.rgv')].every((d) => d.rgvReady || !d.querySelector('canvas') && d.textContent.length > 0), null, { timeout: 180000 });
  } catch (e) {
    problems.push(`${where}: the viewers did not finish drawing within 180 s`);
  }
  for (let i = 0; i < n; i++) {
    const v = page.locator('div.rgv').nth(i);
    const name = `${where}, viewer ${i + 1} (${await v.getAttribute('data-trials')})`;
    if (!(await v.evaluate((d) => !!d.rgvReady))) { problems.push(`${name}: did not start: ${(await v.textContent()).slice(0, 160)}`); continue; }
    await v.scrollIntoViewIfNeeded();
    const canvas = v.locator('canvas');
    const variance = await canvas.evaluate((c) => {
      const x = document.createElement('canvas');
      x.width = c.width; x.height = c.height;
      const g = x.getContext('2d');
      g.drawImage(c, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let s = 0, s2 = 0;
      for (let k = 0; k < d.length; k += 4) { const l = (d[k] + d[k + 1] + d[k + 2]) / 3; s += l; s2 += l * l; }
      const m = s / (d.length / 4);
      return s2 / (d.length / 4) - m * m;
    });
    if (!(variance > MIN_VARIANCE)) problems.push(`${name}: the canvas is blank (pixel variance ${variance.toFixed(1)})`);
    const first = await canvas.screenshot();
    await v.locator('.rgv-time').evaluate((s) => { s.value = '600'; s.dispatchEvent(new Event('input')); });
    const later = await canvas.screenshot({ path: join(shots, `${prefix}-${i + 1}.png`) });
    if (first.equals(later)) problems.push(`${name}: moving the time slider did not change the picture`);
    // Play runs the clock and moves the arm.
    await v.locator('.rgv-time').evaluate((s) => { s.value = '0'; s.dispatchEvent(new Event('input')); });
    const atStart = await canvas.screenshot();
    await v.locator('.rgv-play').click();
    await page.waitForTimeout(700);
    const clock = parseFloat(await v.locator('.rgv-clock').textContent());
    const playing = await canvas.screenshot();
    await v.locator('.rgv-play').click();
    if (!(clock > 0) || atStart.equals(playing)) problems.push(`${name}: play did not move the motion (clock ${clock})`);
    // A hardware study's trials show the executed arm beside the commanded one.
    const legend = await v.locator('.rgv-legend').textContent();
    if (/hardware|reaching/.test(name) && !legend.includes('executed')) problems.push(`${name}: no executed arm in the legend`);
    const options = await v.locator('.rgv-trial option').count();
    if (options > 1) {
      await v.locator('.rgv-trial').selectOption('1');
      await v.evaluate((d) => new Promise((ok, no) => { const t0 = Date.now(); const w = () => (d.rgvShown === 1 ? ok() : Date.now() - t0 > 30000 ? no(new Error('timeout')) : setTimeout(w, 50)); w(); })).catch(() => problems.push(`${name}: the second trial was not drawn`));
      const other = await canvas.screenshot();
      if (other.equals(later)) problems.push(`${name}: picking another trial did not change the picture`);
      await v.locator('.rgv-trial').selectOption('0');
    }
  }
  return n;
}

// At a phone's width nothing may push the page sideways, and the first viewer still draws.
async function checkPhone(page, where, phoneShot) {
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  if (overflow > 1) problems.push(`${where}: at 390 px wide the page is ${overflow} px too wide`);
  const v = page.locator('div.rgv canvas').first();
  if (await v.count()) {
    await v.scrollIntoViewIfNeeded();
    const w = await v.evaluate((c) => c.getBoundingClientRect().width);
    if (w > 390) problems.push(`${where}: at 390 px wide the viewer's canvas is ${w} px wide`);
  }
  await page.screenshot({ path: phoneShot });
}

let viewers = 0;
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  watch(page, 'report');
  await page.goto('file://' + page_path, { waitUntil: 'load', timeout: 120000 });
  const facts = await page.evaluate(() => ({
    images: document.images.length,
    broken: [...document.images].filter((i) => !i.complete || i.naturalWidth === 0).map((i) => i.alt || i.src.slice(0, 60)),
    svgs: document.querySelectorAll('figure svg').length,
    tables: document.querySelectorAll('table').length,
    empty: [...document.querySelectorAll('table')].filter((t) => t.querySelectorAll('td').length === 0 && !t.closest('div.rgv')).map((t) => (t.closest('div')?.previousElementSibling?.textContent || '').slice(0, 60)),
    findings: [...document.querySelectorAll('td[class^="v-"]')].length,
    // In-page links: every one needs its target; the contents must be there.
    dangling: [...document.querySelectorAll('a[href^="#"]')].map((a) => a.getAttribute('href').slice(1)).filter((id) => !document.getElementById(decodeURIComponent(id))),
    links: document.querySelectorAll('a[href^="#"]').length,
    contents: document.querySelectorAll('nav#contents a').length,
    anchored: [...document.querySelectorAll('h2, h3')].filter((h) => h.id).length,
    headings: document.querySelectorAll('h2, h3').length,
  }));
  for (const d of [...new Set(facts.dangling)]) problems.push(`in-page link to #${d}, which is not in the page`);
  if (facts.contents < 5) problems.push(`the contents have ${facts.contents} links`);
  if (facts.anchored !== facts.headings) problems.push(`${facts.headings - facts.anchored} headings without an anchor`);
  for (const b of facts.broken) problems.push(`image did not load: ${b}`);
  for (const e of facts.empty) problems.push(`empty table after: ${e}`);
  if (facts.findings === 0) problems.push('no findings verdicts in the page');
  const size = statSync(page_path).size;
  if (size > 25 * MB) problems.push(`the report is ${(size / MB).toFixed(1)} MB (at most 25)`);
  viewers = await checkViewers(page, 'report', 'viewer-report');
  // One viewer per study: as many as there are Motion sections.
  const sections = await page.evaluate(() => [...document.querySelectorAll('h3, h4')].filter((h) => h.textContent.startsWith('Motion: chosen trials')).length);
  if (sections !== viewers) problems.push(`${sections} Motion sections but ${viewers} viewers (a study without its viewer?)`);
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: shot, fullPage: true });
  await checkPhone(page, 'report', shot.replace(/\.png$/, '-phone.png'));
  let viewPages = '';
  if (view_page) {
    const vp = await browser.newPage({ viewport: { width: 1280, height: 900 } });
    watch(vp, 'view page');
    await vp.goto('file://' + view_page, { waitUntil: 'load', timeout: 120000 });
    await checkViewers(vp, 'view page', 'viewer-page');
    await vp.screenshot({ path: join(shots, 'viewer-page.png') });
    await checkPhone(vp, 'view page', join(shots, 'viewer-page-phone.png'));
    const one = statSync(one_trial).size;
    if (one > 3 * MB) problems.push(`the one-trial viewer page is ${(one / MB).toFixed(2)} MB (at most 3)`);
    viewPages = `; viewer page ${(statSync(view_page).size / MB).toFixed(2)} MB, one-trial page ${(one / MB).toFixed(2)} MB`;
  }
  console.log(`report-check: ${facts.tables} tables, ${facts.images} images and ${facts.svgs} inline SVG figures, ${facts.findings} verdict cells, ${facts.links} in-page links (${facts.contents} in the contents), ${viewers} trial viewers; report ${(size / MB).toFixed(1)} MB${viewPages}; screenshots in ${shots}`);
} finally {
  await browser.close();
}
for (const p of problems) console.error(`report-check: ${p}`);
process.exit(problems.length ? 1 : 0);
