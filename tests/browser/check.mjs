// Browser check of the granchain HTML report (report/index.html).
//
// Opens the report in Debian's headless Chromium (/usr/bin/chromium, never a
// downloaded browser) through playwright-core and fails (exit 1, one line on
// stderr) if any <img> did not load, any request failed or returned an error
// status, anything outside file:/data: was requested, the page logged a console
// error or threw, or the ledger table (#ledger) is missing or empty. On success
// it writes a full-page screenshot and prints one line.
//
// Usage:  node check.mjs <report.html> <screenshot.png>
// Setup:  cd tests/browser && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci
//         (needs `apt-get install -y chromium`)

import { existsSync } from "node:fs";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { chromium } from "playwright-core";

const CHROMIUM = process.env.CHROMIUM_PATH || "/usr/bin/chromium";
const ARGS = [
  "--no-sandbox",
  "--disable-gpu",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--disable-quic",
  "--no-first-run",
];
const TIMEOUT_MS = 60_000;

function fail(message, code = 1) {
  process.stderr.write(`browser check failed: ${message}\n`);
  process.exit(code);
}

const [htmlArg, shotArg] = process.argv.slice(2);
if (!htmlArg || !shotArg) {
  fail("usage: node check.mjs <report.html> <screenshot.png>", 2);
}
const htmlPath = resolve(htmlArg);
if (!existsSync(htmlPath)) fail(`no such file: ${htmlPath}`);
if (!existsSync(CHROMIUM)) fail(`no browser at ${CHROMIUM} (apt-get install -y chromium)`);
const pageUrl = pathToFileURL(htmlPath).href;

// Problems by kind, reported most specific first.
const problems = { external: [], image: [], request: [], console: [], page: [], ledger: [] };
const short = (url) => (url.startsWith(pageUrl) ? url : url.replace(/^file:\/\//, ""));

let browser;
let failure = null;
let success = "";
try {
  browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: ARGS });
  const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
  const page = await context.newPage();
  page.setDefaultTimeout(TIMEOUT_MS);

  // The page must be readable offline: anything that is not a local file or
  // inline data is refused (and counts as a failure).
  await page.route("**/*", (route) => {
    const url = route.request().url();
    if (url.startsWith("file:") || url.startsWith("data:")) return route.continue();
    problems.external.push(`external request: ${url}`);
    return route.abort();
  });
  page.on("requestfailed", (req) => {
    const reason = req.failure()?.errorText ?? "unknown error";
    if (!req.url().startsWith("file:") && !req.url().startsWith("data:")) return; // counted above
    problems.request.push(`request failed: ${short(req.url())} (${reason})`);
  });
  page.on("response", (resp) => {
    if (resp.status() >= 400) problems.request.push(`HTTP ${resp.status()}: ${short(resp.url())}`);
  });
  page.on("console", (msg) => {
    if (msg.type() === "error") problems.console.push(`console error: ${msg.text()}`);
  });
  page.on("pageerror", (err) => problems.page.push(`page error: ${err.message}`));

  await page.goto(pageUrl, { waitUntil: "load" });

  // Every image must have finished and have real pixels.
  const images = await page.evaluate(async () => {
    const imgs = Array.from(document.images);
    await Promise.all(
      imgs
        .filter((img) => !img.complete)
        .map((img) => new Promise((done) => {
          img.addEventListener("load", done, { once: true });
          img.addEventListener("error", done, { once: true });
        })),
    );
    return imgs.map((img) => ({
      src: img.getAttribute("src"),
      ok: img.complete && img.naturalWidth > 0,
    }));
  });
  for (const img of images) {
    if (!img.ok) problems.image.push(`image did not load: ${img.src}`);
  }

  const ledgerRows = await page.evaluate(() => {
    const table = document.getElementById("ledger");
    if (!table || table.tagName !== "TABLE") return -1;
    return table.querySelectorAll("tbody tr").length;
  });
  if (ledgerRows < 0) problems.ledger.push('no <table id="ledger"> in the page');
  else if (ledgerRows === 0) problems.ledger.push("the ledger table has no rows");

  const all = Object.values(problems).flat();
  if (all.length > 0) {
    const more = all.length > 1 ? ` (and ${all.length - 1} more problem${all.length > 2 ? "s" : ""})` : "";
    failure = `${all[0]}${more}`;
  } else {
    await page.screenshot({ path: resolve(shotArg), fullPage: true });
    success = `browser check: ${images.length} images, ${ledgerRows} ledger rows, ok`;
  }
} catch (err) {
  failure = String(err?.message ?? err).split("\n")[0];
} finally {
  if (browser) await browser.close().catch(() => {});
}

if (failure !== null) fail(failure);
process.stdout.write(`${success}\n`);
