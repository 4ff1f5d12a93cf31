// Renders results/report/index.html in headless Chromium (playwright-core driving Debian's
// chromium) and fails on an image that did not load, a console error or page error, an
// empty table, an in-page link without its target, a heading without an anchor, missing
// contents, or a page wider than a phone's 390 px; saves a full-page screenshot and a
// phone-width one. Usage: node tests/report-check.mjs <index.html> <screenshot.png>
import { createRequire } from 'node:module';
const require = createRequire(process.env.PLAYWRIGHT_DIR + '/');
const { chromium } = require('playwright-core');

const [page_path, shot] = process.argv.slice(2);
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--no-sandbox'] });
const problems = [];
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url().slice(0, 120)}`));
  await page.goto('file://' + page_path, { waitUntil: 'load', timeout: 120000 });
  const facts = await page.evaluate(() => ({
    images: document.images.length,
    broken: [...document.images].filter((i) => !i.complete || i.naturalWidth === 0).map((i) => i.alt || i.src.slice(0, 60)),
    svgs: document.querySelectorAll('figure svg').length,
    tables: document.querySelectorAll('table').length,
    empty: [...document.querySelectorAll('table')].filter((t) => t.querySelectorAll('td').length === 0).map((t) => (t.closest('div')?.previousElementSibling?.textContent || '').slice(0, 60)),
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
  await page.screenshot({ path: shot, fullPage: true });
  // On a phone's width nothing may push the page sideways (wide tables scroll in place).
  await page.setViewportSize({ width: 390, height: 844 });
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  if (overflow > 1) problems.push(`at 390 px wide the page is ${overflow} px too wide`);
  await page.screenshot({ path: shot.replace(/\.png$/, '-phone.png') });
  console.log(`report-check: ${facts.tables} tables, ${facts.images} images and ${facts.svgs} inline SVG figures, ${facts.findings} verdict cells, ${facts.links} in-page links (${facts.contents} in the contents); screenshot ${shot}`);
} finally {
  await browser.close();
}
for (const p of problems) console.error(`report-check: ${p}`);
process.exit(problems.length ? 1 : 0);
